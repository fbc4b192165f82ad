from amaranth.hdl import Cat, Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .delay import Delay
from .divider import Divider
from .shapes import shape_of
from .surface import NormalDot, answer_members
from .tournament import Tournament


__all__ = ["SlabFaces", "ObjectUnit"]


def _face_layout(formats):
    """A face's key (overflow, q) and whether it counts."""
    return data.StructLayout({"key": formats.lam.width + 1, "valid": 1})


class SlabFaces(wiring.Component):
    """One slab of an object unit: its G = n·V_g (``NormalDot``), the quotients of its two
    faces, and the faces' roles.

    Two dividers, F_hi/G and F_lo/G: the faces n·r <= d_hi (side 0) and n·r >= d_lo (side 1)
    share the slab's G. Beside the dividers each face's role travels from the sign of G:
    entered (G·(1, -1)[side] < 0), left, or, where G = 0, blocking if the eye is outside it.
    Behind them, per face the key (overflow, q) is registered with whether it is an entry
    (entered and met) or an exit (left and met), and whether the slab blocks the ray (a face
    blocks, or is left and not met). Latency: G's, the divider's, and the register.

    Parameters
    ----------
    formats : golden.formats.Formats
    kind : str
        ``"plane"`` or ``"horizontal"`` (``NormalDot``).

    Members
    -------
    vg : In(ArrayLayout(Formats.vg, 3))
    normal : In(ArrayLayout(Formats.coef, 3)), ``"plane"`` slabs only
    f_hi, f_lo : In(Formats.offset)
    closed : In(2)
        Bit ``side``: that face is closed; an open face never constrains the ray.
    entries, exits : Out(ArrayLayout(StructLayout({"key", "valid"}), 2))
        Per side the face's key, valid where the ray enters (leaves) the slab through it.
    blocks : Out(1)
    """

    def __init__(self, formats, kind="plane"):
        self._latency = self.latency_for(formats, kind)
        self._formats = formats
        self._kind = kind
        ports = {"normal": In(data.ArrayLayout(shape_of(formats.coef), 3))} \
            if kind == "plane" else {}
        faces = data.ArrayLayout(_face_layout(formats), 2)
        super().__init__({
            "vg": In(data.ArrayLayout(shape_of(formats.vg), 3)),
            **ports,
            "f_hi": In(shape_of(formats.offset)),
            "f_lo": In(shape_of(formats.offset)),
            "closed": In(2),
            "entries": Out(faces),
            "exits": Out(faces),
            "blocks": Out(1),
        })

    @staticmethod
    def latency_for(formats, kind="plane"):
        """The latency of a ``SlabFaces`` of these parameters.

        Raises
        ------
        ValueError
            As ``NormalDot``'s.
        """
        return NormalDot.latency_for(formats, kind) + \
            Divider.latency_for(**Divider.parameters_for(formats)) + 1

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        fm = self._formats
        m.submodules.g = g_unit = NormalDot(fm, self._kind)
        m.d.comb += g_unit.vg.eq(self.vg)
        if "normal" in self.signature.members:
            m.d.comb += g_unit.normal.eq(self.normal)
        g = g_unit.g
        negative, positive, zero = g < 0, g > 0, g == 0
        roles = data.StructLayout({"enters": 1, "leaves": 1, "blocks": 1})
        blocks = []
        for side, f in enumerate((self.f_hi, self.f_lo)):
            m.submodules[f"div{side}"] = div = Divider.for_formats(fm)
            m.d.comb += [div.f.eq(f), div.g.eq(g)]
            closed = self.closed[side]
            enters, leaves = (negative, positive) if side == 0 else (positive, negative)
            outside = f < 0 if side == 0 else f > 0
            m.submodules[f"role{side}"] = role = Delay(roles, div.latency)
            m.d.comb += [role.i.enters.eq(closed & enters),
                         role.i.leaves.eq(closed & leaves),
                         role.i.blocks.eq(closed & zero & outside)]
            # The face's key and roles, registered.
            key = Cat(div.q, div.overflow)
            for name, port, valid in (("entry", self.entries, role.o.enters),
                                      ("exit", self.exits, role.o.leaves)):
                face = Signal(_face_layout(fm), name=f"{name}{side}", reset_less=True)
                m.d.sync += [face.key.eq(key), face.valid.eq(valid & div.meets)]
                m.d.comb += port[side].eq(face)
            blocks.append(role.o.blocks | (role.o.leaves & ~div.meets))
        blocked = Signal(name="blocked", reset_less=True)
        m.d.sync += blocked.eq(Cat(*blocks).any())
        m.d.comb += self.blocks.eq(blocked)
        return m


class ObjectUnit(wiring.Component):
    """A convex object by the slab method (``golden.objects``, ``golden.fixed.object_unit``).

    Per slab j its faces' keys and roles (``SlabFaces``), faces 2j and 2j + 1; then two
    tournaments (``hdl.tournament.Tournament``), the largest entry (the lower face on a tie)
    and the smallest exit, their winners registered; then entry <= exit compared, where no
    slab blocks the ray, and the answer registered.

    Parameters
    ----------
    formats : golden.formats.Formats
    slabs : int
        Slabs of the unit, at least 1.
    horizontal : bool
        Slab 0 draws only n = (0, 1, 0), G = V_y, without multipliers.

    Members
    -------
    vg : In(ArrayLayout(Formats.vg, 3))
    normal : In(ArrayLayout(ArrayLayout(Formats.coef, 3), slabs))
        Slab 0's is ignored where ``horizontal``.
    f_hi, f_lo : In(ArrayLayout(Formats.offset, slabs))
    closed : In(2·slabs)
        Bit 2j + side: that face is closed; an open face never constrains the ray.
    q, meets, overflow, certain : Out
        As a surface unit's; zero unless it meets.
    face : Out(face_bits)
        The entry face where it meets, else 0.
    """

    def __init__(self, formats, slabs, horizontal=False):
        self._latency = self.latency_for(formats, slabs, horizontal)
        self._formats = formats
        self._slabs = slabs
        self._horizontal = horizontal
        coef, offset = shape_of(formats.coef), shape_of(formats.offset)
        super().__init__({
            "vg": In(data.ArrayLayout(shape_of(formats.vg), 3)),
            "normal": In(data.ArrayLayout(data.ArrayLayout(coef, 3), slabs)),
            "f_hi": In(data.ArrayLayout(offset, slabs)),
            "f_lo": In(data.ArrayLayout(offset, slabs)),
            "closed": In(2 * slabs),
            **answer_members(formats),
            "face": Out(self.face_bits(slabs)),
        })

    @staticmethod
    def face_bits(slabs):
        return max(1, (2 * slabs - 1).bit_length())

    @staticmethod
    def _kinds(slabs, horizontal):
        """Each slab's ``NormalDot`` kind."""
        return ["horizontal" if horizontal and j == 0 else "plane" for j in range(slabs)]

    @staticmethod
    def _tournament_for(formats, slabs, pick):
        """The arguments of a ``Tournament`` of the faces: a face's key and validity, and
        its number."""
        layout = data.StructLayout({**_face_layout(formats).members,
                                    "face": ObjectUnit.face_bits(slabs)})
        return dict(layout=layout, count=2 * slabs, pick=pick)

    @staticmethod
    def latency_for(formats, slabs, horizontal=False):
        """The latency of an ``ObjectUnit`` of these parameters: the slabs', the tournaments',
        the winners' registers, and the final comparison's.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if not isinstance(slabs, int) or slabs < 1:
            raise ValueError(f"an object unit needs a positive integer of slabs, not {slabs!r}")
        # (Every kind of slab takes as long.)
        slab = SlabFaces.latency_for(formats, ObjectUnit._kinds(slabs, horizontal)[0])
        tournament = Tournament.latency_for(**ObjectUnit._tournament_for(formats, slabs, "max"))
        return slab + tournament + 1 + 1

    @staticmethod
    def register_stages(formats):
        """{port: the cycle after ``vg`` at which the unit samples it}, as
        ``hdl.surface.SurfaceUnit.register_stages``: the normals into the slabs' dot
        products, the offsets and the closed faces beside their G."""
        g = NormalDot.latency_for(formats)
        return {"normal": 0, "f_hi": g, "f_lo": g, "closed": g}

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        fm = self._formats
        m.submodules.entry = entry = Tournament(**self._tournament_for(fm, self._slabs, "max"))
        m.submodules.exit = exit_ = Tournament(**self._tournament_for(fm, self._slabs, "min"))
        blocks = []
        for j, kind in enumerate(self._kinds(self._slabs, self._horizontal)):
            m.submodules[f"slab{j}"] = slab = SlabFaces(fm, kind)
            m.d.comb += [slab.vg.eq(self.vg), slab.f_hi.eq(self.f_hi[j]),
                         slab.f_lo.eq(self.f_lo[j]), slab.closed.eq(self.closed[2 * j:2 * j + 2])]
            if "normal" in slab.signature.members:
                m.d.comb += slab.normal.eq(self.normal[j])
            for side in range(2):
                face = 2 * j + side
                for tournament, faces in ((entry, slab.entries), (exit_, slab.exits)):
                    candidate = tournament.candidates[face]
                    m.d.comb += [candidate.key.eq(faces[side].key),
                                 candidate.valid.eq(faces[side].valid), candidate.face.eq(face)]
            blocks.append(slab.blocks)

        # The winners registered, and whether a slab blocks the ray, delayed to meet them.
        entry_won, exit_won = (Signal(entry.best.shape(), name=f"{name}_won", reset_less=True)
                               for name in ("entry", "exit"))
        m.d.sync += [entry_won.eq(entry.best), exit_won.eq(exit_.best)]
        blocked = Cat(*blocks).any()
        for level in range(entry.latency + 1):
            delayed = Signal(name=f"blocked{level + 1}", reset_less=True)
            m.d.sync += delayed.eq(blocked)
            blocked = delayed

        # entry <= exit, then the answer.
        q_bits = len(self.q)
        inside = Signal(name="inside", reset_less=True)
        m.d.sync += inside.eq(entry_won.valid & ~blocked &
                              (~exit_won.valid | (entry_won.key <= exit_won.key)))
        best = Signal(entry.best.shape(), name="best", reset_less=True)
        m.d.sync += best.eq(entry_won)
        m.d.comb += [
            self.meets.eq(inside),
            self.q.eq(Mux(inside, best.key[:q_bits], 0)),
            self.overflow.eq(inside & best.key[q_bits]),
            self.certain.eq(1),
            self.face.eq(Mux(inside, best.face, 0)),
        ]
        return m

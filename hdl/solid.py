# amaranth: UnusedElaboratable=no
# (The units are built in __init__ for their latencies; an object unit that is only described,
# for its latency, is never elaborated.)
from amaranth.hdl import Cat, Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .delay import Delay
from .divider import Divider
from .shapes import shape_of
from .surface import NormalDot, answer_members


__all__ = ["ObjectUnit"]


class ObjectUnit(wiring.Component):
    """A convex object by the slab method (``golden.objects``, ``golden.fixed.object_unit``).

    Per slab one G = n·V_g (``NormalDot``) and two dividers, F_hi/G and F_lo/G: the faces
    n·r <= d_hi (face 2j) and n·r >= d_lo (face 2j + 1) share the slab's G. Beside the
    dividers each face's role travels from the sign of G: entered (G·(1, -1)[side] < 0), left,
    or, where G = 0, blocking if the eye is outside it. Behind them, per face the key
    (overflow, q) registered with whether it is an entry (entered and met) or an exit (left
    and met) and whether it blocks (left and not met); then two tournaments, the largest entry
    (the lower face on a tie) and the smallest exit, each level a comparison cycle and a
    choice cycle as in ``NearestHit``; then entry <= exit compared, and the answer registered.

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
        if not isinstance(slabs, int) or slabs < 1:
            raise ValueError(f"an object unit needs a positive integer of slabs, not {slabs!r}")
        self._formats = formats
        self._slabs = slabs
        self._gs = [NormalDot(formats, "horizontal" if horizontal and j == 0 else "plane")
                    for j in range(slabs)]
        self._divs = [Divider.for_formats(formats) for _ in range(2 * slabs)]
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

    @property
    def _levels(self):
        return max(1, (2 * self._slabs - 1).bit_length())

    @property
    def latency(self):
        # G, the dividers, the faces' registers, the tournaments, the final comparison.
        return self._gs[0].latency + self._divs[0].latency + 1 + 2 * self._levels + 1

    def elaborate(self, platform):
        m = Module()
        q_bits = len(self.q)
        key_bits = q_bits + 1
        roles = data.StructLayout({"enters": 1, "leaves": 1, "blocks": 1})
        faces = []
        for j, g_unit in enumerate(self._gs):
            m.submodules[f"g{j}"] = g_unit
            m.d.comb += g_unit.vg.eq(self.vg)
            if "normal" in g_unit.signature.members:
                m.d.comb += g_unit.normal.eq(self.normal[j])
            g = g_unit.g
            negative, positive, zero = g < 0, (g > 0), g == 0
            for side, f in ((0, self.f_hi[j]), (1, self.f_lo[j])):
                face = 2 * j + side
                m.submodules[f"div{face}"] = div = self._divs[face]
                m.d.comb += [div.f.eq(f), div.g.eq(g)]
                closed = self.closed[face]
                enters, leaves = (negative, positive) if side == 0 else (positive, negative)
                outside = f < 0 if side == 0 else f > 0
                m.submodules[f"role{face}"] = role = Delay(roles, div.latency)
                m.d.comb += [role.i.enters.eq(closed & enters),
                             role.i.leaves.eq(closed & leaves),
                             role.i.blocks.eq(closed & zero & outside)]
                faces.append((div, role.o))

        candidate = data.StructLayout({"key": key_bits, "valid": 1, "face": len(self.face)})

        def register(value, name, shape=candidate):
            reg = Signal(shape, name=name, reset_less=True)
            m.d.sync += reg.eq(value)
            return reg

        def face_register(key, valid, face, name):
            reg = Signal(candidate, name=name, reset_less=True)
            m.d.sync += [reg.key.eq(key), reg.valid.eq(valid), reg.face.eq(face)]
            return reg

        # The faces' keys and roles, registered.
        entries, exits, blocks = [], [], []
        for face, (div, role) in enumerate(faces):
            key = Cat(div.q, div.overflow)
            entries.append(face_register(key, role.enters & div.meets, face, f"entry{face}"))
            exits.append(face_register(key, role.leaves & div.meets, face, f"exit{face}"))
            blocks.append(role.blocks | (role.leaves & ~div.meets))
        blocked = Signal(name="blocked0", reset_less=True)
        m.d.sync += blocked.eq(Cat(*blocks).any())

        def tournament(cands, better, name):
            """The best of ``cands``, two cycles a level; the left one wins a tie."""
            for level in range(self._levels):
                winners = []
                for j in range(0, len(cands), 2):
                    left, *right = cands[j:j + 2]
                    tag = f"{name}_l{level}_{j // 2}"
                    if not right:
                        winners.append(register(register(left, f"{tag}_a"), tag))
                        continue
                    right, = right
                    take = Signal(name=f"{tag}_take", reset_less=True)
                    m.d.sync += take.eq(right.valid & (~left.valid | better(right.key,
                                                                            left.key)))
                    left, right = register(left, f"{tag}_left"), register(right, f"{tag}_right")
                    won = Signal(candidate, name=f"{tag}_won")
                    m.d.comb += [won.eq(Mux(take, right, left)),
                                 won.valid.eq(left.valid | right.valid)]
                    winners.append(register(won, tag))
                cands = winners
            best, = cands
            return best

        entry = tournament(entries, lambda a, b: a > b, "in")
        exit_ = tournament(exits, lambda a, b: a < b, "out")
        for level in range(2 * self._levels):
            blocked = register(blocked, f"blocked{level + 1}", 1)

        # entry <= exit, then the answer.
        inside = Signal(name="inside", reset_less=True)
        m.d.sync += inside.eq(entry.valid & ~blocked & (~exit_.valid | (entry.key <= exit_.key)))
        best = register(entry, "best")
        m.d.comb += [
            self.meets.eq(inside),
            self.q.eq(Mux(inside, best.key[:q_bits], 0)),
            self.overflow.eq(inside & best.key[q_bits]),
            self.certain.eq(1),
            self.face.eq(Mux(inside, best.face, 0)),
        ]
        return m

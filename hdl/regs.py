"""The frame registers: a write port into a shadow bank, a commit, and the bank in force.

The host writes (address, data, strobe) at any time into the shadow bank, then commits it; a
committed set becomes active at the next frame's start, so that no frame is drawn with
half-written registers (``golden.frames`` specifies when). Writes to unknown addresses are
ignored and counted in ``unknown_writes``.
"""

from dataclasses import dataclass

from amaranth.hdl import Module, Signal, signed, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.frames import TIMING_REGISTERS
from golden.shading import OFFSET_BITS, SKY_SCALE_BITS

from .shapes import shape_of


__all__ = ["RegisterMap", "RegisterFile"]


@dataclass(frozen=True)
class RegisterMap:
    """Names, shapes and addresses of the frame registers of a configuration.

    Parameters
    ----------
    formats : golden.formats.Formats
    surface_kinds : tuple of str
        One entry per surface unit: ``"plane"`` (G = n·V_g, any plane), ``"horizontal"``
        (G = V_y, eq. 13: only planes with n = (0, 1, 0), no multiplier) or ``"sphere"``
        (``hdl.sphere.SphereUnit``).
    counter_bits : int
        Width of the raster's column and line counters and of the timing registers.
    rotation : str
        The form of V_g = A·V_v, one of ``hdl.view.ROTATIONS``; it decides which constants the
        host loads.
    slabs : tuple of int
        Per object unit (``hdl.solid.ObjectUnit``, after the surface units), its slabs.
    object_horizontal : bool
        Slab 0 of every object unit is horizontal: it has no normal register.
    colour : bool
        The processor has a colour stage (``hdl.colour.ColourStage``): its registers, and a
        colour for every face of every object unit, packed (r << 16) | (g << 8) | b.
    video : bool
        The processor has a DVI output: ``sync_high``, bit 0 set where the hsync pulse is high
        on the wire, bit 1 the vsync pulse's.
    """
    formats: object
    surface_kinds: tuple
    counter_bits: int
    rotation: str = "canonical"
    slabs: tuple = ()
    object_horizontal: bool = False
    colour: bool = False
    video: bool = False

    TIMING = TIMING_REGISTERS

    @property
    def surfaces(self):
        return len(self.surface_kinds)

    @property
    def objects(self):
        return len(self.slabs)

    def exact_sum_shape(self, terms=3):
        """The exact sum of ``terms`` products A_ij·V_j."""
        fm = self.formats
        return signed(fm.coef.width + fm.view.width + (terms - 1).bit_length())

    @property
    def fields(self):
        """(name, shape) in address order."""
        fm = self.formats
        coef, view, pos, offset = (shape_of(f) for f in (fm.coef, fm.view, fm.pos, fm.offset))
        if self.rotation == "canonical":
            fields = [(f"a{i}", coef) for i in range(9)]
            fields += [(name, view) for name in ("u3", "v0", "w0", "pitch")]
        elif self.rotation == "first_column":
            fields = [(f"col0_{i}", self.exact_sum_shape(terms=1)) for i in range(3)]
            fields += [(f"a{3 * i + j}", coef) for i in range(3) for j in (1, 2)]
            fields += [(name, view) for name in ("v0", "w0", "pitch")]
        else:
            fields = [(f"base{i}", self.exact_sum_shape()) for i in range(3)]
            fields += [(f"{name}{i}", self.exact_sum_shape(terms=1))
                       for name in ("drow", "dcol") for i in range(3)]
        fields += [(f"eye{i}", pos) for i in range(3)]
        for k, kind in enumerate(self.surface_kinds):
            if kind == "plane":
                fields += [(f"n{k}_{i}", coef) for i in range(3)]
            elif kind == "sphere":
                fields += [(f"w{k}_{i}", shape_of(fm.u)) for i in range(3)]
                fields += [(f"k{k}", shape_of(fm.k)), (f"d0_{k}", shape_of(fm.disc))]
            fields += [(f"f{k}", offset)]
        for j, slabs in enumerate(self.slabs):
            for s in range(slabs):
                if not (self.object_horizontal and s == 0):
                    fields += [(f"o{j}_{s}_n{i}", coef) for i in range(3)]
                fields += [(f"o{j}_{s}_hi", offset), (f"o{j}_{s}_lo", offset)]
            fields += [(f"o{j}_closed", unsigned(2 * slabs))]
        fields += [("lam_min", shape_of(fm.lam))]
        if self.colour:
            fields += [("lod_offset", signed(OFFSET_BITS)), ("haze_offset", signed(OFFSET_BITS)),
                       ("haze_on", unsigned(1)), ("sky_scale", unsigned(SKY_SCALE_BITS)),
                       ("sky_horizon", unsigned(24)), ("sky_zenith", unsigned(24)),
                       ("haze", unsigned(24))]
            fields += [(f"rgb{j}_{f}", unsigned(24)) for j, slabs in enumerate(self.slabs)
                       for f in range(2 * slabs)]
        fields += [(name, unsigned(self.counter_bits)) for name in self.TIMING]
        if self.video:
            fields += [("sync_high", unsigned(2))]
        return fields

    @property
    def layout(self):
        return data.StructLayout(dict(self.fields))

    @property
    def addresses(self):
        return {name: addr for addr, (name, _) in enumerate(self.fields)}

    @property
    def commit_address(self):
        """A write here commits the shadow bank; its data is ignored."""
        return len(self.fields)

    @property
    def addr_bits(self):
        return self.commit_address.bit_length()

    @property
    def data_bits(self):
        return max(shape.width for _, shape in self.fields)


class RegisterFile(wiring.Component):
    """The shadow, pending and active banks of the frame registers.

    A write (``we`` high) to ``addr`` loads ``data``'s low bits into the shadow register there
    one cycle later: the address is decoded in the cycle between. A write to
    ``register_map.commit_address`` copies the whole shadow bank into the pending bank one
    cycle later, and sets ``pending``. ``swap`` makes the pending bank active, if ``pending``,
    and clears ``pending``; a commit landing in the swap's cycle waits for the next swap.
    Writes to other addresses beyond the map are ignored and counted in ``unknown_writes``,
    which saturates, a cycle later too. ``golden.frames`` gives the timing from the port.

    Parameters
    ----------
    register_map : RegisterMap

    Members
    -------
    addr, data, we : In
        The host's write port.
    swap : In(1)
    active : Out(register_map.layout)
    pending : Out(1)
        A committed set waits for the next swap.
    unknown_writes : Out(16)
    """

    def __init__(self, register_map):
        self._map = register_map
        super().__init__({
            "addr": In(register_map.addr_bits),
            "data": In(register_map.data_bits),
            "we": In(1),
            "swap": In(1),
            "active": Out(register_map.layout),
            "pending": Out(1),
            "unknown_writes": Out(16),
        })

    def elaborate(self, platform):
        m = Module()
        shadow = Signal(self._map.layout)
        committed = Signal(self._map.layout)
        # The write is decoded in a cycle of its own, into one select flip-flop per register,
        # each placed beside its register: the decoder's fan-out to the whole bank, across the
        # die, was the critical path on ECP5-85k (7.4 ns, 6.4 of it routing).
        fields = self._map.fields
        commit_address = self._map.commit_address
        select = Signal(len(fields))
        commit = Signal()
        unknown = Signal()
        data = Signal.like(self.data, name="data_q", reset_less=True)
        m.d.sync += [
            data.eq(self.data),
            commit.eq(self.we & (self.addr == commit_address)),
            unknown.eq(self.we & (self.addr > commit_address)),
            *(select[addr].eq(self.we & (self.addr == addr)) for addr in range(len(fields))),
        ]
        for addr, (name, shape) in enumerate(fields):
            with m.If(select[addr]):
                m.d.sync += shadow[name].eq(data[:shape.width])
        with m.If(unknown & (self.unknown_writes != 0xFFFF)):
            m.d.sync += self.unknown_writes.eq(self.unknown_writes + 1)
        with m.If(self.swap & self.pending):
            m.d.sync += [self.active.eq(committed), self.pending.eq(0)]
        with m.If(commit):
            m.d.sync += [committed.eq(shadow), self.pending.eq(1)]
        return m

"""The frame registers: a write port into a shadow bank, a commit, and the bank in force.

The host writes (address, data, strobe) at any time into the shadow bank, then commits it; a
committed set becomes active at the next frame's start, so that no frame is drawn with
half-written registers (``golden.frames`` specifies when). Writes to unknown addresses are
ignored and counted in ``unknown_writes``. Reset loads all three banks with one set: zeros, or
the values the file is built with, so that a processor can draw a scene from power-up.
"""

from dataclasses import dataclass

from amaranth.hdl import Module, Shape, Signal, signed, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.frames import TIMING_REGISTERS
from golden.shading import OFFSET_BITS, SKY_SCALE_BITS

from .footprint import STEP_LAYOUT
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
    footprint : bool
        The colour stage has the anisotropic filter: for each surface unit, k_a = (n·a)/F of
        a column's and a row's step, each a pair (K, S) (``hdl.footprint.STEP_LAYOUT``).
    """
    formats: object
    surface_kinds: tuple
    counter_bits: int
    rotation: str = "canonical"
    slabs: tuple = ()
    object_horizontal: bool = False
    colour: bool = False
    video: bool = False
    footprint: bool = False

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

    # The one spelling of each register's name. Given placeholders ("{k}", "0..2"), they spell
    # the patterns of the documents' register tables.
    @staticmethod
    def a(i):
        """A's element i, row-major."""
        return f"a{i}"

    @staticmethod
    def col0(i):
        """A_i0·U_3, the first column's constant term (``"first_column"``)."""
        return f"col0_{i}"

    @staticmethod
    def base(i):
        """Row i of A·V_v at pixel (0, 0) (``"incremental"``)."""
        return f"base{i}"

    @staticmethod
    def drow(i):
        return f"drow{i}"

    @staticmethod
    def dcol(i):
        return f"dcol{i}"

    @staticmethod
    def eye(i):
        return f"eye{i}"

    @staticmethod
    def normal(k, i):
        """Plane unit k's normal."""
        return f"n{k}_{i}"

    @staticmethod
    def w(k, i):
        """Sphere unit k's w = u/R."""
        return f"w{k}_{i}"

    @staticmethod
    def k(k):
        """Sphere unit k's k."""
        return f"k{k}"

    @staticmethod
    def d0(k):
        """Sphere unit k's discriminant term."""
        return f"d0_{k}"

    @staticmethod
    def f(k):
        """Surface unit k's F."""
        return f"f{k}"

    @staticmethod
    def slab_normal(j, s, i):
        """Object unit j's slab s's normal."""
        return f"o{j}_{s}_n{i}"

    @staticmethod
    def f_hi(j, s):
        return f"o{j}_{s}_hi"

    @staticmethod
    def f_lo(j, s):
        return f"o{j}_{s}_lo"

    @staticmethod
    def closed(j):
        """Object unit j's closed faces, bit 2s + side."""
        return f"o{j}_closed"

    @staticmethod
    def footprint_step(k, name):
        """Surface unit k's footprint register ``name``, a field of
        ``hdl.footprint.STEP_LAYOUT``: ``k_col``, ``s_col``, ``k_row`` or ``s_row``."""
        return f"fp{k}_{name}"

    @staticmethod
    def face_rgb(j, f):
        """Object unit j's face f's colour."""
        return f"rgb{j}_{f}"

    #: The colour stage's registers of the whole frame, in address order.
    COLOUR = ("lod_offset", "haze_offset", "haze_on", "sky_scale", "sky_horizon", "sky_zenith",
              "haze")

    def slab_horizontal(self, s):
        """Slab ``s`` of every object unit is horizontal: G = V_y, and it has no normal."""
        return self.object_horizontal and s == 0

    def _rotation_fields(self):
        fm = self.formats
        coef, view = shape_of(fm.coef), shape_of(fm.view)
        if self.rotation == "canonical":
            return [(self.a(i), coef) for i in range(9)] + \
                [(name, view) for name in ("u3", "v0", "w0", "pitch")]
        if self.rotation == "first_column":
            return [(self.col0(i), self.exact_sum_shape(terms=1)) for i in range(3)] + \
                [(self.a(3 * i + j), coef) for i in range(3) for j in (1, 2)] + \
                [(name, view) for name in ("v0", "w0", "pitch")]
        return [(self.base(i), self.exact_sum_shape()) for i in range(3)] + \
            [(name(i), self.exact_sum_shape(terms=1)) for name in (self.drow, self.dcol)
             for i in range(3)]

    def _surface_fields(self, k, kind):
        fm = self.formats
        if kind == "plane":
            fields = [(self.normal(k, i), shape_of(fm.coef)) for i in range(3)]
        elif kind == "sphere":
            fields = [(self.w(k, i), shape_of(fm.u)) for i in range(3)]
            fields += [(self.k(k), shape_of(fm.k)), (self.d0(k), shape_of(fm.disc))]
        else:
            fields = []
        return fields + [(self.f(k), shape_of(fm.offset))]

    def _object_fields(self, j, slabs):
        coef, offset = shape_of(self.formats.coef), shape_of(self.formats.offset)
        fields = []
        for s in range(slabs):
            if not self.slab_horizontal(s):
                fields += [(self.slab_normal(j, s, i), coef) for i in range(3)]
            fields += [(self.f_hi(j, s), offset), (self.f_lo(j, s), offset)]
        return fields + [(self.closed(j), unsigned(2 * slabs))]

    def _colour_fields(self):
        shapes = dict(lod_offset=signed(OFFSET_BITS), haze_offset=signed(OFFSET_BITS),
                      haze_on=unsigned(1), sky_scale=unsigned(SKY_SCALE_BITS))
        fields = [(name, shapes.get(name, unsigned(24))) for name in self.COLOUR]
        fields += [(self.face_rgb(j, f), unsigned(24)) for j, slabs in
                   enumerate(self.slabs) for f in range(2 * slabs)]
        if self.footprint:
            fields += [(self.footprint_step(k, name), Shape.cast(field.shape))
                       for k in range(self.surfaces)
                       for name, field in STEP_LAYOUT]
        return fields

    @property
    def fields(self):
        """(name, shape) in address order."""
        fields = self._rotation_fields()
        fields += [(self.eye(i), shape_of(self.formats.pos)) for i in range(3)]
        for k, kind in enumerate(self.surface_kinds):
            fields += self._surface_fields(k, kind)
        for j, slabs in enumerate(self.slabs):
            fields += self._object_fields(j, slabs)
        fields += [("lam_min", shape_of(self.formats.lam))]
        if self.colour:
            fields += self._colour_fields()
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

    def checked_values(self, values):
        """``values``, a value for every register by name, as a dict in address order.

        Raises
        ------
        ValueError
            If a register is missing, unknown, or its value is not an integer its shape
            holds; the message names it.
        """
        if not isinstance(values, dict):
            raise ValueError(f"register values must be a dict by name, not {values!r}")
        fields = self.fields
        unknown = sorted(set(values) - {name for name, _ in fields})
        if unknown:
            raise ValueError(f"register {unknown[0]!r}: not a register of this map")
        checked = {}
        for name, shape in fields:
            if name not in values:
                raise ValueError(f"register {name!r}: no value given")
            value = values[name]
            lo = -(1 << (shape.width - 1)) if shape.signed else 0
            hi = (1 << (shape.width - 1 if shape.signed else shape.width)) - 1
            if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
                raise ValueError(f"register {name!r}: {value!r} is not an integer in "
                                 f"[{lo}, {hi}]")
            checked[name] = value
        return checked


class RegisterFile(wiring.Component):
    """The shadow, pending and active banks of the frame registers.

    A write (``we`` high) to ``addr`` loads ``data``'s low bits into the shadow register there
    one cycle later: the address is decoded in the cycle between. A write to
    ``register_map.commit_address`` copies the whole shadow bank into the pending bank one
    cycle later, and sets ``pending``. ``swap`` makes the pending bank active, if ``pending``,
    and clears ``pending``; a commit landing in the swap's cycle waits for the next swap.
    Writes to other addresses beyond the map are ignored and counted in ``unknown_writes``,
    which saturates, a cycle later too. ``golden.frames`` gives the timing from the port.
    Reset loads the shadow, pending and active banks with ``reset``, ``pending`` low.

    Parameters
    ----------
    register_map : RegisterMap
    reset : dict or None
        Every register's value at reset, by name, each within its shape (default None: zero).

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

    def __init__(self, register_map, reset=None):
        self._map = register_map
        self._reset = reset
        super().__init__({
            "addr": In(register_map.addr_bits),
            "data": In(register_map.data_bits),
            "we": In(1),
            "swap": In(1),
            "active": Out(register_map.layout, init=reset),
            "pending": Out(1),
            "unknown_writes": Out(16),
        })

    def elaborate(self, platform):
        m = Module()
        init = self._reset
        shadow = Signal(self._map.layout, init=init)
        committed = Signal(self._map.layout, init=init)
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

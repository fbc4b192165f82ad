"""The frame registers: a write port into a shadow bank that takes effect at the next frame.

The host writes (address, data, strobe) at any time; the shadow bank is copied whole into the
active bank when the raster finishes a frame, so that no frame is drawn with half-written
registers. Writes to unknown addresses are ignored and counted in ``unknown_writes``.
"""

from dataclasses import dataclass

from amaranth.hdl import Module, Signal, signed, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.scene import SceneError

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
    """
    formats: object
    surface_kinds: tuple
    counter_bits: int
    rotation: str = "canonical"

    TIMING = ("width", "height", "h_total", "v_total",
              "hsync_start", "hsync_stop", "vsync_start", "vsync_stop")

    @property
    def surfaces(self):
        return len(self.surface_kinds)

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
        fields += [("lam_min", shape_of(fm.lam))]
        fields += [(name, unsigned(self.counter_bits)) for name in self.TIMING]
        return fields

    @property
    def layout(self):
        return data.StructLayout(dict(self.fields))

    @property
    def addresses(self):
        return {name: addr for addr, (name, _) in enumerate(self.fields)}

    @property
    def addr_bits(self):
        return max(1, (len(self.fields)).bit_length())

    @property
    def data_bits(self):
        return max(shape.width for _, shape in self.fields)

    def values(self, regs, timing):
        """Every register's value, by name, for golden ``FrameRegisters`` ``regs`` and a
        ``golden.scene.Timing``. The constants of the specialized forms are exact integer
        products of the quantized registers, so every form computes the same sums. Surface
        units beyond the scene's are disabled: F = 0 never hits.

        Raises
        ------
        SceneError
            If the scene has more surfaces than the hardware has units, a tilted plane for a
            horizontal unit, or a timing larger than the counters hold.
        """
        if len(regs.kinds) > self.surfaces:
            raise SceneError(f"surface: the scene has {len(regs.kinds)} surfaces, but this "
                             f"processor has {self.surfaces} surface units; build it with "
                             f"--surfaces {len(regs.kinds)} or remove surfaces")
        limit = (1 << self.counter_bits) - 1
        if timing.h_total > limit or timing.v_total > limit:
            raise SceneError(f"timing: h_total = {timing.h_total}, v_total = {timing.v_total}; "
                             f"the raster's {self.counter_bits}-bit counters hold totals of at "
                             f"most {limit}")
        a = regs.a
        u3, v0, w0, pitch = regs.view
        values = {f"a{i}": v for i, v in enumerate(a)}
        values.update(u3=u3, v0=v0, w0=w0, pitch=pitch)
        for i in range(3):
            values[f"col0_{i}"] = a[3 * i] * u3
            values[f"base{i}"] = a[3 * i] * u3 + a[3 * i + 1] * v0 + a[3 * i + 2] * w0
            values[f"drow{i}"] = a[3 * i + 1] * pitch
            values[f"dcol{i}"] = a[3 * i + 2] * pitch
        values.update({f"eye{i}": v for i, v in enumerate(regs.eye)})
        one = 1 << self.formats.coef_frac
        for k, kind in enumerate(self.surface_kinds):
            drawn = k < len(regs.kinds)
            if drawn and (regs.kinds[k] == "sphere") != (kind == "sphere"):
                raise SceneError(f"surface[{k}]: surface unit {k} of this processor draws "
                                 f"{'spheres' if kind == 'sphere' else 'planes'}, but the "
                                 f"scene's surface[{k}] is a {regs.kinds[k]}; list the spheres "
                                 f"first and build it with as many sphere units")
            normal = regs.normals[k] if drawn else (0, 0, 0)
            if kind == "horizontal" and drawn and tuple(normal) != (0, one, 0):
                raise SceneError(f"surface[{k}]: surface unit {k} of this processor draws only "
                                 f"horizontal planes, normal (0, 1, 0); list the horizontal "
                                 f"surfaces first or build it with fewer horizontal units")
            name = "w" if kind == "sphere" else "n"
            values.update({f"{name}{k}_{i}": v for i, v in enumerate(normal)})
            values[f"f{k}"] = regs.offsets[k] if drawn else 0
            values[f"k{k}"] = regs.ks[k] if drawn else 0
            values[f"d0_{k}"] = regs.d0s[k] if drawn else 0
        values["lam_min"] = regs.lam_min
        values.update(width=timing.width, height=timing.height, h_total=timing.h_total,
                      v_total=timing.v_total, hsync_start=timing.hsync[0],
                      hsync_stop=timing.hsync[1], vsync_start=timing.vsync[0],
                      vsync_stop=timing.vsync[1])
        return values

    def writes(self, regs, timing):
        """The host's write sequence, [(address, data)], every register once."""
        values = self.values(regs, timing)
        return [(addr, values[name] & ((1 << shape.width) - 1))
                for addr, (name, shape) in enumerate(self.fields)]


class RegisterFile(wiring.Component):
    """Shadow and active banks of the frame registers.

    A write (``we`` high) to ``addr`` loads ``data``'s low bits into the shadow register there
    one cycle later: the address is decoded in the cycle between. ``swap`` copies the whole
    shadow bank, before the write landing in that cycle, into ``active``. Writes to addresses
    beyond the map are ignored and counted in ``unknown_writes``, which saturates, a cycle
    later too.

    Parameters
    ----------
    register_map : RegisterMap

    Members
    -------
    addr, data, we : In
        The host's write port.
    swap : In(1)
    active : Out(register_map.layout)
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
            "unknown_writes": Out(16),
        })

    def elaborate(self, platform):
        m = Module()
        shadow = Signal(self._map.layout)
        # The write is decoded in a cycle of its own, into one select flip-flop per register,
        # each placed beside its register: the decoder's fan-out to the whole bank, across the
        # die, was the critical path on ECP5-85k (7.4 ns, 6.4 of it routing).
        fields = self._map.fields
        select = Signal(len(fields))
        unknown = Signal()
        data = Signal.like(self.data, name="data_q", reset_less=True)
        m.d.sync += [
            data.eq(self.data),
            unknown.eq(self.we & (self.addr >= len(fields))),
            *(select[addr].eq(self.we & (self.addr == addr)) for addr in range(len(fields))),
        ]
        for addr, (name, shape) in enumerate(fields):
            with m.If(select[addr]):
                m.d.sync += shadow[name].eq(data[:shape.width])
        with m.If(unknown & (self.unknown_writes != 0xFFFF)):
            m.d.sync += self.unknown_writes.eq(self.unknown_writes + 1)
        with m.If(self.swap):
            m.d.sync += self.active.eq(shadow)
        return m

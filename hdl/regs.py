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
    surfaces : int
        K, the number of surface units.
    counter_bits : int
        Width of the raster's column and line counters and of the timing registers.
    """
    formats: object
    surfaces: int
    counter_bits: int

    TIMING = ("width", "height", "h_total", "v_total",
              "hsync_start", "hsync_stop", "vsync_start", "vsync_stop")

    @property
    def fields(self):
        """(name, shape) in address order."""
        fm = self.formats
        coef, view, pos, offset = (shape_of(f) for f in (fm.coef, fm.view, fm.pos, fm.offset))
        fields = [(f"a{i}", coef) for i in range(9)]
        fields += [(f"eye{i}", pos) for i in range(3)]
        fields += [(name, view) for name in ("u3", "v0", "w0", "pitch")]
        for k in range(self.surfaces):
            fields += [(f"n{k}_{i}", coef) for i in range(3)] + [(f"f{k}", offset)]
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

    def writes(self, regs, timing):
        """The host's write sequence, [(address, data)], for golden ``FrameRegisters`` ``regs``
        and a ``golden.scene.Timing``; surface units beyond the scene's are disabled (n = 0 and
        F = 0 can never hit).

        Raises
        ------
        SceneError
            If the scene has more surfaces than the hardware has units, or a timing larger than
            the counters hold.
        """
        if len(regs.normals) > self.surfaces:
            raise SceneError(f"surface: the scene has {len(regs.normals)} surfaces, but this "
                             f"processor has {self.surfaces} surface units; build it with "
                             f"--surfaces {len(regs.normals)} or remove surfaces")
        limit = 1 << self.counter_bits
        if timing.h_total > limit or timing.v_total > limit:
            raise SceneError(f"timing: h_total = {timing.h_total}, v_total = {timing.v_total}; "
                             f"the raster counters hold at most {limit}")
        values = {f"a{i}": v for i, v in enumerate(regs.a)}
        values.update({f"eye{i}": v for i, v in enumerate(regs.eye)})
        values.update(zip(("u3", "v0", "w0", "pitch"), regs.view))
        for k in range(self.surfaces):
            normal = regs.normals[k] if k < len(regs.normals) else (0, 0, 0)
            values.update({f"n{k}_{i}": v for i, v in enumerate(normal)})
            values[f"f{k}"] = regs.offsets[k] if k < len(regs.offsets) else 0
        values.update(width=timing.width, height=timing.height, h_total=timing.h_total,
                      v_total=timing.v_total, hsync_start=timing.hsync[0],
                      hsync_stop=timing.hsync[1], vsync_start=timing.vsync[0],
                      vsync_stop=timing.vsync[1])
        addresses = self.addresses
        return [(addresses[name], values[name] & ((1 << shape.width) - 1))
                for name, shape in self.fields]


class RegisterFile(wiring.Component):
    """Shadow and active banks of the frame registers.

    A write (``we`` high) to ``addr`` loads ``data``'s low bits into the shadow register there;
    ``swap`` copies the whole shadow bank, before that cycle's write, into ``active``. Writes to
    addresses beyond the map are ignored and counted in ``unknown_writes``, which saturates.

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
        known = Signal()
        with m.Switch(self.addr):
            for addr, (name, shape) in enumerate(self._map.fields):
                with m.Case(addr):
                    m.d.comb += known.eq(1)
                    with m.If(self.we):
                        m.d.sync += shadow[name].eq(self.data[:shape.width])
        with m.If(self.we & ~known & (self.unknown_writes != 0xFFFF)):
            m.d.sync += self.unknown_writes.eq(self.unknown_writes + 1)
        with m.If(self.swap):
            m.d.sync += self.active.eq(shadow)
        return m

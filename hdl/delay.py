from amaranth.hdl import Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out


__all__ = ["Delay"]


class Delay(wiring.Component):
    """A shift register: ``o`` is ``i`` from ``depth`` cycles ago (a wire when ``depth`` is 0).

    Parameters
    ----------
    shape : shape-like
    depth : int
    """

    def __init__(self, shape, depth):
        if depth < 0:
            raise ValueError(f"delay depth must be non-negative, not {depth!r}")
        self._depth = depth
        super().__init__({"i": In(shape), "o": Out(shape)})

    @property
    def latency(self):
        return self._depth

    def elaborate(self, platform):
        m = Module()
        prev = self.i
        for n in range(self._depth):
            stage = Signal.like(self.o, name=f"d{n}")
            m.d.sync += stage.eq(prev)
            prev = stage
        m.d.comb += self.o.eq(prev)
        return m

"""The colour stage's logarithm, ``golden.logarithm``'s L(x) by its table."""

from amaranth.hdl import Cat, Module, Shape, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.logarithm import LOG_FRAC, LOG_MANTISSA_BITS, LOG_TABLE


__all__ = ["Log2"]


class Log2(wiring.Component):
    """L(x) of ``golden.logarithm.log2_fixed``: e·2**LOG_FRAC plus ``LOG_TABLE``'s entry for the
    ``LOG_MANTISSA_BITS`` bits after x's leading one, e its position; L(0) = 0.

    Four stages: x registered; the position of its leading one; x shifted to it, the bits
    after it; the table. One logarithm per clock.

    Parameters
    ----------
    width : int
        Width of the unsigned x.

    Members
    -------
    x : In(width)
    log : Out(log_shape(width))

    Raises
    ------
    ValueError
        If x has no more bits than the table reads after its leading one.
    """

    def __init__(self, *, width):
        self.latency_for(width=width)
        self._width = width
        super().__init__({"x": In(width), "log": Out(self.log_shape(width))})

    @staticmethod
    def log_shape(width):
        """The shape of L(x) for x of ``width`` bits."""
        return unsigned(LOG_FRAC + Shape.cast(range(width)).width)

    @staticmethod
    def latency_for(*, width):
        if width <= LOG_MANTISSA_BITS:
            raise ValueError(f"log2 width must be more than {LOG_MANTISSA_BITS} bits, not "
                             f"{width!r}")
        return 4

    @property
    def latency(self):
        return self.latency_for(width=self._width)

    def elaborate(self, platform):
        m = Module()
        width = self._width
        x = Signal(width, name="x_reg")
        m.d.sync += x.eq(self.x)
        lead = Signal(range(width))
        for i in range(width):
            with m.If(x[i]):
                m.d.comb += lead.eq(i)
        e, x_e = Signal.like(lead, name="e"), Signal.like(x, name="x_e")
        m.d.sync += [e.eq(lead), x_e.eq(x)]
        normalize = Signal(range(width))
        normal = Signal(width)
        m.d.comb += [normalize.eq(width - 1 - e), normal.eq(x_e << normalize)]
        mantissa, e_m = Signal(LOG_MANTISSA_BITS), Signal.like(e, name="e_m")
        m.d.sync += [mantissa.eq(normal[width - 1 - LOG_MANTISSA_BITS:width - 1]), e_m.eq(e)]
        fraction = Signal(LOG_FRAC)
        with m.Switch(mantissa):
            for k, entry in enumerate(LOG_TABLE):
                with m.Case(k):
                    m.d.comb += fraction.eq(entry)
        m.d.sync += self.log.eq(Cat(fraction, e_m))
        return m

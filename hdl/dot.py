from amaranth.hdl import Module, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out


__all__ = ["DotProduct3"]


class DotProduct3(wiring.Component):
    """A three-term signed dot product, truncated: ``y = (a·b) >> shift``.

    Latency 2 (the three exact products registered, then their sum shifted and registered),
    one result per clock. The shift is arithmetic, so the sum is rounded towards minus infinity;
    ``y`` keeps the low bits of the shifted sum, so the caller's ranges must make it fit.

    Parameters
    ----------
    a_shape, b_shape : signed shapes
        Shapes of the elements of ``a`` and ``b``.
    y_shape : signed shape
    shift : int

    Members
    -------
    a, b : In(ArrayLayout(.., 3))
    y : Out(y_shape)
    """

    latency = 2

    def __init__(self, a_shape, b_shape, y_shape, shift):
        if shift < 0:
            raise ValueError(f"dot-product shift must be non-negative, not {shift!r}")
        self._shift = shift
        super().__init__({
            "a": In(data.ArrayLayout(a_shape, 3)),
            "b": In(data.ArrayLayout(b_shape, 3)),
            "y": Out(y_shape),
        })

    def elaborate(self, platform):
        m = Module()
        width = self.a.shape().elem_shape.width + self.b.shape().elem_shape.width
        products = [Signal(signed(width), name=f"p{i}") for i in range(3)]
        for i, p in enumerate(products):
            m.d.sync += p.eq(self.a[i] * self.b[i])
        # Three products need two more bits; the sum is exact before the shift.
        total = Signal(signed(width + 2))
        m.d.comb += total.eq(products[0] + products[1] + products[2])
        m.d.sync += self.y.eq(total >> self._shift)
        return m

from amaranth.hdl import Module, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .delay import Delay
from . import multiply
from .multiply import registered_partial_products


__all__ = ["DotProduct"]


class DotProduct(wiring.Component):
    """A signed dot product of ``terms`` terms, plus an optional exact bias, truncated:
    ``y = (a·b + bias) >> shift``.

    Latency 4, one result per clock: the operands registered beside the multipliers, the
    partial products of each term registered (one hardware multiplier each,
    ``hdl.multiply``), then each term's exact product, then the sum of the terms shifted. The shift is arithmetic, so the sum is rounded towards minus infinity;
    ``y`` keeps the low bits of the shifted sum, so the caller's ranges must make it fit.

    Parameters
    ----------
    terms : int
    a_shape, b_shape : signed shapes
        Shapes of the elements of ``a`` and ``b``.
    y_shape : signed shape
    shift : int
    bias_shape : signed shape or None
        With a shape, the ``bias`` input is added to the products before the shift.

    Members
    -------
    a, b : In(ArrayLayout(.., terms))
    bias : In(bias_shape), only with ``bias_shape``
    y : Out(y_shape)
    """

    latency = multiply.LATENCY + 2

    def __init__(self, terms, a_shape, b_shape, y_shape, shift, bias_shape=None):
        if not isinstance(terms, int) or terms < 1:
            raise ValueError(f"a dot product needs at least one term, not {terms!r}")
        if shift < 0:
            raise ValueError(f"dot-product shift must be non-negative, not {shift!r}")
        self._terms = terms
        self._shift = shift
        ports = {
            "a": In(data.ArrayLayout(a_shape, terms)),
            "b": In(data.ArrayLayout(b_shape, terms)),
            "y": Out(y_shape),
        }
        if bias_shape is not None:
            ports["bias"] = In(bias_shape)
        super().__init__(ports)

    def elaborate(self, platform):
        m = Module()
        width = self.a.shape().elem_shape.width + self.b.shape().elem_shape.width
        addends = []
        for i in range(self._terms):
            p = Signal(signed(width), name=f"p{i}")
            m.d.sync += p.eq(registered_partial_products(m, self.a[i], self.b[i], f"t{i}",
                                                         width, platform))
            addends.append(p)
        if hasattr(self, "bias"):
            # The bias meets the exact products.
            m.submodules.bias_delay = bias = Delay(self.bias.shape(), multiply.LATENCY + 1)
            m.d.comb += bias.i.eq(self.bias)
            addends.append(bias.o)
            width = max(width, self.bias.shape().width)
        # The sum is exact before the shift: log2(addends) more bits.
        total = Signal(signed(width + (len(addends) - 1).bit_length()))
        m.d.comb += total.eq(sum(addends))
        m.d.sync += self.y.eq(total.shift_right(self._shift))
        return m

# amaranth: UnusedElaboratable=no
# (The partial products are built in __init__ for the latency; a dot product that is only
# described, for its latency, is never elaborated.)
from amaranth.hdl import Module, Shape, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .delay import Delay
from .multiply import PartialProducts


__all__ = ["DotProduct"]


class DotProduct(wiring.Component):
    """A signed dot product of ``terms`` terms, plus an optional exact bias, truncated:
    ``y = (a·b + bias) >> shift``.

    One result per clock. The operands are registered beside the multipliers and the partial
    products of every term registered (one hardware multiplier each,
    ``hdl.multiply.PartialProducts``); then a tree of two-input adders, one level a cycle, sums
    them and the bias, and its last level registers the shifted sum. ``latency`` is the
    partial products' latency plus the tree's depth, the
    base-2 logarithm of the number of addends rounded up (at least 1). The shift is
    arithmetic, so the sum is rounded towards minus infinity; ``y`` keeps the low bits of the
    shifted sum, so the caller's ranges must make it fit.

    Parameters
    ----------
    terms : int
    a_shape, b_shape : shapes
        Shapes of the elements of ``a`` and ``b``.
    y_shape : shape
    shift : int
    bias_shape : shape or None
        With a shape, the ``bias`` input is added to the products before the shift.

    Members
    -------
    a, b : In(ArrayLayout(.., terms))
    bias : In(bias_shape), only with ``bias_shape``
    y : Out(y_shape)
    """

    def __init__(self, *, terms, a_shape, b_shape, y_shape, shift, bias_shape=None):
        if not isinstance(terms, int) or terms < 1:
            raise ValueError(f"a dot product needs at least one term, not {terms!r}")
        if shift < 0:
            raise ValueError(f"dot-product shift must be non-negative, not {shift!r}")
        self._shift = shift
        a_shape, b_shape = Shape.cast(a_shape), Shape.cast(b_shape)
        width = a_shape.width + b_shape.width
        if bias_shape is not None:
            width = max(width, Shape.cast(bias_shape).width)
        # The sum is exact before the shift: log2(terms + 1) more bits.
        self._width = width + terms.bit_length()
        self._products = [PartialProducts(a_shape=a_shape, b_shape=b_shape, width=self._width)
                          for _ in range(terms)]
        addends = terms * self._products[0].count + (bias_shape is not None)
        self._levels = max(1, (addends - 1).bit_length())
        ports = {
            "a": In(data.ArrayLayout(a_shape, terms)),
            "b": In(data.ArrayLayout(b_shape, terms)),
            "y": Out(y_shape),
        }
        if bias_shape is not None:
            ports["bias"] = In(bias_shape)
        super().__init__(ports)

    @property
    def latency(self):
        return self._products[0].latency + self._levels

    def elaborate(self, platform):
        m = Module()
        width = self._width
        addends = []
        for i, products in enumerate(self._products):
            m.submodules[f"t{i}"] = products
            m.d.comb += [products.a.eq(self.a[i]), products.b.eq(self.b[i])]
            addends += products.terms
        if "bias" in self.signature.members:
            # The bias meets the partial products.
            m.submodules.bias_delay = bias = Delay(self.bias.shape(),
                                                   self._products[0].latency)
            m.d.comb += bias.i.eq(self.bias)
            addends.append(bias.o)
        for level in range(self._levels - 1):
            sums = []
            for k in range(0, len(addends), 2):
                # Every sum keeps width bits: modulo 2**width it is exact.
                total = Signal(signed(width), name=f"s{level}_{k // 2}", reset_less=True)
                m.d.sync += total.eq(sum(addends[k:k + 2]))
                sums.append(total)
            addends = sums
        assert len(addends) <= 2
        total = Signal(signed(width), name="total")
        m.d.comb += total.eq(sum(addends))
        m.d.sync += self.y.eq(total.shift_right(self._shift))
        return m

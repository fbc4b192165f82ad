from amaranth.hdl import Module, Shape, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .delay import Delay
from .multiply import PartialProducts


__all__ = ["DotProduct"]


def _adder_tree(terms, a_shape, b_shape, bias_shape):
    """The width of the exact sum, and the depth of the tree of two-input adders that forms it
    from the partial products and the bias."""
    width = Shape.cast(a_shape).width + Shape.cast(b_shape).width
    if bias_shape is not None:
        width = max(width, Shape.cast(bias_shape).width)
    addends = terms * PartialProducts.count_for(a_shape=a_shape, b_shape=b_shape) + \
        (bias_shape is not None)
    # The sum is exact before the shift: log2(terms + 1) more bits.
    return width + terms.bit_length(), max(1, (addends - 1).bit_length())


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
        self._latency = self.latency_for(terms=terms, a_shape=a_shape, b_shape=b_shape,
                                         y_shape=y_shape, shift=shift, bias_shape=bias_shape)
        self._terms, self._shift = terms, shift
        self._a_shape, self._b_shape = Shape.cast(a_shape), Shape.cast(b_shape)
        self._width, self._levels = _adder_tree(terms, a_shape, b_shape, bias_shape)
        ports = {
            "a": In(data.ArrayLayout(a_shape, terms)),
            "b": In(data.ArrayLayout(b_shape, terms)),
            "y": Out(y_shape),
        }
        if bias_shape is not None:
            ports["bias"] = In(bias_shape)
        super().__init__(ports)

    @staticmethod
    def latency_for(*, terms, a_shape, b_shape, y_shape, shift, bias_shape=None):
        """The latency of a ``DotProduct`` of these parameters.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if not isinstance(terms, int) or terms < 1:
            raise ValueError(f"a dot product needs at least one term, not {terms!r}")
        if shift < 0:
            raise ValueError(f"dot-product shift must be non-negative, not {shift!r}")
        width, levels = _adder_tree(terms, a_shape, b_shape, bias_shape)
        return PartialProducts.latency_for(a_shape=a_shape, b_shape=b_shape, width=width) + levels

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        width = self._width
        addends = []
        for i in range(self._terms):
            m.submodules[f"t{i}"] = products = PartialProducts(
                a_shape=self._a_shape, b_shape=self._b_shape, width=width)
            m.d.comb += [products.a.eq(self.a[i]), products.b.eq(self.b[i])]
            addends += products.terms
        if "bias" in self.signature.members:
            # The bias meets the partial products.
            m.submodules.bias_delay = bias = Delay(self.bias.shape(), products.latency)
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

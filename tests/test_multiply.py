import numpy as np
import pytest
from amaranth.hdl import Module, Signal, signed, unsigned

from hdl.multiply import CHUNK_BITS, PartialProducts
from tests.rtl import run_pipeline


class _Sum(PartialProducts):
    """The partial products and the sum of their terms modulo 2**width, as a port."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.total = Signal(kwargs["width"])

    def elaborate(self, platform):
        m = super().elaborate(platform)
        outer = Module()
        outer.submodules.products = m
        outer.d.comb += self.total.eq(sum(self.terms))
        return outer


@pytest.mark.parametrize("a_shape, b_shape, pieces", [
    (signed(18), signed(18), 1),            # one hardware multiplier
    (signed(27), signed(37), 2 * 3),        # 17 + 10 bits, 17 + 17 + 3 bits
    (unsigned(20), signed(40), 2 * 3),      # 17 + 3 bits (unsigned), 17 + 17 + 6 bits
])
def test_terms_sum_to_the_product(a_shape, b_shape, pieces):
    width = a_shape.width + b_shape.width
    dut = _Sum(a_shape=a_shape, b_shape=b_shape, width=width)
    assert dut.count == pieces and dut.latency == 2 and CHUNK_BITS == 17
    rng = np.random.default_rng(width)

    def operands(shape, n):
        low = -(1 << shape.width - 1) if shape.signed else 0
        high = (1 << shape.width - 1) if shape.signed else 1 << shape.width
        edges = [low, high - 1, 0, 1, -1 if shape.signed else 2]
        return edges + [int(x) for x in rng.integers(low, high, n - len(edges))]

    a, b = operands(a_shape, 200), operands(b_shape, 200)
    got = run_pipeline(dut, [[(dut.a, x), (dut.b, y)] for x, y in zip(a, b)],
                       {"total": dut.total}, dut.latency)
    mask = (1 << width) - 1
    assert [g["total"] for g in got] == [(x * y) & mask for x, y in zip(a, b)]

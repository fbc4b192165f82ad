"""The square root against golden.fixed.isqrt and math.isqrt: exhaustive at reduced widths,
perfect squares, their neighbours and seeded random values at the sphere unit's width."""

import math
import re

import numpy as np
import pytest
from amaranth.hdl import Fragment

from golden.fixed import isqrt
from golden.formats import Formats
from hdl.sqrt import SquareRoot
from tests.rtl import run_pipeline


#: The sphere unit's radicand: the discriminant, which is non-negative where it is taken.
FULL_BITS = Formats().disc.width - 1
#: golden.fixed.isqrt is exact below this.
GOLDEN_LIMIT = 1 << 62


def rtl_isqrt(x_bits, xs):
    dut = SquareRoot(x_bits=x_bits)
    got = run_pipeline(dut, [[(dut.x, int(x))] for x in xs], {"r": dut.r}, dut.latency)
    return [o["r"] for o in got]


def golden_isqrt(x_bits, xs):
    return isqrt(np.array(xs, dtype=np.int64)).tolist()


IMPLEMENTATIONS = {"golden": golden_isqrt, "rtl": rtl_isqrt}


def corners(bits):
    """0, 1, 2**bits - 1, and n^2 - 1, n^2, n^2 + 1 for n near every power of two and near
    the largest root, where they fit ``bits``."""
    top = math.isqrt((1 << bits) - 1)
    roots = {n for j in range(bits // 2 + 1) for n in ((1 << j) - 1, 1 << j, (1 << j) + 1)}
    roots |= {top - 2, top - 1, top, top + 1}
    values = {0, 1, (1 << bits) - 1}
    values |= {n * n + d for n in roots for d in (-1, 0, 1)}
    return sorted(v for v in values if 0 <= v < 1 << bits)


def spread(rng, bits, count):
    """Seeded values, half uniform over ``bits``, half with a uniformly random bit length."""
    uniform = [int(x) for x in rng.integers(0, 1 << bits, count // 2, dtype=np.uint64)]
    lengths = rng.integers(1, bits + 1, count - count // 2)
    scaled = [int(rng.integers(1 << (n - 1), 1 << n, dtype=np.uint64)) for n in lengths]
    return uniform + scaled


@pytest.mark.parametrize("x_bits", range(2, 13))
def test_exhaustive_reduced_width(x_bits):
    xs = range(1 << x_bits)
    assert rtl_isqrt(x_bits, xs) == [math.isqrt(x) for x in xs]


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
def test_corners_and_random_full_width(impl):
    xs = corners(FULL_BITS) + spread(np.random.default_rng(11), FULL_BITS, 300)
    # The corners include a perfect square and both its neighbours near the top.
    top = math.isqrt((1 << FULL_BITS) - 1)
    assert {top * top - 1, top * top, top * top + 1, (1 << FULL_BITS) - 1} <= set(xs)
    assert IMPLEMENTATIONS[impl](FULL_BITS, xs) == [math.isqrt(x) for x in xs]


def test_golden_to_its_limit():
    # float64 carries 53 bits: above 2**53 its square root of n^2 - 1 rounds to n, which the
    # correction must undo.
    bits = GOLDEN_LIMIT.bit_length() - 1
    xs = corners(bits) + spread(np.random.default_rng(12), bits, 100000)
    assert max(xs) == GOLDEN_LIMIT - 1
    assert golden_isqrt(bits, xs) == [math.isqrt(x) for x in xs]


@pytest.mark.parametrize("x_bits", [2, 3, 10, FULL_BITS])
def test_root_width(x_bits):
    dut = SquareRoot(x_bits=x_bits)
    Fragment.get(dut, None)
    assert len(dut.r) == math.isqrt((1 << x_bits) - 1).bit_length()
    assert dut.latency == SquareRoot.latency_for(x_bits=x_bits) == len(dut.r)


@pytest.mark.parametrize("x_bits", [1, 0, 4.0])
def test_refuses_bad_width(x_bits):
    with pytest.raises(ValueError, match=r"^square-root width must be an integer of at least 2, "
                                         rf"not {re.escape(repr(x_bits))}$"):
        SquareRoot.latency_for(x_bits=x_bits)

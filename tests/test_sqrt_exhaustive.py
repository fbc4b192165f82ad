"""The square root in Verilator: every radicand at 24 bits, and at the sphere unit's width
TestFloat's boundary patterns, perfect squares and their neighbours, and weighted random
radicands, against roots computed here (golden.fixed.isqrt must give the same)."""

import math

import numpy as np
import pytest

from golden.fixed import isqrt
from golden.formats import Formats
from hdl.sqrt import SquareRoot
from tests.verilated_unit import VerilatedUnit


EXHAUSTIVE_BITS = 24
#: The sphere unit's radicand: the discriminant, which is non-negative where it is taken.
FULL_BITS = Formats().disc.width - 1
#: Weighted random radicands at full width.
RANDOM = 1 << 20
SEED = 16


def verilated_isqrt(x_bits, x, skew=0):
    """The square root in Verilator, one radicand per clock, its root sampled ``skew``
    cycles after its latency."""
    dut = SquareRoot(x_bits=x_bits)
    return VerilatedUnit(dut).run({"x": x}, dut.latency + skew)["r"].astype(np.int64)


def golden_isqrt(x_bits, x):
    return isqrt(x)


IMPLEMENTATIONS = {"golden": golden_isqrt, "verilator": verilated_isqrt}


def check(x, got, want):
    """Assert that every root matches, naming the first that does not."""
    bad = np.flatnonzero(got != want)
    assert bad.size == 0, (f"{bad.size} of {len(x)} roots differ; the first, of "
                           f"{x[bad[0]]}: {got[bad[0]]}, want {want[bad[0]]}")


def boundary(bits):
    """TestFloat's patterns for an unsigned ``bits``-bit operand: every single bit set or
    clear, every run of ones from the bottom and from the top, each with its neighbours ±1,
    where they fit."""
    top = 1 << bits
    seeds = set()
    for k in range(bits + 1):
        seeds |= {(1 << k) % top, top - 1 - (1 << k) % top, (1 << k) - 1, top - (1 << k)}
    return {s + d for s in seeds for d in (-1, 0, 1) if 0 <= s + d < top}


def full_width_cases():
    """The patterns of x, n^2 - 1, n^2 and n^2 + 1 for every pattern n of the root's width
    and n near the largest root, then seeded random radicands of a uniformly random bit
    length; and how many patterns."""
    top = 1 << FULL_BITS
    largest = math.isqrt(top - 1)
    roots = boundary(largest.bit_length()) | {largest - 1, largest, largest + 1}
    patterns = boundary(FULL_BITS) | {n * n + d for n in roots for d in (-1, 0, 1)}
    patterns = sorted(v for v in patterns if 0 <= v < top)
    rng = np.random.default_rng(SEED)
    length = rng.integers(1, FULL_BITS + 1, RANDOM)
    low = rng.integers(0, 1 << 62, RANDOM) & ((1 << (length - 1)) - 1)
    return np.concatenate([patterns, (1 << (length - 1)) | low]), len(patterns)


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
def test_every_radicand_24_bits(impl):
    x = np.arange(1 << EXHAUSTIVE_BITS)
    # floor(sqrt(x)) is r for the 2r + 1 radicands r^2 .. (r + 1)^2 - 1.
    roots = np.arange(1 << EXHAUSTIVE_BITS // 2)
    want = np.repeat(roots, 2 * roots + 1)
    check(x, IMPLEMENTATIONS[impl](EXHAUSTIVE_BITS, x), want)


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
def test_patterns_full_width(impl):
    x, n_patterns = full_width_cases()
    top = math.isqrt((1 << FULL_BITS) - 1)
    assert {0, 1, top * top - 1, top * top, (1 << FULL_BITS) - 1} <= set(x[:n_patterns].tolist())
    want = np.array([math.isqrt(v) for v in x.tolist()])
    check(x, IMPLEMENTATIONS[impl](FULL_BITS, x), want)


@pytest.mark.parametrize("skew", [-1, 1])
def test_skewed_sampling_is_caught(skew):
    x, n_patterns = full_width_cases()
    x = x[:n_patterns]
    want = np.array([math.isqrt(v) for v in x.tolist()])
    with pytest.raises(AssertionError, match=r"^\d+ of \d+ roots differ; the first, of \d+: "):
        check(x, verilated_isqrt(FULL_BITS, x, skew), want)

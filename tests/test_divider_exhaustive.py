"""The divider in Verilator: every (F, G) at 12 bits, and at the plane's and the sphere's full
widths every combination of TestFloat's boundary patterns plus weighted random operands.

The expected values are computed here from the definition, floor(|F|·2**shift / |G|), in
int64 at 12 bits and in Python's integers at full width; golden.fixed.divide_int, the
specification, must give the same on the same cases.
"""

import numpy as np
import pytest

from golden.fixed import divide_int
from golden.formats import Formats
from hdl.divider import Divider
from tests.verilated_unit import VerilatedUnit


F = Formats()
#: (f_bits, g_bits, q_bits, shift). At 12 bits the shape of the plane's divider (q as wide as
#: F, the shift below G's width): N = |F|·2**8 reaches 2**19, so quotients overflow 12 bits
#: where |F| >= 16·|G|, fall to zero where |G| > 256·|F|, and take every 12-bit value between.
EXHAUSTIVE = (12, 12, 12, 8)
FULL = {"plane": (F.offset.width, F.g.width, F.lam.width, F.div_shift),
        "sphere": (F.offset.width, F.sphere_g.width, F.lam.width, F.sphere_div_shift)}
#: Weighted random (F, G) pairs per full-width divider.
RANDOM = 1 << 20
SEED = 15


def definition(f, g, q_bits, shift):
    """(q, meets, overflow) from the divider's definition, in the arithmetic of ``f`` and
    ``g``'s dtype (object for Python's integers)."""
    meets = (f != 0) & (g != 0) & ((f < 0) == (g < 0))
    q = (abs(f) << shift) // np.where(g == 0, 1, abs(g))
    overflow = meets & (q >= 1 << q_bits)
    return np.where(meets & ~overflow, q, 0).astype(np.int64), meets, overflow


def verilated_divide(widths, f, g, skew=0):
    """The divider in Verilator, one (F, G) per clock, its outputs sampled ``skew`` cycles
    after its latency."""
    f_bits, g_bits, q_bits, shift = widths
    dut = Divider(f_bits=f_bits, g_bits=g_bits, q_bits=q_bits, shift=shift)
    out = VerilatedUnit(dut).run({"f": f, "g": g}, dut.latency + skew)
    return out["q"].astype(np.int64), out["meets"].astype(bool), out["overflow"].astype(bool)


def golden_divide(widths, f, g):
    return divide_int(f, g, *widths[2:])


IMPLEMENTATIONS = {"golden": golden_divide, "verilator": verilated_divide}


def check(f, g, got, want):
    """Assert that every output of every case matches, naming the first that does not."""
    bad = np.flatnonzero(np.any([a != b for a, b in zip(got, want)], axis=0))
    assert bad.size == 0, (
        f"{bad.size} of {len(f)} cases differ; the first, (F, G) = ({f[bad[0]]}, "
        f"{g[bad[0]]}): (q, meets, overflow) = {tuple(int(x[bad[0]]) for x in got)}, "
        f"want {tuple(int(x[bad[0]]) for x in want)}")


def every_pair(f_bits, g_bits):
    f = np.arange(-(1 << f_bits - 1), 1 << f_bits - 1)
    g = np.arange(-(1 << g_bits - 1), 1 << g_bits - 1)
    return np.repeat(f, len(g)), np.tile(g, len(f))


def boundary(bits):
    """TestFloat's integer patterns for a signed ``bits``-bit operand: every single bit set or
    clear, every run of ones from the bottom and from the top, each with its neighbours ±1
    (wrapping at the width), read as two's complement, and their negations where they fit."""
    top = 1 << bits
    seeds = set()
    for k in range(bits + 1):
        seeds |= {(1 << k) % top, top - 1 - (1 << k) % top, (1 << k) - 1, top - (1 << k)}
    raw = {(s + d) % top for s in seeds for d in (-1, 0, 1)}
    values = {v - top if v >= top >> 1 else v for v in raw}
    values |= {-v for v in values if -v < top >> 1}
    return np.array(sorted(values))


def weighted_random(rng, bits, count):
    """Seeded signed operands, half uniform over ``bits``, half of a uniformly random
    magnitude bit length (0 to bits - 1) and a random sign."""
    uniform = rng.integers(-(1 << bits - 1), 1 << bits - 1, count)
    length = rng.integers(0, bits, count)
    low = rng.integers(0, 1 << 62, count) & ((1 << np.maximum(length - 1, 0)) - 1)
    scaled = np.where(length > 0, (1 << np.maximum(length - 1, 0)) | low, 0)
    scaled = np.where(rng.random(count) < 0.5, scaled, -scaled)
    return np.where(rng.random(count) < 0.5, uniform, scaled)


def outcomes(q, meets, overflow):
    """How often each outcome occurs among the cases."""
    fits = meets & ~overflow
    return dict(misses=int((~meets).sum()), overflows=int(overflow.sum()),
                zero=int((fits & (q == 0)).sum()), quotients=int((fits & (q > 0)).sum()))


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
def test_every_pair_12_bits(impl):
    f, g = every_pair(*EXHAUSTIVE[:2])
    assert len(f) == 1 << 24
    want = definition(f, g, *EXHAUSTIVE[2:])
    seen = outcomes(*want)
    assert min(seen.values()) > 0, seen
    assert np.bitwise_or.reduce(want[0]) == (1 << EXHAUSTIVE[2]) - 1
    check(f, g, IMPLEMENTATIONS[impl](EXHAUSTIVE, f, g), want)


def full_width_cases(kind):
    """Every combination of the boundary patterns of F and of G, then the random pairs."""
    f_bits, g_bits = FULL[kind][:2]
    f_patterns, g_patterns = boundary(f_bits), boundary(g_bits)
    rng = np.random.default_rng(SEED)
    f = np.concatenate([np.repeat(f_patterns, len(g_patterns)),
                        weighted_random(rng, f_bits, RANDOM)])
    g = np.concatenate([np.tile(g_patterns, len(f_patterns)),
                        weighted_random(rng, g_bits, RANDOM)])
    return f, g, len(f_patterns) * len(g_patterns)


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
@pytest.mark.parametrize("kind", sorted(FULL))
def test_patterns_full_width(impl, kind):
    f_bits, g_bits, q_bits, shift = FULL[kind]
    f, g, n_patterns = full_width_cases(kind)
    for values, bits in ((f[:n_patterns], f_bits), (g[:n_patterns], g_bits)):
        named = {0, 1, -1, (1 << bits - 1) - 1, -(1 << bits - 1)}
        named |= {s * ((1 << k) + d) for k in range(bits - 1) for d in (-1, 0, 1)
                  for s in (-1, 1)}
        assert named <= set(values.tolist())
    want = definition(f.astype(object), g.astype(object), q_bits, shift)
    for part in (slice(None, n_patterns), slice(n_patterns, None)):
        seen = outcomes(*(x[part] for x in want))
        assert min(seen.values()) > 100, seen
    check(f, g, IMPLEMENTATIONS[impl](FULL[kind], f, g), want)


@pytest.mark.parametrize("skew", [-1, 1])
def test_skewed_sampling_is_caught(skew):
    # One cycle early or late, each output belongs to the neighbouring case: the comparison
    # must tell, which shows that the outputs appear exactly ``latency`` cycles after.
    f, g, n_patterns = full_width_cases("plane")
    f, g = f[:n_patterns], g[:n_patterns]
    want = definition(f.astype(object), g.astype(object), *FULL["plane"][2:])
    with pytest.raises(AssertionError, match=r"^\d+ of \d+ cases differ; the first, "
                                             r"\(F, G\) = \(-?\d+, -?\d+\): "):
        check(f, g, verilated_divide(FULL["plane"], f, g, skew), want)

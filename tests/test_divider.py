"""The divider against golden.fixed.divide_int: hand-worked vectors, exhaustive at reduced
widths, random and named corner cases at full width."""

import itertools

import numpy as np
import pytest
from amaranth.sim import Simulator

from golden.fixed import divide_int
from golden.formats import Formats
from hdl.divider import Divider


F = Formats()
FULL = (F.offset.width, F.g.width, F.lam.width, F.div_shift)
SMALL = (6, 6, 4, 2)


def rtl_divide(widths, fs, gs):
    """Push every (F, G) through the divider, one per clock; returns (q, meets, overflow)
    arrays."""
    f_bits, g_bits, q_bits, shift = widths
    dut = Divider(f_bits=f_bits, g_bits=g_bits, q_bits=q_bits, shift=shift)
    got = []

    async def testbench(ctx):
        n = len(fs)
        for t in range(n + dut.latency):
            if t < n:
                ctx.set(dut.f, int(fs[t]))
                ctx.set(dut.g, int(gs[t]))
            if t >= dut.latency:
                got.append((ctx.get(dut.q), ctx.get(dut.meets), ctx.get(dut.overflow)))
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    q, meets, overflow = zip(*got)
    return np.array(q), np.array(meets, dtype=bool), np.array(overflow, dtype=bool)


def golden_divide(widths, fs, gs):
    _, _, q_bits, shift = widths
    return divide_int(np.array(fs), np.array(gs), q_bits, shift)


IMPLEMENTATIONS = {"golden": golden_divide, "rtl": rtl_divide}


# (F, G) -> (q, meets, overflow) with 6-bit F and G, 4-bit q, |F|·4 / |G|.
SMALL_VECTORS = [
    ((5, 3), (6, True, False)),          # 20 // 3
    ((-5, -3), (6, True, False)),
    ((7, 2), (14, True, False)),
    ((15, 4), (15, True, False)),        # 60 // 4, the largest q
    ((31, 8), (15, True, False)),        # 124 // 8
    ((16, 4), (0, True, True)),          # 64 // 4 = 16 overflows: q is 0, never a wrap
    ((-16, -4), (0, True, True)),
    ((31, 7), (0, True, True)),          # 124 // 7 = 17
    ((31, 1), (0, True, True)),
    ((-32, -1), (0, True, True)),        # |F| of the most negative F is 32
    ((-32, -32), (4, True, False)),      # 128 // 32, |G| of the most negative G
    ((31, 31), (4, True, False)),
    ((4, 16), (1, True, False)),
    ((4, 17), (0, True, False)),         # 16 // 17: a zero quotient meets
    ((1, 31), (0, True, False)),
    ((-1, -5), (0, True, False)),
    ((5, -3), (0, False, False)),        # opposite signs: lambda < 0
    ((-5, 3), (0, False, False)),
    ((31, -32), (0, False, False)),
    ((-32, 31), (0, False, False)),      # would overflow, but does not meet
    ((0, 3), (0, False, False)),
    ((0, -3), (0, False, False)),
    ((5, 0), (0, False, False)),
    ((-5, 0), (0, False, False)),
    ((0, 0), (0, False, False)),
]

# At full width: g = 12345, F = g·2**16 gives exactly 2**37 = 2**lam.width, an overflow; one
# LSB less gives 2**37 - 2**21/g = 2**37 - 169.9, floored to 2**37 - 170. The extremes: |F| =
# 2**36 over |G| = 2**26 is 2**31; (2**36 - 1)·2**21 / (2**26 - 1) = 2**31 + 32 - 0.03,
# floored to 2**31 + 31; 2**-18 m over |G| = 2**26 - 1 is 0, and meets.
FULL_VECTORS = [
    ((12345 << 16, 12345), (0, True, True)),
    ((-(12345 << 16), -12345), (0, True, True)),
    (((12345 << 16) - 1, 12345), ((1 << 37) - 170, True, False)),
    ((-(12345 << 16) + 1, -12345), ((1 << 37) - 170, True, False)),
    ((-(1 << 36), -(1 << 26)), (1 << 31, True, False)),
    (((1 << 36) - 1, (1 << 26) - 1), ((1 << 31) + 31, True, False)),
    ((-(1 << 36), -1), (0, True, True)),
    (((1 << 36) - 1, 1), (0, True, True)),
    ((1, (1 << 26) - 1), (0, True, False)),
    ((-1, -(1 << 26)), (0, True, False)),
    (((1 << 36) - 1, -(1 << 26)), (0, False, False)),
    ((-(1 << 36), 1), (0, False, False)),
    ((0, -(1 << 26)), (0, False, False)),
    (((1 << 36) - 1, 0), (0, False, False)),
]


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
@pytest.mark.parametrize("widths, vectors", [(SMALL, SMALL_VECTORS), (FULL, FULL_VECTORS)],
                         ids=["small", "full"])
def test_hand_worked(impl, widths, vectors):
    assert (F.offset.width, F.g.width, F.lam.width, F.div_shift) == (37, 27, 37, 21)
    inputs, want = zip(*vectors)
    fs, gs = zip(*inputs)
    q, meets, overflow = IMPLEMENTATIONS[impl](widths, fs, gs)
    assert list(zip(q.tolist(), meets.tolist(), overflow.tolist())) == list(want)


def check(widths, fs, gs):
    q, meets, overflow = rtl_divide(widths, fs, gs)
    want_q, want_meets, want_overflow = golden_divide(widths, fs, gs)
    bad = np.flatnonzero((q != want_q) | (meets != want_meets) | (overflow != want_overflow))
    assert bad.size == 0, [(fs[i], gs[i], (q[i], meets[i], overflow[i]),
                            (want_q[i], want_meets[i], want_overflow[i])) for i in bad[:10]]


def _outcomes(q, meets, overflow):
    """How often each outcome occurs in a sample."""
    fits = meets & ~overflow
    return dict(misses=int((~meets).sum()), overflows=int(overflow.sum()),
                zero=int((fits & (q == 0)).sum()), quotients=int((fits & (q > 0)).sum()))


@pytest.mark.parametrize("widths", [(6, 6, 4, 2), (5, 7, 3, 0), (7, 5, 6, 4)])
def test_exhaustive_reduced_width(widths):
    f_bits, g_bits = widths[:2]
    pairs = list(itertools.product(range(-(1 << f_bits - 1), 1 << f_bits - 1),
                                   range(-(1 << g_bits - 1), 1 << g_bits - 1)))
    fs, gs = zip(*pairs)
    seen = _outcomes(*golden_divide(widths, fs, gs))
    # A zero quotient needs |G| > |F|·2**shift, which 5-bit G and shift 4 never reach.
    assert seen["zero"] > 0 or (1 << g_bits - 1) <= (1 << widths[3])
    assert min(seen["misses"], seen["overflows"], seen["quotients"]) > 0, seen
    check(widths, fs, gs)


def test_random_and_corners_full_width():
    rng = np.random.default_rng(3)
    f_lo, f_hi, g_lo, g_hi = F.offset.min_int, F.offset.max_int, F.g.min_int, F.g.max_int
    fs = list(rng.integers(f_lo, f_hi, 300, endpoint=True))
    gs = list(rng.integers(g_lo, g_hi, 300, endpoint=True))
    # Magnitudes spread over every scale, so that quotients in range are common, not just
    # overflows.
    for _ in range(300):
        fs.append(int(rng.integers(1, 1 << int(rng.integers(1, F.offset.width - 1))))
                  * int(rng.choice([-1, 1])))
        gs.append(int(rng.integers(1, 1 << int(rng.integers(1, F.g.width - 1))))
                  * int(rng.choice([-1, 1])))
    g = 12345
    f_above = g << (F.lam.width - F.div_shift)       # quotient exactly 2**lam.width
    for f in (0, 1, -1, f_lo, f_hi, f_above - 1, f_above, 1 - f_above, -f_above):
        for gg in (0, 1, -1, g_lo, g_hi, g, -g):
            fs.append(f)
            gs.append(gg)
    seen = _outcomes(*golden_divide(FULL, fs, gs))
    assert min(seen.values()) > 0 and seen["overflows"] > 30 and seen["quotients"] > 200, seen
    check(FULL, fs, gs)


def test_latency_follows_formats():
    # The magnitude stage, the overflow stage, and one stage per quotient bit.
    assert Divider.latency_for(**Divider.parameters_for(F)) == 2 + F.lam.width
    assert Divider.latency_for(**Divider.parameters_for(F, "sphere")) == 2 + F.lam.width
    assert Divider.latency_for(f_bits=6, g_bits=6, q_bits=4, shift=2) == 6


def test_refuses_bad_parameters():
    with pytest.raises(ValueError, match=r"^divider q_bits must be an integer of at least 2, "
                                         r"not 1$"):
        Divider.latency_for(f_bits=8, g_bits=8, q_bits=1, shift=0)
    with pytest.raises(ValueError, match=r"^divider shift must be a non-negative integer, "
                                         r"not -1$"):
        Divider.latency_for(f_bits=8, g_bits=8, q_bits=4, shift=-1)

"""The divider against golden.fixed.divide: exhaustive at a reduced width, random and named
corner cases at full width."""

import itertools

import numpy as np
import pytest
from amaranth.sim import Simulator

from golden.fixed import divide, divide_int
from golden.formats import Formats
from hdl.divider import Divider


def rtl_divide(f_bits, g_bits, q_bits, shift, fs, gs):
    """Push every (F, G) through the divider, one per clock; returns (q, hit) arrays."""
    dut = Divider(f_bits, g_bits, q_bits, shift)
    got = []

    async def testbench(ctx):
        n = len(fs)
        for t in range(n + dut.latency):
            if t < n:
                ctx.set(dut.f, int(fs[t]))
                ctx.set(dut.g, int(gs[t]))
            if t >= dut.latency:
                got.append((ctx.get(dut.q), ctx.get(dut.hit)))
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    q, hit = zip(*got)
    return np.array(q), np.array(hit, dtype=bool)


def check(f_bits, g_bits, q_bits, shift, fs, gs):
    q, hit = rtl_divide(f_bits, g_bits, q_bits, shift, fs, gs)
    want_q, want_hit = divide_int(np.array(fs), np.array(gs), q_bits, shift)
    bad = np.flatnonzero((q != want_q) | (hit != want_hit))
    assert bad.size == 0, [(fs[i], gs[i], q[i], want_q[i], hit[i], want_hit[i])
                           for i in bad[:10]]


@pytest.mark.parametrize("f_bits, g_bits, q_bits, shift", [(6, 6, 4, 2), (5, 7, 3, 0),
                                                          (7, 5, 6, 4)])
def test_exhaustive_reduced_width(f_bits, g_bits, q_bits, shift):
    pairs = list(itertools.product(range(-(1 << f_bits - 1), 1 << f_bits - 1),
                                   range(-(1 << g_bits - 1), 1 << g_bits - 1)))
    fs, gs = zip(*pairs)
    hits = divide_int(np.array(fs), np.array(gs), q_bits, shift)[1]
    assert 0 < hits.sum() < len(pairs)
    check(f_bits, g_bits, q_bits, shift, fs, gs)


def test_random_and_corners_full_width():
    fm = Formats()
    rng = np.random.default_rng(3)
    f_lo, f_hi, g_lo, g_hi = fm.offset.min_int, fm.offset.max_int, fm.g.min_int, fm.g.max_int
    fs = list(rng.integers(f_lo, f_hi, 300, endpoint=True))
    gs = list(rng.integers(g_lo, g_hi, 300, endpoint=True))
    # Magnitudes spread over every scale, so that hits are common, not just overflows.
    for _ in range(300):
        fs.append(int(rng.integers(1, 1 << int(rng.integers(1, fm.offset.width - 1))))
                  * int(rng.choice([-1, 1])))
        gs.append(int(rng.integers(1, 1 << int(rng.integers(1, fm.g.width - 1))))
                  * int(rng.choice([-1, 1])))
    limit = 1 << fm.lam.width
    g = 12345
    f_below = ((limit - 1) * g) >> fm.div_shift      # quotient just below overflow
    f_above = f_below + 1                              # quotient at or above 2**width
    for f in (0, 1, -1, f_lo, f_hi, f_below, f_above, -f_below, -f_above):
        for gg in (0, 1, -1, g_lo, g_hi, g, -g):
            fs.append(f)
            gs.append(gg)
    q, hit = divide(fm, np.array(fs), np.array(gs))
    assert hit.sum() > 150 and (~hit).sum() > 150    # both outcomes well represented
    assert divide(fm, np.array([f_below]), np.array([g]))[1][0]
    assert not divide(fm, np.array([f_above]), np.array([g]))[1][0]
    check(fm.offset.width, fm.g.width, fm.lam.width, fm.div_shift, fs, gs)


def test_latency_follows_formats():
    assert Divider.for_formats(Formats()).latency == 1 + Formats().lam.width
    assert Divider(6, 6, 4, 2).latency == 5


def test_refuses_bad_parameters():
    with pytest.raises(ValueError, match=r"^divider q_bits must be an integer of at least 2, "
                                         r"not 1$"):
        Divider(8, 8, 1, 0)

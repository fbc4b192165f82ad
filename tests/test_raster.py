import numpy as np
import pytest
from amaranth.sim import Simulator

from golden.frames import (START_CYCLES, SYNC_FIELDS, frame_cycles, frame_starts, pixel_cycles,
                           sync_signals, timing_registers)
from golden.scene import Timing
from hdl.raster import Raster


TIMING = Timing(5, 3, 8, 5, 25.0, (6, 7), (3, 4))


def _run(run, clocks_per_pixel=1):
    """(col, row, de, hsync, vsync, frame_start, frame_end, phase) of the raster in every
    cycle of ``run``, the level of its input."""
    dut = Raster(counter_bits=6, clocks_per_pixel=clocks_per_pixel)
    got = []

    async def testbench(ctx):
        for name, value in timing_registers(TIMING).items():
            ctx.set(getattr(dut, name), value)
        for level in run:
            ctx.set(dut.run, int(level))
            got.append((ctx.get(dut.col), ctx.get(dut.row), ctx.get(dut.tag.de),
                        ctx.get(dut.tag.hsync), ctx.get(dut.tag.vsync),
                        ctx.get(dut.tag.frame_start), ctx.get(dut.frame_end),
                        ctx.get(dut.phase)))
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    return got


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_counters_sync_and_frame_end(n):
    frame = TIMING.h_total * TIMING.v_total
    got = _run([t >= 3 for t in range(3 + 3 + 2 * frame * n)], n)
    # Waiting at (0, 0) with no sync until run; then one frame end, then the first frame
    # three cycles after run rose (hand count: ahead, frame_end, running); each position
    # held for n clocks, frame_end on the frame's very last.
    start = 6
    assert got[:start - 1] == [(0, 0, 0, 0, 0, 0, 0, 0)] * (start - 1)
    assert got[start - 1] == (0, 0, 0, 0, 0, 0, 1, 0)
    for t, state in enumerate(got[start:]):
        pos = t // n % frame
        row, col = divmod(pos, TIMING.h_total)
        assert state == (col, row, int(col < TIMING.width and row < TIMING.height),
                         int(6 <= col < 7), int(3 <= row < 4), int(pos == 0),
                         int(t % (frame * n) == frame * n - 1), t % n), t


def test_run_dropping_stops_at_the_frame_end_and_restarts():
    frame = TIMING.h_total * TIMING.v_total
    # Run high from cycle 2; low from the middle of frame 1 through the last cycle of frame 2's
    # place, high again for a cycle, then low. By hand: frame 0 starts at 5, frame 1 at 45; its
    # last cycle (84) finds run low, so the raster waits until run is high at 100, and the
    # next frame starts at 103; that frame's last cycle (142) finds run low again.
    run = np.zeros(190, dtype=bool)
    run[2:60] = True
    run[100] = True
    assert frame_starts(TIMING, run) == [5, 5 + frame, 103]
    got = _run(run)
    assert [t for t, state in enumerate(got) if state[5]] == [5, 45, 103]
    assert all(state[7] == 0 for state in got)
    assert [t for t, state in enumerate(got) if state[6]] == [4, 44, 84, 102, 142]
    assert all(state[:2] == (0, 0) for state in got[85:103] + got[143:])
    # The sync signals, cycle for cycle, as golden.frames gives them.
    sync = sync_signals(TIMING, frame_starts(TIMING, run), len(run))
    for i, name in enumerate(SYNC_FIELDS):
        assert [state[2 + i] for state in got] == list(sync[name].astype(int)), name
    assert START_CYCLES == 3


def test_two_clocks_a_pixel_stop_and_restart():
    # At two clocks a pixel a frame is 80 cycles. By hand: frame 0 starts at 5, frame 1 at 85;
    # its last cycle (164) finds run low, so the raster waits until run is high at 200, and
    # the next frame starts at 203, whose last cycle (282) finds run low again.
    run = np.zeros(330, dtype=bool)
    run[2:120] = True
    run[200] = True
    assert frame_cycles(TIMING, 2) == 80
    assert frame_starts(TIMING, run, 2) == [5, 85, 203]
    got = _run(run, 2)
    assert [t for t, state in enumerate(got) if state[5]] == [5, 6, 85, 86, 203, 204]
    assert [t for t, state in enumerate(got) if state[6]] == [4, 84, 164, 202, 282]
    assert all(state[:2] == (0, 0) and state[7] == 0 for state in got[165:203] + got[283:])
    sync = sync_signals(TIMING, frame_starts(TIMING, run, 2), len(run), 2)
    for i, name in enumerate(SYNC_FIELDS):
        assert [state[2 + i] for state in got] == list(sync[name].astype(int)), name


def test_pixel_cycles_by_hand():
    # Pixel (row, col) is at the raster from N·(row·h_total + col) after its frame's start.
    assert pixel_cycles(TIMING, [0, 2], [0, 4], 3).tolist() == [[0, 12], [48, 60]]
    assert pixel_cycles(TIMING, [1], [1]).tolist() == [[9]]

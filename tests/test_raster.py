from amaranth.sim import Simulator

from hdl.raster import Raster


def test_counters_sync_and_frame_end():
    width, height, h_total, v_total = 5, 3, 8, 5
    hs, vs = (6, 7), (3, 4)
    dut = Raster(6)
    got = []

    async def testbench(ctx):
        for name, value in dict(width=width, height=height, h_total=h_total, v_total=v_total,
                                hsync_start=hs[0], hsync_stop=hs[1], vsync_start=vs[0],
                                vsync_stop=vs[1]).items():
            ctx.set(getattr(dut, name), value)
        for t in range(3 + dut.start_cycles + 2 * h_total * v_total):
            ctx.set(dut.run, t >= 3)
            got.append((ctx.get(dut.col), ctx.get(dut.row), ctx.get(dut.tag.de),
                        ctx.get(dut.tag.hsync), ctx.get(dut.tag.vsync),
                        ctx.get(dut.tag.frame_start), ctx.get(dut.frame_end)))
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()

    # Waiting at (0, 0) with no sync until run; then one frame end, then the first frame.
    start = 3 + dut.start_cycles
    assert got[:start - 1] == [(0, 0, 0, 0, 0, 0, 0)] * (start - 1)
    assert got[start - 1] == (0, 0, 0, 0, 0, 0, 1)
    for t, state in enumerate(got[start:]):
        pos = t % (h_total * v_total)
        row, col = divmod(pos, h_total)
        assert state == (col, row, int(col < width and row < height),
                         int(hs[0] <= col < hs[1]), int(vs[0] <= row < vs[1]), int(pos == 0),
                         int(pos == h_total * v_total - 1)), t

from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from golden.formats import Formats
from hdl.regs import RegisterFile, RegisterMap


MAP = RegisterMap(Formats(), ("plane", "plane"), counter_bits=12)


def test_map_is_dense_and_holds_every_register():
    addresses = MAP.addresses
    assert sorted(addresses.values()) == list(range(len(MAP.fields)))
    assert {"a0", "a8", "eye2", "pitch", "n1_2", "f1", "v_total"} <= set(addresses)
    assert MAP.data_bits == max(shape.width for _, shape in MAP.fields)


def test_commit_protocol():
    """Writes go to the shadow bank; a commit copies it into the pending bank; a swap makes a
    pending set active. Each step's expected state is worked out by hand from the protocol in
    golden.frames."""
    dut = RegisterFile(MAP)
    a0, f1, commit = MAP.addresses["a0"], MAP.addresses["f1"], MAP.commit_address
    seen = []

    async def testbench(ctx):
        async def cycle(addr=None, value=0, swap=0):
            ctx.set(dut.addr, 0 if addr is None else addr)
            ctx.set(dut.data, value)
            ctx.set(dut.we, addr is not None)
            ctx.set(dut.swap, swap)
            await ctx.tick()

        def state(label):
            seen.append((label, ctx.get(dut.active.a0), ctx.get(dut.active.f1),
                         ctx.get(dut.pending)))

        await cycle(a0, 123)
        await cycle(f1, (1 << MAP.fields[f1][1].width) - 5)    # -5 as a bit pattern
        await cycle(commit + 3, 9)                              # unknown: ignored, counted
        await cycle(swap=1)                                     # nothing committed yet
        state("swap before any commit")
        await cycle(commit)
        state("commit presented")                               # decoded, not landed
        await cycle(a0, 456)                                    # after the commit: shadow only
        state("commit landed")
        await cycle()
        await cycle(swap=1)
        state("first swap")
        await cycle(commit)                                     # lands at the swap's edge
        await cycle(swap=1)
        state("commit in the swap's cycle waits")
        await cycle(swap=1)
        state("next swap")
        for value in (7, 8):                                    # two sets in one frame
            await cycle(a0, value)
            await cycle(commit)
        await cycle()
        await cycle(swap=1)
        state("the last of two commits")
        await cycle(commit)                                     # nothing written since
        await cycle()
        state("an empty commit landed")
        await cycle(swap=1)
        state("an empty commit")
        seen.append(("unknown", ctx.get(dut.unknown_writes)))

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    assert seen == [
        ("swap before any commit", 0, 0, 0),
        ("commit presented", 0, 0, 0),
        ("commit landed", 0, 0, 1),
        ("first swap", 123, -5, 0),
        ("commit in the swap's cycle waits", 123, -5, 1),
        ("next swap", 456, -5, 0),
        ("the last of two commits", 8, -5, 0),
        ("an empty commit landed", 8, -5, 1),
        ("an empty commit", 8, -5, 0),
        ("unknown", 1),
    ]


def test_unknown_write_counter_saturates():
    dut = RegisterFile(MAP)
    result = []

    async def testbench(ctx):
        ctx.set(dut.addr, MAP.commit_address + 1)
        ctx.set(dut.we, 1)
        for _ in range(0x10000 + 5):
            await ctx.tick()
        result.append(ctx.get(dut.unknown_writes))

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    assert result == [0xFFFF]


def test_reset_empties_every_bank():
    m = Module()
    m.domains.sync = domain = ClockDomain()
    m.submodules.dut = dut = RegisterFile(MAP)
    a0, commit = MAP.addresses["a0"], MAP.commit_address
    seen = []

    async def testbench(ctx):
        async def cycle(addr=None, value=0, swap=0, rst=0):
            ctx.set(dut.addr, 0 if addr is None else addr)
            ctx.set(dut.data, value)
            ctx.set(dut.we, addr is not None)
            ctx.set(dut.swap, swap)
            ctx.set(domain.rst, rst)
            await ctx.tick()

        # a0 = 5 active, a0 = 6 pending, a0 = 7 in the shadow bank; then reset.
        for value in (5, 6):
            await cycle(a0, value)
            await cycle(commit)
            await cycle()
            if value == 5:
                await cycle(swap=1)
        await cycle(a0, 7)
        await cycle()
        seen.append((ctx.get(dut.active.a0), ctx.get(dut.pending)))
        await cycle(rst=1)
        seen.append((ctx.get(dut.active.a0), ctx.get(dut.pending)))
        # A commit with nothing written now commits the shadow bank, which reset emptied.
        await cycle(commit)
        await cycle()
        await cycle(swap=1)
        seen.append((ctx.get(dut.active.a0), ctx.get(dut.pending)))

    sim = Simulator(m)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    assert seen == [(5, 1), (0, 0), (0, 0)]

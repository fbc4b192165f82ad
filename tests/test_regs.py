import re

import pytest
from amaranth.sim import Simulator

from golden.fixed import frame_registers
from golden.formats import Formats
from golden.scene import SceneError, Timing
from hdl.regs import RegisterFile, RegisterMap
from tests.conftest import small_scene


MAP = RegisterMap(Formats(), ("plane", "plane"), counter_bits=12)


def test_map_is_dense_and_holds_every_register():
    addresses = MAP.addresses
    assert sorted(addresses.values()) == list(range(len(MAP.fields)))
    assert {"a0", "a8", "eye2", "pitch", "n1_2", "f1", "v_total"} <= set(addresses)
    assert MAP.data_bits == max(shape.width for _, shape in MAP.fields)


def test_shadow_takes_effect_at_swap_and_unknown_writes_are_counted():
    dut = RegisterFile(MAP)
    a0, f1 = MAP.addresses["a0"], MAP.addresses["f1"]
    unknown = len(MAP.fields) + 3
    seen = {}

    async def testbench(ctx):
        async def write(addr, value):
            ctx.set(dut.addr, addr)
            ctx.set(dut.data, value)
            ctx.set(dut.we, 1)
            await ctx.tick()
            ctx.set(dut.we, 0)

        await write(a0, 123)
        await write(f1, (1 << MAP.fields[f1][1].width) - 5)    # -5 as a bit pattern
        await write(unknown, 9)
        seen["before_swap"] = (ctx.get(dut.active.a0), ctx.get(dut.active.f1))
        ctx.set(dut.swap, 1)
        # A write in the swap's cycle lands in the shadow after the copy.
        await write(a0, 456)
        ctx.set(dut.swap, 0)
        seen["after_swap"] = (ctx.get(dut.active.a0), ctx.get(dut.active.f1))
        # With we low, the address alone changes nothing.
        ctx.set(dut.addr, unknown)
        await ctx.tick()
        seen["unknown"] = ctx.get(dut.unknown_writes)
        ctx.set(dut.swap, 1)
        await ctx.tick()
        seen["second_swap"] = ctx.get(dut.active.a0)

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    assert seen == {"before_swap": (0, 0), "after_swap": (123, -5), "unknown": 1,
                    "second_swap": 456}


def test_unknown_write_counter_saturates():
    dut = RegisterFile(MAP)
    result = []

    async def testbench(ctx):
        ctx.set(dut.addr, len(MAP.fields))
        ctx.set(dut.we, 1)
        for _ in range(0x10000 + 5):
            await ctx.tick()
        result.append(ctx.get(dut.unknown_writes))

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    assert result == [0xFFFF]


def test_timing_beyond_the_counters_is_refused():
    scene = small_scene()
    regs = frame_registers(scene, MAP.formats)
    fits = Timing(64, 48, 4095, 52, 25.0, (64, 65), (48, 49))
    assert dict(zip(MAP.addresses, (v for _, v in MAP.writes(regs, fits))))["h_total"] == 4095
    with pytest.raises(SceneError, match=re.escape(
            "timing: h_total = 4096, v_total = 52; the raster's 12-bit counters hold totals of "
            "at most 4095")):
        MAP.writes(regs, Timing(64, 48, 4096, 52, 25.0, (64, 65), (48, 49)))

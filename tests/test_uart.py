"""The serial receiver against bytes serialized here, bit by bit: several divisors, senders
2 % fast and slow, back to back and with idle gaps, a framing error, a break and a glitch."""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.uart import UARTReceiver


def serial_line(frames, bit_time, lead=8):
    """The rx level in every cycle for ``frames`` [(idle cycles before, byte, stop bit)], 8N1
    with bit k of a frame from cycle round(k·bit_time) of it; and the first low cycle of each
    frame's start bit. The line idles high for ``lead`` cycles first."""
    levels, falls = [1] * lead, []
    for gap, byte, stop in frames:
        levels += [1] * gap
        falls.append(len(levels))
        bits = [0, *((byte >> i) & 1 for i in range(8)), stop]
        edges = [round(k * bit_time) for k in range(len(bits) + 1)]
        for bit, begin, end in zip(bits, edges, edges[1:]):
            levels += [bit] * (end - begin)
    return levels, falls


def rtl_receive(dut, levels, tail):
    """Drive ``levels`` into ``rx``, one per cycle, then idle high for ``tail`` cycles; returns
    [(cycle, data)] of each ``valid`` and [cycle] of each ``error``."""
    bytes_, errors = [], []

    async def testbench(ctx):
        for t in range(len(levels) + tail):
            ctx.set(dut.rx, levels[t] if t < len(levels) else 1)
            if ctx.get(dut.valid):
                bytes_.append((t, ctx.get(dut.data)))
            if ctx.get(dut.error):
                errors.append(t)
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    return bytes_, errors


def test_latency_worked_by_hand():
    # Two synchronizer cycles, one to see the edge and divisor // 2 - 1 more to the start bit's
    # sample, nine bit times to the stop bit's, one to register valid: with divisor 4,
    # 2 + 2 + 36 + 1.
    assert UARTReceiver.latency_for(divisor=4) == 41
    assert UARTReceiver.latency_for(divisor=5) == 50
    assert UARTReceiver.latency_for(divisor=25) == 240


@pytest.mark.parametrize("divisor", [4, 5, 8, 13])
@pytest.mark.parametrize("speed", [0.98, 1.0, 1.02], ids=["fast", "nominal", "slow"])
def test_bytes_back_to_back_and_apart(divisor, speed):
    rng = np.random.default_rng(divisor)
    data = [0x00, 0xFF, 0x55, 0xAA, 0x80, 0x01, *rng.integers(0, 256, 14).tolist()]
    # Half the bytes straight after the stop bit, the others after up to three bit times.
    gaps = [0 if i % 2 else int(rng.integers(1, 3 * divisor)) for i in range(len(data))]
    levels, falls = serial_line([(gap, byte, 1) for gap, byte in zip(gaps, data)],
                                divisor * speed)
    dut = UARTReceiver(divisor=divisor)
    got, errors = rtl_receive(dut, levels, dut.latency + 2)
    assert errors == []
    assert got == [(fall + dut.latency, byte) for fall, byte in zip(falls, data)]


def test_framing_error_and_break():
    """A byte with a low stop bit raises error, not valid; a break (the line held low for
    three frames) raises it once; the bytes after each are received."""
    divisor = 6
    frame = 10 * divisor
    levels, falls = serial_line([(0, 0x3C, 0), (divisor, 0xA5, 1), (0, 0x00, 0)], divisor)
    levels += [0] * (3 * frame)
    tail, tail_falls = serial_line([(divisor, 0x5A, 1)], divisor, lead=0)
    falls.append(len(levels) + tail_falls[0])
    levels += tail
    dut = UARTReceiver(divisor=divisor)
    got, errors = rtl_receive(dut, levels, dut.latency + 2)
    assert errors == [falls[0] + dut.latency, falls[2] + dut.latency]
    assert got == [(falls[1] + dut.latency, 0xA5), (falls[3] + dut.latency, 0x5A)]


def test_glitch_is_not_a_start_bit():
    """A low pulse shorter than half a bit is gone by the start bit's sample."""
    divisor = 8
    levels, falls = serial_line([(3 * divisor, 0x96, 1)], divisor, lead=0)
    levels = [1] * 4 + [0] * (divisor // 2 - 1) + [1] * 20 + levels
    dut = UARTReceiver(divisor=divisor)
    got, errors = rtl_receive(dut, levels, dut.latency + 2)
    shift = 4 + divisor // 2 - 1 + 20
    assert (errors, got) == ([], [(falls[0] + shift + dut.latency, 0x96)])


def test_refuses_a_short_divisor():
    with pytest.raises(ValueError, match=r"^UART divisor must be an integer of at least 4 "
                                         r"cycles per bit, not 3$"):
        UARTReceiver.latency_for(divisor=3)


@pytest.mark.parametrize("divisor", [4, 7])
def test_shortest_frames_back_to_back(divisor):
    """Frames whose stop bit ends just after its sample: the receiver waits for the next
    start bit from the cycle after that sample."""
    dut = UARTReceiver(divisor=divisor)
    shortest = 9 * divisor + divisor // 2 + 1
    data = [0xC3, 0x00, 0xFF, 0x5A]
    levels, falls = [1] * 5, []
    for byte in data:
        frame, _ = serial_line([(0, byte, 1)], divisor, lead=0)
        falls.append(len(levels))
        levels += frame[:shortest]
    got, errors = rtl_receive(dut, levels, dut.latency + 2)
    assert (errors, got) == ([], [(fall + dut.latency, byte) for fall, byte in zip(falls, data)])

"""The register bridge: the protocol's bytes worked by hand and its CRC against binascii; the
golden parser and the hardware, fed the same serial line, against hand-worked outcomes and each
other; and a real register file behind the bridge."""

import binascii

import numpy as np
import pytest
from amaranth.hdl import Module
from amaranth.sim import Simulator
from hypothesis import given, settings, strategies as st

from golden.bridge import PREAMBLE, Protocol, crc16, packet, parse
from golden.formats import Formats
from hdl.bridge import CRC16, RegisterBridge
from hdl.regs import RegisterFile, RegisterMap
from hdl.uart import UARTReceiver
from sim.host import register_writes
from tests.conftest import examples
from tests.test_uart import serial_line


#: One horizontal surface: 26 registers, the commit at 26.
MAP = RegisterMap(Formats(), ("horizontal",), counter_bits=12)
DIVISOR = 4
#: A byte's frame, ten bit times: bytes back to back come this many cycles apart.
FRAME = 10 * DIVISOR
TIMEOUT = 15 * DIVISOR
MAX_WRITES = 4
PROTOCOL = Protocol(MAP.addr_bits, MAP.data_bits, MAP.commit_address, MAX_WRITES)
DATA_MAX = (1 << MAP.data_bits) - 1


def raw_packet(count, body):
    """A packet of any count and write bytes, its CRC from binascii."""
    payload = bytes([count]) + bytes(body)
    return PREAMBLE + payload + binascii.crc_hqx(payload, 0xFFFF).to_bytes(2, "big")


def corrupt(bytes_, index, bit=0):
    out = bytearray(bytes_)
    out[index] ^= 1 << bit
    return bytes(out)


def test_crc_against_binascii():
    # The catalogue's check value of CRC-16/CCITT-FALSE.
    assert crc16(b"123456789") == 0x29B1
    rng = np.random.default_rng(5)
    for n in [0, 1, 2, 3, 17, 64, 255]:
        data = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        assert crc16(data) == binascii.crc_hqx(data, 0xFFFF)


def test_crc_register_against_golden():
    """The parser's CRC register, byte by byte, against golden's CRC; it holds without an
    update."""
    dut = CRC16()
    data = np.random.default_rng(6).integers(0, 256, 40).tolist()
    got = []

    async def testbench(ctx):
        ctx.set(dut.start, 1)
        await ctx.tick()
        ctx.set(dut.start, 0)
        for i, byte in enumerate(data):
            ctx.set(dut.byte, byte)
            ctx.set(dut.update, i % 3 != 2)
            got.append((ctx.get(dut.value), ctx.get(dut.next)))
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    want, taken = [], []
    for i, byte in enumerate(data):
        want.append((crc16(taken), crc16(taken + [byte])))
        if i % 3 != 2:
            taken.append(byte)
    assert got == want


def test_packet_worked_by_hand():
    # One address byte and five data bytes per write, both little-endian.
    assert (MAP.addr_bits, MAP.data_bits, MAP.commit_address) == (5, 37, 26)
    assert (PROTOCOL.addr_bytes, PROTOCOL.data_bytes) == (1, 5)
    body = bytes([0x02, 0x03, 0x9A, 0x78, 0x56, 0x34, 0x12, 0x19, 0x01, 0x00, 0x00, 0x00, 0x00])
    assert binascii.crc_hqx(body, 0xFFFF) == 0x5C84
    assert packet(PROTOCOL, [(3, 0x12_3456_789A), (25, 1)]) == \
        b"\x55\xC3" + body + b"\x5C\x84"
    # -1 in the 37-bit data is 2**37 - 1: its top byte 0x1F.
    assert packet(PROTOCOL, [(0, DATA_MAX)])[3:9] == b"\x00\xFF\xFF\xFF\xFF\x1F"


def test_packet_refuses_bad_writes():
    with pytest.raises(ValueError, match=r"^a packet holds 1 to 4 writes, not 0$"):
        packet(PROTOCOL, [])
    with pytest.raises(ValueError, match=r"^a packet holds 1 to 4 writes, not 5$"):
        packet(PROTOCOL, [(0, 0)] * 5)
    with pytest.raises(ValueError, match=r"^a write's address must be an integer in \[0, 25\], "
                                         r"not 26$"):
        packet(PROTOCOL, [(26, 0)])
    with pytest.raises(ValueError, match=r"^a write's data must be an integer in "
                                         r"\[0, 137438953471\], not -1$"):
        packet(PROTOCOL, [(0, -1)])
    with pytest.raises(ValueError, match=r"^a write's data must be an integer in "
                                         r"\[0, 137438953471\], not 137438953472$"):
        packet(PROTOCOL, [(0, DATA_MAX + 1)])


def test_protocol_refuses_bad_parameters():
    with pytest.raises(ValueError, match=r"^addr_bits must be a positive integer, not 0$"):
        Protocol(0, 8, 1, 4)
    with pytest.raises(ValueError, match=r"^commit_address must be an integer in \[1, 31\], "
                                         r"not 32$"):
        Protocol(5, 8, 32, 4)
    with pytest.raises(ValueError, match=r"^max_writes must be an integer in \[1, 255\], "
                                         r"not 256$"):
        Protocol(5, 8, 26, 256)


def test_parse_refuses_bad_input():
    with pytest.raises(ValueError, match=r"^timeout must be a positive integer, not 0$"):
        parse(PROTOCOL, [], 0)
    with pytest.raises(ValueError, match=r"^byte cycles must increase, not 50 then 50$"):
        parse(PROTOCOL, [(50, 0x55), (50, 0xC3)], 10)
    with pytest.raises(ValueError, match=r"^a byte must be an integer in \[0, 255\], "
                                         r"not 256$"):
        parse(PROTOCOL, [(50, 256)], 10)


def test_parse_timeout_worked_by_hand():
    """Cycles chosen by hand: a gap of exactly ``timeout`` keeps the packet, one more drops it
    and the late byte begins the next preamble."""
    good = packet(PROTOCOL, [(7, 9)])
    on_time = list(zip(range(100, 100 + 10 * len(good), 10), good))
    assert parse(PROTOCOL, on_time, 10) == ([[(7, 9)]], 0)
    late = [(c + 1 if i >= 5 else c, b) for i, (c, b) in enumerate(on_time)]
    assert parse(PROTOCOL, late, 10) == ([], 1)
    # The packet's fourth byte late, then the packet again, from its late byte on.
    again = [(c + 1000, b) for c, b in on_time]
    assert parse(PROTOCOL, on_time[:3] + [(c + 11, b) for c, b in again], 10) == \
        ([[(7, 9)]], 1)
    # 0x55, then 0xC3 too late: no packet begins, and nothing is dropped.
    split = [on_time[0]] + [(c + 1, b) for c, b in on_time[1:]]
    assert parse(PROTOCOL, split, 10) == ([], 0)


W1 = [(0, 5), (25, DATA_MAX)]
W2 = [(17, 123456)]
W3 = [(3, 0x12_3456_789A), (9, 1), (12, 0)]
P1, P2, P3 = (packet(PROTOCOL, w) for w in (W1, W2, W3))

#: The count and the CRC of a packet of no writes.
ZERO = raw_packet(0, b"")
#: A write to the commit address, with a good CRC.
AT_COMMIT = raw_packet(1, [MAP.commit_address, 1, 0, 0, 0, 0])
#: Data bits above data_bits set: ignored.
PADDED = raw_packet(1, [4, 0x21, 0x43, 0x65, 0x87, 0xE9])

#: name: (chunks [(idle cycles before, bytes)], accepted writes, dropped), worked by hand.
SCENARIOS = {
    "good packets back to back": ([(0, P1), (0, P2), (0, P3)], [W1, W2, W3], 0),
    "a bad CRC, then a good packet": ([(0, corrupt(P1, -1)), (0, P2)], [W2], 1),
    "a bad data bit": ([(0, corrupt(P3, 8, 7)), (0, P1)], [W1], 1),
    "a short packet, then a good one": ([(0, P1[:7]), (TIMEOUT, P2)], [W2], 1),
    "garbage between packets": ([(0, b"\x00\x55\x12\x55"), (0, P1), (5, b"\xC3\x55\x55\xAA"),
                                 (0, P2), (0, b"\x55")], [W1, W2], 0),
    "a count of zero": ([(0, ZERO), (0, P2)], [W2], 1),
    "a count beyond max_writes": ([(0, raw_packet(MAX_WRITES + 1, bytes(6 * 5))), (0, P1)],
                                  [W1], 1),
    "a write to the commit address": ([(0, AT_COMMIT), (0, P2)], [W2], 1),
    "data's padding bits": ([(0, PADDED)], [[(4, 0x09_8765_4321)]], 0),
    # The gap between two bytes' valid is a frame and the idle cycles between them.
    "a gap of the timeout, and one more": ([(0, P1[:9]), (TIMEOUT - FRAME, P1[9:]),
                                            (0, P3[:4]), (TIMEOUT - FRAME + 1, P3[4:]),
                                            (TIMEOUT, P2)], [W1, W2], 1),
    "a late 0xC3": ([(0, P1[:1]), (TIMEOUT, P1[1:]), (TIMEOUT, P2)], [W2], 0),
    "a packet unfinished at the end": ([(0, P1), (0, P3[:-1])], [W1], 1),
}


def line_for(chunks, speed=1.0):
    """The serial line for ``chunks`` [(idle cycles before, bytes)] from a sender whose bit
    time is ``speed`` times nominal, and the received [(cycle, byte)]: each byte's valid
    ``rx_latency`` after its start bit."""
    frames = [(gap if i == 0 else 0, byte, 1) for gap, bytes_ in chunks
              for i, byte in enumerate(bytes_)]
    levels, falls = serial_line(frames, DIVISOR * speed)
    latency = UARTReceiver.latency_for(divisor=DIVISOR)
    return levels, [(fall + latency, byte) for fall, (_, byte, _) in zip(falls, frames)]


def rtl_run(dut, levels):
    """Drive ``levels`` into the bridge's ``rx``, then idle until any replay and timeout are
    over; returns the port's writes [(cycle, address, data)], and accepted and dropped."""
    writes, counts = [], []
    tail = dut.timeout + dut.latency + dut.protocol.max_writes + 2

    async def testbench(ctx):
        for t in range(len(levels) + tail):
            ctx.set(dut.rx, levels[t] if t < len(levels) else 1)
            if ctx.get(dut.reg_we):
                writes.append((t, ctx.get(dut.reg_addr), ctx.get(dut.reg_data)))
            await ctx.tick()
        counts.extend([ctx.get(dut.accepted), ctx.get(dut.dropped)])

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    return writes, *counts


def port_packets(writes, commit_address):
    """The port's writes as packets, [(first cycle, [(address, data)])]: each a run of writes
    in consecutive cycles ending with a commit of data 0."""
    packets, run = [], []
    for t, addr, value in writes:
        assert not run or t == run[-1][0] + 1, (run, t)
        run.append((t, addr, value))
        if addr == commit_address:
            assert value == 0
            packets.append((run[0][0], [(a, d) for _, a, d in run[:-1]]))
            run = []
    assert run == [], run
    return packets


def rtl_bridge(chunks, max_writes=MAX_WRITES, speed=1.0):
    dut = RegisterBridge(MAP, divisor=DIVISOR, timeout=TIMEOUT, max_writes=max_writes)
    levels, _ = line_for(chunks, speed)
    writes, accepted, dropped = rtl_run(dut, levels)
    packets = port_packets(writes, MAP.commit_address)
    assert accepted == len(packets)
    return [w for _, w in packets], dropped


def golden_bridge(chunks, max_writes=MAX_WRITES, speed=1.0):
    protocol = Protocol(MAP.addr_bits, MAP.data_bits, MAP.commit_address, max_writes)
    return parse(protocol, line_for(chunks, speed)[1], TIMEOUT)


IMPLEMENTATIONS = {"golden": golden_bridge, "rtl": rtl_bridge}


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_scenarios(impl, name):
    chunks, accepted, dropped = SCENARIOS[name]
    assert IMPLEMENTATIONS[impl](chunks) == (accepted, dropped)


def test_replay_cycles():
    """Each accepted packet's writes and commit on the port from ``latency`` cycles after its
    last byte's valid, one per clock; the bad packet between them writes nothing."""
    dut = RegisterBridge(MAP, divisor=DIVISOR, timeout=TIMEOUT, max_writes=MAX_WRITES)
    chunks = [(0, P3), (0, corrupt(P1, 5)), (0, P2)]
    levels, received = line_for(chunks)
    writes, accepted, dropped = rtl_run(dut, levels)
    ends = [received[len(P3) - 1][0], received[-1][0]]
    want = [(ends[0] + dut.latency + i, addr, data) for i, (addr, data) in enumerate(W3)]
    want += [(ends[0] + dut.latency + len(W3), MAP.commit_address, 0)]
    want += [(ends[1] + dut.latency, *W2[0]), (ends[1] + dut.latency + 1, MAP.commit_address, 0)]
    assert (writes, accepted, dropped) == (want, 2, 1)
    assert dut.latency == 3
    assert dut.rx_latency == UARTReceiver.latency_for(divisor=DIVISOR)


def test_packet_during_a_replay():
    """A long packet's replay is still running when the next packet's preamble arrives: both
    are applied whole."""
    rng = np.random.default_rng(8)
    max_writes = 20 * DIVISOR - 2
    long = [(int(a), int(d)) for a, d in zip(rng.integers(0, MAP.commit_address, max_writes),
                                             rng.integers(0, DATA_MAX, max_writes))]
    assert max_writes + 1 + 3 > FRAME                   # the replay outlasts a byte
    chunks = [(0, packet(Protocol(MAP.addr_bits, MAP.data_bits, MAP.commit_address,
                                  max_writes), long)), (0, P1)]
    assert rtl_bridge(chunks, max_writes) == ([long, W1], 0)


WRITES = st.lists(st.tuples(st.integers(0, MAP.commit_address - 1), st.integers(0, DATA_MAX)),
                  min_size=1, max_size=2)


@st.composite
def segments(draw):
    """(idle cycles before, bytes): mostly good packets, or one corrupted in one bit, cut
    short, of count 0, writing the commit address, or garbage (preamble-like, too); the idle
    cycles around the timeout's edge, too."""
    gap = draw(st.sampled_from([0, 0, 3, TIMEOUT - FRAME, TIMEOUT - FRAME + 1, TIMEOUT]))
    kind = draw(st.sampled_from(["good", "good", "corrupt", "short", "zero", "commit",
                                 "garbage"]))
    if kind == "garbage":
        return gap, draw(st.binary(min_size=1, max_size=4) |
                         st.sampled_from([b"\x55", b"\x55\x55", b"\x55\xC3"]))
    if kind in ("zero", "commit"):
        return gap, ZERO if kind == "zero" else AT_COMMIT
    good = packet(PROTOCOL, draw(WRITES))
    if kind == "corrupt":
        return gap, corrupt(good, draw(st.integers(2, len(good) - 1)), draw(st.integers(0, 7)))
    if kind == "short":
        return gap, good[:draw(st.integers(1, len(good) - 1))]
    return gap, good


@settings(max_examples=examples(15), deadline=None)
@given(st.lists(segments(), min_size=2, max_size=4), st.sampled_from([0.98, 1.0, 1.02]))
def test_random_streams_against_golden(chunks, speed):
    assert rtl_bridge(chunks, speed=speed) == golden_bridge(chunks, speed=speed)


def test_register_file_behind_the_bridge():
    """After a good packet of every register and a swap, the active bank holds the packet's
    values; after a corrupt packet, nothing changes; after a good packet of a few registers,
    those."""
    m = Module()
    m.submodules.bridge = bridge = RegisterBridge(MAP, divisor=DIVISOR, timeout=TIMEOUT,
                                                  max_writes=32)
    m.submodules.regs = regs = RegisterFile(MAP)
    m.d.comb += [regs.addr.eq(bridge.reg_addr), regs.data.eq(bridge.reg_data),
                 regs.we.eq(bridge.reg_we)]
    rng = np.random.default_rng(11)

    def random_values():
        return {name: int(rng.integers(-(1 << shape.width - 1) if shape.signed else 0,
                                       1 << shape.width - shape.signed))
                for name, shape in MAP.fields}

    first, second = random_values(), random_values()
    third = dict(first, a3=second["a3"], f0=second["f0"], v_total=second["v_total"])
    protocol = bridge.protocol
    sends = [packet(protocol, register_writes(MAP, first)),
             corrupt(packet(protocol, register_writes(MAP, second)), 40, 3),
             packet(protocol, register_writes(MAP, third, first))]
    assert len(register_writes(MAP, third, first)) == 3
    seen = []

    async def testbench(ctx):
        for bytes_ in sends:
            levels, _ = serial_line([(0, byte, 1) for byte in bytes_], DIVISOR)
            for level in levels + [1] * (TIMEOUT + 40):
                ctx.set(bridge.rx, level)
                await ctx.tick()
            pending = ctx.get(regs.pending)
            ctx.set(regs.swap, 1)
            await ctx.tick()
            ctx.set(regs.swap, 0)
            seen.append((pending, {name: ctx.get(regs.active[name]) for name, _ in MAP.fields},
                         ctx.get(bridge.accepted), ctx.get(bridge.dropped)))

    sim = Simulator(m)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    assert seen == [(1, first, 1, 0), (0, first, 1, 1), (1, third, 2, 1)]


def test_bridge_refuses_bad_parameters():
    with pytest.raises(ValueError, match=r"^UART divisor must be an integer of at least 4 "
                                         r"cycles per bit, not 3$"):
        RegisterBridge.protocol_for(MAP, divisor=3, timeout=100, max_writes=4)
    with pytest.raises(ValueError, match=r"^bridge timeout must be an integer of at least "
                                         r"11 \* divisor = 44 cycles, a byte and a bit, "
                                         r"not 43$"):
        RegisterBridge.protocol_for(MAP, divisor=4, timeout=43, max_writes=4)
    with pytest.raises(ValueError, match=r"^max_writes must be an integer in \[1, 255\], "
                                         r"not 0$"):
        RegisterBridge.protocol_for(MAP, divisor=4, timeout=44, max_writes=0)
    with pytest.raises(ValueError, match=r"^a replay of max_writes \+ 1 = 80 cycles must be "
                                         r"shorter than the preamble's two byte times, "
                                         r"20 \* divisor = 80 cycles$"):
        RegisterBridge.protocol_for(MAP, divisor=4, timeout=44, max_writes=79)
    assert RegisterBridge.protocol_for(MAP, divisor=4, timeout=44, max_writes=78) == \
        Protocol(MAP.addr_bits, MAP.data_bits, MAP.commit_address, 78)

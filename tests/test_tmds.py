"""The TMDS encoder of DVI 1.0: golden.tmds against hand-worked vectors and the specification's
own properties (every symbol decodes to its byte, the running disparity stays bounded, a long
stream is DC balanced); hdl.tmds against golden.tmds in Amaranth's simulator."""

import numpy as np
import pytest

from golden.tmds import COUNTS, DATA_BITS, LANES, SYMBOL_BITS, encode, encode_lane
from hdl.tmds import DVIEncoder, TMDSEncoder
from tests.rtl import run_pipeline


BYTES = 1 << DATA_BITS
#: The bound on the running disparity within a DE period, derived in test_disparity_bounded.
BOUND = DATA_BITS


def rtl_encode_lane(data, de, c0, c1):
    """``encode_lane`` by TMDSEncoder in Amaranth's simulator."""
    dut = TMDSEncoder()
    inputs = [[(dut.data, int(x)), (dut.de, int(e)), (dut.c0, int(a)), (dut.c1, int(b))]
              for x, e, a, b in zip(data, de, c0, c1)]
    got = run_pipeline(dut, inputs, {"symbol": dut.symbol}, dut.latency)
    return np.array([o["symbol"] for o in got], dtype=np.uint16)


def rtl_encode(rgb, de, hsync, vsync):
    """``encode`` by DVIEncoder in Amaranth's simulator."""
    dut = DVIEncoder()
    inputs = [[(dut.rgb, [int(v) for v in pixel]), (dut.de, int(e)), (dut.hsync, int(h)),
               (dut.vsync, int(v))] for pixel, e, h, v in zip(rgb, de, hsync, vsync)]
    outputs = {lane: dut.lanes[lane] for lane in range(LANES)}
    got = run_pipeline(dut, inputs, outputs, dut.latency)
    return np.array([[o[lane] for lane in range(LANES)] for o in got], dtype=np.uint16)


LANE_IMPLEMENTATIONS = {"golden": encode_lane, "rtl": rtl_encode_lane}
LINK_IMPLEMENTATIONS = {"golden": encode, "rtl": rtl_encode}


# Symbols written q_out[9] first, as the specification writes them (and as a Python binary
# literal reads); d = N1 - N0 of q_m[0..7].
#
# 0x00: N1 = 0, so XOR chaining: q_m[0..7] = 0x00, q_m[8] = 1, d = -8.
#   cnt 0: the balanced branch, q_m[8] = 1 so kept: 0 1 00000000; cnt + d = -8.
#   cnt -8: cnt < 0 and d < 0, inverted: 1 1 11111111; cnt + 2·q_m[8] - d = 2.
#   cnt 2: cnt > 0 and d < 0, kept: 0 1 00000000; cnt + d - 2·(NOT q_m[8]) = -6.
#   Then inverted, kept, .. while the count goes 4, -4, 6, -2, 8, 0, and at 0 kept again: the
#   count alone decides the inversion, and 5 symbols of disparity -8 balance 4 of +10.
BLACK = ([0x00] * 10,
         [0b0100000000, 0b1111111111, 0b0100000000, 0b1111111111, 0b0100000000,
          0b1111111111, 0b0100000000, 0b1111111111, 0b0100000000, 0b0100000000])
# 0xAA = D[7..0] 10101010: N1 = 4 and D[0] = 0, so XNOR chaining. q_m[0] = D[0] = 0; then
#   q_m[i] = NOT (q_m[i-1] XOR D[i]) with D[1..7] = 1 0 1 0 1 0 1 gives 0 1 1 0 0 1 1, so
#   q_m[7..0] = 11001100 = 0xCC, q_m[8] = 0; d = 0, balanced: inverted as q_m[8] = 0,
#   1 0 00110011, and cnt - d = 0 unchanged.
# 0x55 = 01010101: N1 = 4 and D[0] = 1, so XOR: q_m[0..7] = 1 1 0 0 1 1 0 0, q_m[7..0] =
#   0x33, q_m[8] = 1; d = 0: kept, 0 1 00110011; cnt 0.
# 0xFF: N1 = 8, XNOR: q_m[i] = NOT (q_m[i-1] XOR 1) = q_m[i-1] = 1, 0xFF, q_m[8] = 0, d = 8.
#   cnt 0: balanced, inverted: 1 0 00000000; cnt - d = -8.
# 0x01: N1 = 1, XOR: q_m[i] = q_m[i-1] XOR 0 = 1, 0xFF, q_m[8] = 1, d = 8.
#   cnt -8: cnt < 0 and d > 0, kept: 0 1 11111111; cnt + d - 0 = 0.
#   cnt 0: balanced, kept: 0 1 11111111; cnt + d = 8.
#   cnt 8: cnt > 0 and d > 0, inverted: 1 1 00000000; cnt + 2 - d = 2.
MIXED = ([0xAA, 0x55, 0xFF, 0x01, 0x01, 0x01],
         [0b1000110011, 0b0100110011, 0b1000000000, 0b0111111111, 0b0111111111,
          0b1100000000])


@pytest.mark.parametrize("impl", sorted(LANE_IMPLEMENTATIONS))
@pytest.mark.parametrize("stream", [BLACK, MIXED], ids=["black", "mixed"])
def test_hand_worked(impl, stream):
    data, want = stream
    n = len(data)
    got = LANE_IMPLEMENTATIONS[impl](data, [1] * n, [0] * n, [0] * n)
    assert got.tolist() == want


@pytest.mark.parametrize("impl", sorted(LANE_IMPLEMENTATIONS))
def test_control_symbols_and_reset(impl):
    # (C1, C0) = 00, 01, 10, 11; then 0x00 as the first of BLACK, a blanking with C0 = 1, and
    # 0x00 again: the count, -8 before the blanking, is 0 after it.
    data = [0x5A, 0xFF, 0x00, 0x13, 0x00, 0x00, 0x00]
    de = [0, 0, 0, 0, 1, 0, 1]
    c0 = [0, 1, 0, 1, 0, 1, 0]
    c1 = [0, 0, 1, 1, 0, 0, 0]
    want = [0b1101010100, 0b0010101011, 0b0101010100, 0b1010101011, 0b0100000000,
            0b0010101011, 0b0100000000]
    assert LANE_IMPLEMENTATIONS[impl](data, de, c0, c1).tolist() == want


def decode(symbol):
    """The byte of a data symbol, as a receiver finds it."""
    mask = BYTES - 1
    word = symbol & mask
    if (symbol >> (DATA_BITS + 1)) & 1:
        word ^= mask
    xnor = not (symbol >> DATA_BITS) & 1
    byte = word & 1
    for i in range(1, DATA_BITS):
        byte |= ((((word >> i) ^ (word >> (i - 1))) & 1) ^ xnor) << i
    return byte


def disparity(symbols):
    """Ones minus zeros of each symbol."""
    ones = sum((np.asarray(symbols, dtype=np.int64) >> i) & 1 for i in range(SYMBOL_BITS))
    return 2 * ones - SYMBOL_BITS


def running_disparity(symbols, de):
    """The disparity summed over each DE period's symbols up to each symbol (0 in blanking)."""
    total, out = 0, []
    for step, active in zip(disparity(symbols).tolist(), de):
        total = total + step if active else 0
        out.append(total)
    return np.array(out)


def video_stream(rng, n, active=(1, 120), blank=(1, 30)):
    """``n`` random bytes and control bits with DE in runs, as in video: active runs and
    blanking runs of random lengths in the given ranges, runs of a single cycle included."""
    de = []
    while len(de) < n:
        de += [1] * int(rng.integers(*active, endpoint=True))
        de += [0] * int(rng.integers(*blank, endpoint=True))
    de = np.array(de[:n])
    return (rng.integers(0, BYTES, n), de, rng.integers(0, 2, n), rng.integers(0, 2, n))


def counts_after(sequences):
    """The count after each byte sequence, sent from count 0, from its golden symbols'
    disparities."""
    data, de = [], []
    for sequence in sequences:
        data += [0, *sequence]
        de += [0] + [1] * len(sequence)
    zeros = [0] * len(data)
    running = running_disparity(encode_lane(data, de, zeros, zeros), de)
    return running[np.cumsum([1 + len(s) for s in sequences]) - 1].tolist()


def every_count():
    """A shortest byte sequence from count 0 to every count the encoder reaches."""
    reach, frontier = {0: ()}, [()]
    while frontier:
        sequences = [prefix + (byte,) for prefix in frontier for byte in range(BYTES)]
        frontier = []
        for sequence, count in zip(sequences, counts_after(sequences)):
            if count not in reach:
                reach[count] = sequence
                frontier.append(sequence)
    return reach


def every_byte_in_every_count():
    """(data, de): for every count the encoder reaches and every byte, a blanking, a shortest
    way from count 0 to the count, and the byte."""
    data, de = [], []
    for sequence in every_count().values():
        for byte in range(BYTES):
            data += [0, *sequence, byte]
            de += [0] + [1] * (len(sequence) + 1)
    return np.array(data), np.array(de)


EVEN_WITHIN_BOUND = list(range(-BOUND, BOUND + 1, 2))


def test_every_data_symbol_decodes_to_its_byte():
    rng = np.random.default_rng(11)
    streams = [video_stream(rng, 20_000), (*every_byte_in_every_count(), 0, 0)]
    for data, de, c0, c1 in streams:
        symbols = encode_lane(data, de, np.broadcast_to(c0, de.shape),
                              np.broadcast_to(c1, de.shape))
        active = de == 1
        assert [decode(s) for s in symbols[active].tolist()] == data[active].tolist()


def test_disparity_bounded():
    # d = N1 - N0 of q_m[0..7] is even, in [-8, 8], and a symbol's disparity is +-d plus
    # (2·q_out[8] - 1) + (2·q_out[9] - 1), so the count stays even. From count 0 a symbol adds
    # +-d: |cnt| <= 8. From 0 < cnt <= 8: d of cnt's sign inverts, cnt - |d| + 2·q_m[8] in
    # [cnt - 8, cnt], within [-6, 8]; d of the other sign keeps, cnt - |d| - 2·(NOT q_m[8])
    # in [cnt - 10, cnt - 2], within [-8, 6]; d = 0 leaves cnt as it is. From -8 <= cnt < 0
    # likewise cnt + |d| + 2·q_m[8] in [-6, 8] and cnt + |d| - 2·(NOT q_m[8]) in [-8, 6]. So
    # the running disparity within a DE period is even and in [-8, 8], and 0x00 reaches both
    # ends (BLACK).
    rng = np.random.default_rng(12)
    data, de, c0, c1 = video_stream(rng, 200_000)
    running = running_disparity(encode_lane(data, de, c0, c1), de)
    assert sorted(set(running[de == 1].tolist())) == EVEN_WITHIN_BOUND
    # Every count reached by some byte sequence, and nothing else: the bound is tight.
    assert sorted(every_count()) == EVEN_WITHIN_BOUND
    assert list(COUNTS) == EVEN_WITHIN_BOUND


def test_dc_balanced():
    # A frame's worth of random pixels (800 x 525, DVI's 640 x 480 with its blanking), all
    # active: every lane's disparity, over 4.2 million bits, is the final count, within the
    # bound, where symbols left unbalanced would wander by thousands.
    rng = np.random.default_rng(13)
    n = 800 * 525
    rgb = rng.integers(0, BYTES, (n, LANES))
    ones = np.ones(n, dtype=int)
    symbols = encode(rgb, ones, ones, ones)
    for lane in range(LANES):
        assert abs(disparity(symbols[:, lane]).sum()) <= BOUND
    # And a run of 99 of every byte after a blanking, where an unbalanced encoding would
    # drift the fastest.
    runs = np.repeat(np.arange(BYTES), 100)
    de = np.ones(len(runs), dtype=int)
    de[::100] = 0
    zeros = np.zeros(len(runs), dtype=int)
    symbols = encode_lane(runs, de, zeros, zeros)
    totals = np.add.reduceat(disparity(symbols), np.arange(0, len(runs), 100))
    assert np.abs(totals).max() <= BOUND


def test_transition_minimised():
    # q_out[i] XOR q_out[i-1] is D[i] under XOR chaining and NOT D[i] under XNOR, inverted or
    # not: at most 3 transitions in q_out[0..7], as XOR is chosen for N1 <= 3 (and N1 = 4 with
    # D[0] = 1) and XNOR for N1 >= 5 (and N1 = 4 with D[0] = 0). The control symbols have 6,
    # which is how a receiver finds them.
    def transitions(symbol):
        return sum(symbol >> i & 1 != symbol >> (i - 1) & 1 for i in range(1, DATA_BITS))

    data, de = every_byte_in_every_count()
    zeros = np.zeros(len(data), dtype=int)
    symbols = encode_lane(data, de, zeros, zeros)[de == 1]
    assert max(transitions(s) for s in symbols.tolist()) == 3
    control = encode_lane([0] * 4, [0] * 4, [0, 1, 0, 1], [0, 0, 1, 1])
    assert [transitions(s) for s in control.tolist()] == [6, 6, 6, 6]


def check_lane(data, de, c0, c1):
    got = rtl_encode_lane(data, de, c0, c1)
    want = encode_lane(data, de, c0, c1)
    bad = np.flatnonzero(got != want)
    assert bad.size == 0, [(int(i), int(data[i]), int(de[i]), int(got[i]), int(want[i]))
                           for i in bad[:10]]


def test_rtl_video_stream():
    rng = np.random.default_rng(14)
    check_lane(*video_stream(rng, 20_000))


def test_rtl_every_byte_in_every_count():
    data, de = every_byte_in_every_count()
    zeros = np.zeros(len(data), dtype=int)
    check_lane(data, de, zeros, zeros)


def test_rtl_constant_runs():
    # 30 of each byte, more than 0x00's cycle of 9 symbols through the counts, between short
    # blankings with both sync levels.
    runs = np.repeat(np.arange(BYTES), 30)
    de = np.ones(len(runs), dtype=int)
    de[::30] = 0
    c0 = np.zeros(len(runs), dtype=int)
    c0[::60] = 1
    check_lane(runs, de, c0, 1 - c0)


def test_latency_measured():
    # Blanking with (C1, C0) = 00 for 4 cycles, then 11 for 4, then a byte: each shows up on
    # ``symbol`` the same number of cycles after it went in.
    dut = TMDSEncoder()
    inputs = ([[(dut.de, 0), (dut.c0, 0), (dut.c1, 0)]] * 4
              + [[(dut.c0, 1), (dut.c1, 1)]] * 4 + [[(dut.de, 1), (dut.data, 0x00)]] * 8)
    got = [o["symbol"] for o in run_pipeline(dut, inputs, {"symbol": dut.symbol}, 0)]
    assert got.index(0b1010101011) == 4 + dut.latency
    assert got.index(0b0100000000) == 8 + dut.latency


@pytest.mark.parametrize("impl", sorted(LINK_IMPLEMENTATIONS))
def test_link_hand_worked(impl):
    # (R, G, B) = (0x00, 0xFF, 0xAA) from count 0: red 0x00, green 0xFF and blue 0xAA as
    # worked out above, on lanes 2, 1 and 0. HSYNC, then VSYNC, show on lane 0 only.
    rgb = [(0x00, 0xFF, 0xAA), (0x00, 0x00, 0x00), (0x00, 0x00, 0x00)]
    got = LINK_IMPLEMENTATIONS[impl](rgb, [1, 0, 0], [0, 1, 0], [0, 0, 1])
    assert got.tolist() == [[0b1000110011, 0b1000000000, 0b0100000000],
                            [0b0010101011, 0b1101010100, 0b1101010100],
                            [0b0101010100, 0b1101010100, 0b1101010100]]


def frame_stream(rng, width=16, height=4, h_front=2, h_sync=3, h_back=3, v_front=1, v_sync=1,
                 v_back=1, frames=2):
    """Random pixels with DE, HSYNC and VSYNC as a video timing makes them (sync active
    high)."""
    h_total = width + h_front + h_sync + h_back
    v_total = height + v_front + v_sync + v_back
    column = np.tile(np.arange(h_total), v_total * frames)
    row = np.repeat(np.tile(np.arange(v_total), frames), h_total)
    de = ((column < width) & (row < height)).astype(int)
    hsync = ((column >= width + h_front) & (column < width + h_front + h_sync)).astype(int)
    vsync = ((row >= height + v_front) & (row < height + v_front + v_sync)).astype(int)
    return rng.integers(0, BYTES, (len(de), LANES)), de, hsync, vsync


def test_rtl_dvi_frame():
    rgb, de, hsync, vsync = frame_stream(np.random.default_rng(15))
    want = encode(rgb, de, hsync, vsync)
    got = rtl_encode(rgb, de, hsync, vsync)
    bad = np.flatnonzero((got != want).any(axis=1))
    assert bad.size == 0, [(int(i), got[i].tolist(), want[i].tolist()) for i in bad[:10]]


def test_refuses_bad_inputs():
    with pytest.raises(ValueError, match=r"^TMDS data must be bytes, 0 to 255, not 256$"):
        encode_lane([1, 256], [1, 1], [0, 0], [0, 0])
    with pytest.raises(ValueError, match=r"^TMDS data must be one-dimensional, not of shape "
                                         r"\(1, 2\)$"):
        encode_lane([[1, 2]], [1, 1], [0, 0], [0, 0])
    with pytest.raises(ValueError, match=r"^TMDS de must be 0 or 1, not 2$"):
        encode_lane([1, 2], [1, 2], [0, 0], [0, 0])
    with pytest.raises(ValueError, match=r"^TMDS c1 must have the data's shape \(2,\), not "
                                         r"\(3,\)$"):
        encode_lane([1, 2], [1, 1], [0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match=r"^TMDS rgb must be of shape \(N, 3\), not "
                                         r"\(2, 4\)$"):
        encode(np.zeros((2, 4), dtype=int), [1, 1], [0, 0], [0, 0])

"""The DVI decoder against hand-worked TMDS symbols and a tiny hand-built video stream."""

import re

import numpy as np
import pytest

from golden.scene import MODES
from sim.video import (CONTROL_SYMBOLS, DATA_SYMBOLS, DISPARITY_BOUND, DecodeError,
                       VideoTiming, decode, frames, recover_timing)


# The control symbols by C1C0, as DVI 1.0 section 3.3 lists them bit 0 first:
# 0010101011, 1101010100, 0010101010, 1101010101; here written bit 9 first.
CTRL = {0b00: 0b1101010100, 0b01: 0b0010101011, 0b10: 0b0101010100, 0b11: 0b1010101011}

# Data symbols worked by hand from Figure 3-5. Stage 1 chains D[0] first: XNOR (q_m[8] = 0)
# when the byte has more than four ones, or four and D[0] = 0; XOR (q_m[8] = 1) otherwise.
# Stage 2: at running disparity 0, or for a balanced q_m[7:0], bit 9 = not q_m[8] and bits 0-7
# are q_m[7:0] inverted when q_m[8] = 0; otherwise bits 0-7 are inverted (bit 9 = 1) when
# the running disparity and q_m[7:0]'s excess of ones have the same sign.
#
# 0x00: no ones, XOR; every D[i] = 0 keeps q_m[0] = 0: q_m[7:0] = 0x00, q_m[8] = 1.
#   At 0 or above: as it is, 0b0_1_00000000, disparity 1 - 9 = -8.
#   Below 0: inverted, 0b1_1_11111111, +10.
# 0xFF: eight ones, XNOR; q_m[i] = not(q_m[i-1] xor 1) = q_m[i-1] = 1: q_m = 0xFF, q_m[8] = 0.
#   At 0 or above: inverted, 0b1_0_00000000, -8.  Below 0: as it is, 0b0_0_11111111, +6.
# 0x01: one one, XOR; q_m[0] = 1 and D[1..7] = 0 keep it: q_m = 0xFF, q_m[8] = 1.
#   At 0 or below: as it is, 0b0_1_11111111, +8.  Above 0: inverted, 0b1_1_00000000, -6.
# 0x10: one one, XOR; q_m[0..3] = 0, D[4] = 1 toggles, q_m[4..7] = 1: q_m = 0xF0, q_m[8] = 1,
#   balanced: 0b0_1_11110000, 0.
# 0x55 = D[0..7] 1,0,1,0,1,0,1,0: four ones, D[0] = 1, XOR: q_m[0..7] = 1,1,0,0,1,1,0,0,
#   0x33, q_m[8] = 1, balanced: 0b0_1_00110011, 0.
# 0xAA = D[0..7] 0,1,0,1,0,1,0,1: four ones, D[0] = 0, XNOR: q_m[0..7] = 0,0,1,1,0,0,1,1,
#   0xCC, q_m[8] = 0, balanced: inverted, 0b1_0_00110011, 0.
BALANCED = {0x10: 0b0111110000, 0x55: 0b0100110011, 0xAA: 0b1000110011}

# Two data periods, each symbol at the running disparity left by the one before (from 0).
# (byte, symbol, running disparity after it)
PERIOD_A = [(0x00, 0b0100000000, -8),     # at 0: as it is, -8
            (0xFF, 0b0011111111, -2),     # below 0: as it is, +6
            (0x10, 0b0111110000, -2),
            (0x55, 0b0100110011, -2),
            (0x01, 0b0111111111, +6),     # below 0: as it is, +8
            (0x00, 0b0100000000, -2),     # above 0: as it is, -8
            (0xAA, 0b1000110011, -2),
            (0xFF, 0b0011111111, +4)]     # below 0: as it is, +6
PERIOD_B = [(0x01, 0b0111111111, +8),     # at 0: as it is, +8
            (0x01, 0b1100000000, +2),     # above 0: inverted, -6
            (0xFF, 0b1000000000, -6),     # above 0: inverted, -8
            (0x00, 0b1111111111, +4),     # below 0: inverted, +10
            (0x00, 0b0100000000, -4),     # above 0: as it is, -8
            (0x55, 0b0100110011, -4),
            (0x10, 0b0111110000, -4),
            (0xAA, 0b1000110011, -4)]

# Symbols no compliant encoder sends:
# 0x10 chained with XNOR: q_m[0..7] = 0,1,0,1,1,0,1,0 (0x5A), balanced, q_m[8] = 0, so
# inverted: 0b1_0_10100101. But a byte of one one is chained with XOR.
XNOR_0x10 = 0b1010100101
# A balanced word with bit 9 = bit 8: 0b1_1_11110000 is q_m = 0x0F, XOR, the chaining of
# 0x11 (two ones: XOR is right), but balanced words go out with bit 9 = not bit 8.
BALANCED_WRONG_FORM = 0b1111110000


def _stage1(byte):
    """q_m[7:0] and q_m[8] of ``byte``, by Figure 3-5's first stage."""
    d = [byte >> i & 1 for i in range(8)]
    xnor = sum(d) > 4 or (sum(d) == 4 and d[0] == 0)
    q = [d[0]]
    for i in range(1, 8):
        q.append(q[-1] ^ d[i] ^ xnor)
    return sum(bit << i for i, bit in enumerate(q)), int(not xnor)


def _spec_encode(data):
    """One lane's data period by Figure 3-5, from a count of 0: the symbols and the count
    after each."""
    cnt, symbols, counts = 0, [], []
    for byte in data:
        q_m, q8 = _stage1(byte)
        excess = 2 * bin(q_m).count("1") - 8
        if cnt == 0 or excess == 0:
            invert = not q8
        else:
            invert = (cnt > 0) == (excess > 0)
        word = (q_m ^ 0xFF) if invert else q_m
        symbol = int(invert) << 9 | q8 << 8 | word
        cnt += 2 * bin(symbol).count("1") - 10
        symbols.append(symbol)
        counts.append(cnt)
    return symbols, counts


def test_control_symbols():
    assert CONTROL_SYMBOLS == CTRL


def test_valid_data_symbols_are_the_460_an_encoder_can_send():
    # From each byte forwards: an unbalanced q_m[7:0] in both forms, a balanced one in the
    # form with bit 9 = not bit 8.
    sent = {}
    for byte in range(256):
        q_m, q8 = _stage1(byte)
        as_is, inverted = q8 << 8 | q_m, 1 << 9 | q8 << 8 | (q_m ^ 0xFF)
        if bin(q_m).count("1") != 4:
            sent[as_is] = sent[inverted] = byte
        else:
            sent[inverted if q8 == 0 else as_is] = byte
    assert len(DATA_SYMBOLS) == len(sent) == 460
    assert DATA_SYMBOLS.tolist() == sorted(sent)
    assert not set(CTRL.values()) & set(sent)
    decoded = decode(np.repeat(DATA_SYMBOLS[:, None], 3, axis=1))
    assert decoded.de.all() and not decoded.invalid.any()
    assert (decoded.rgb == np.array([sent[s] for s in DATA_SYMBOLS])[:, None]).all()

    everything = decode(np.repeat(np.arange(1024)[:, None], 3, axis=1), limit=1000)
    invalid = sorted(set(range(1024)) - set(sent) - set(CTRL.values()))
    assert np.flatnonzero(everything.invalid[:, 0]).tolist() == invalid
    assert len(invalid) == 1024 - 460 - 4


def test_hand_worked_periods():
    # Blanking, period A on blue, B on green and balanced symbols on red, blanking, and the
    # same the other way round; C1C0 on lane 0 = VSYNC HSYNC.
    red = [0xAA, 0x55, 0x10, 0xAA, 0x55, 0x10, 0xAA, 0x55]
    lanes = [[CTRL[0b10]] + [s for _, s, _ in PERIOD_A] + [CTRL[0b01]] +
             [s for _, s, _ in PERIOD_B] + [CTRL[0b11]],
             [CTRL[0]] + [s for _, s, _ in PERIOD_B] + [CTRL[0]] +
             [s for _, s, _ in PERIOD_A] + [CTRL[0]],
             [CTRL[0]] + [BALANCED[b] for b in red] + [CTRL[0]] +
             [BALANCED[b] for b in red] + [CTRL[0]]]
    decoded = decode(np.array(lanes).T)
    assert decoded.errors == []
    blank = [False]
    assert decoded.de.tolist() == blank + [True] * 8 + blank + [True] * 8 + blank
    assert decoded.vsync.tolist() == [True] * 9 + [False] * 9 + [True]
    assert decoded.hsync.tolist() == [False] * 9 + [True] * 10
    a, b = [byte for byte, _, _ in PERIOD_A], [byte for byte, _, _ in PERIOD_B]
    assert decoded.rgb.tolist() == [[0, 0, 0]] + [list(p) for p in zip(red, b, a)] + \
        [[0, 0, 0]] + [list(p) for p in zip(red, a, b)] + [[0, 0, 0]]
    a, b = [cnt for _, _, cnt in PERIOD_A], [cnt for _, _, cnt in PERIOD_B]
    assert decoded.disparity.tolist() == [[0, 0, 0]] + [[x, y, 0] for x, y in zip(a, b)] + \
        [[0, 0, 0]] + [[y, x, 0] for x, y in zip(a, b)] + [[0, 0, 0]]
    # Both periods reach the bound, A at its start and B at its: it is no error.
    assert DISPARITY_BOUND == max(abs(c) for _, _, c in PERIOD_A + PERIOD_B) == 8


def test_agrees_with_the_encode_algorithm_at_every_reachable_disparity():
    rng = np.random.default_rng(1)
    lanes, counts, data = [], [], []
    for _ in range(3):
        # Half the bytes are the ones with the most unbalanced words, to reach the extremes.
        lane = np.where(rng.random(2000) < 0.5, rng.integers(0, 256, 2000),
                        rng.choice([0x00, 0x01, 0xFE, 0xFF], 2000))
        symbols, cnt = [], []
        for period in np.split(lane, [300, 310, 1200, 1201]):
            s, c = _spec_encode(period.tolist())
            symbols += [CTRL[0]] + s
            cnt += [0] + c
        lanes.append(symbols)
        counts.append(cnt)
        data.append(lane)
    decoded = decode(np.array(lanes).T)
    assert decoded.errors == []
    assert (decoded.disparity == np.array(counts).T).all()
    assert np.abs(decoded.disparity).max() == DISPARITY_BOUND
    active = np.array(lanes[0]) != CTRL[0]
    assert (decoded.rgb[active] == np.array(data).T[:, ::-1]).all()


def test_flags_a_wrong_form_and_a_drifting_disparity():
    # Byte 0x01 sent as it is, +8, three times on red: a compliant encoder inverts it from
    # the second on.
    balanced = BALANCED[0x10]
    symbols = [(CTRL[0], CTRL[0], CTRL[0])] + [(balanced, balanced, 0b0111111111)] * 3 + \
        [(CTRL[0], CTRL[0], CTRL[0])]
    decoded = decode(symbols)
    assert decoded.disparity[:, 2].tolist() == [0, 8, 16, 24, 0]
    assert decoded.errors == [
        "cycle 2, lane 2: at running disparity +8 a compliant encoder sends byte 0x01 as "
        "0b1100000000, not 0b0111111111",
        "cycle 2, lane 2: running disparity +16, beyond ±8",
        "cycle 3, lane 2: at running disparity +16 a compliant encoder sends byte 0x01 as "
        "0b1100000000, not 0b0111111111"]
    # At disparity 0 the form is fixed: bit 9 = not bit 8.
    decoded = decode([(CTRL[0], CTRL[0], CTRL[0]), (0b1100000000, balanced, balanced)])
    assert decoded.errors == [
        "cycle 1, lane 0: at running disparity +0 a compliant encoder sends byte 0x01 as "
        "0b0111111111, not 0b1100000000"]


def test_a_period_under_way_at_the_start_is_not_checked():
    decoded = decode([(0b0111111111,) * 3] * 3 + [(CTRL[0],) * 3])
    assert decoded.errors == []
    assert decoded.disparity[:, 0].tolist() == [8, 16, 24, 0]


# A tiny video timing: 8x4 active in 12x7, pulses as [start, stop) from the first active
# pixel of a line and the first active line of a frame.
WIDTH, HEIGHT, H_TOTAL, V_TOTAL = 8, 4, 12, 7
HSYNC, VSYNC = (9, 11), (5, 6)
FRAME = H_TOTAL * V_TOTAL


def _video(n, hsync_high=False, vsync_high=False):
    """``n`` frames from the first active pixel of the first: the (n·84, 3) symbols and each
    frame's (height, width, 3) picture. Blue is period A on every line, green and red balanced
    symbols that change with the row and column (red with the frame too)."""
    symbols, pictures = [], []
    bytes_ = list(BALANCED)
    for f in range(n):
        picture = np.zeros((HEIGHT, WIDTH, 3), dtype=np.uint8)
        for row in range(V_TOTAL):
            for col in range(H_TOTAL):
                if row < HEIGHT and col < WIDTH:
                    red, green = bytes_[(row + 2 * col + f) % 3], bytes_[(row + col) % 3]
                    blue, blue_symbol, _ = PERIOD_A[col]
                    picture[row, col] = red, green, blue
                    symbols.append((blue_symbol, BALANCED[green], BALANCED[red]))
                else:
                    hsync = (HSYNC[0] <= col < HSYNC[1]) == hsync_high
                    vsync = (VSYNC[0] <= row < VSYNC[1]) == vsync_high
                    symbols.append((CTRL[vsync << 1 | hsync], CTRL[0], CTRL[0]))
        pictures.append(picture)
    return np.array(symbols), pictures


TINY = VideoTiming(width=8, height=4, h_total=12, v_total=7, hsync=(9, 11), vsync=(5, 6),
                   hsync_active_high=False, vsync_active_high=False)
AT_VSYNC = VSYNC[0] * H_TOTAL       # cycle 60 of a frame: its vsync pulse starts


@pytest.mark.parametrize("start, length, shown", [
    (AT_VSYNC, FRAME + 10, [1]),            # one complete frame and a little
    (AT_VSYNC, 2 * FRAME + 40, [1, 2]),
    (AT_VSYNC + 1, 2 * FRAME + 40, [1, 2]),  # one clock into the vsync pulse
    (30, 3 * FRAME - 30, [1, 2]),           # in an active line: row 2, column 6
    (0, 2 * FRAME + 70, [1, 2]),            # at frame 0's first pixel: its start is unseen
])
def test_recovers_timing_and_frames(start, length, shown):
    symbols, pictures = _video(4)
    decoded = decode(symbols[start:start + length])
    assert decoded.errors == []
    assert recover_timing(decoded) == TINY
    got = frames(decoded, TINY)
    assert len(got) == len(shown)
    for picture, f in zip(got, shown):
        assert (picture == pictures[f]).all()


@pytest.mark.parametrize("hsync_high, vsync_high", [(True, False), (False, True),
                                                    (True, True)])
def test_recovers_polarity(hsync_high, vsync_high):
    symbols, _ = _video(3, hsync_high, vsync_high)
    decoded = decode(symbols[AT_VSYNC:AT_VSYNC + FRAME + 10])
    assert recover_timing(decoded) == VideoTiming(
        width=8, height=4, h_total=12, v_total=7, hsync=(9, 11), vsync=(5, 6),
        hsync_active_high=hsync_high, vsync_active_high=vsync_high)


def test_recovers_a_standard_mode():
    # 640x480@60 from its vsync pulse to a little after one frame, balanced symbols only.
    mode = MODES["640x480@60"]
    row, col = np.divmod(np.arange(mode["v_total"] * mode["h_total"]), mode["h_total"])
    de = (row < mode["height"]) & (col < mode["width"])
    hsync = (col >= mode["hsync"][0]) & (col < mode["hsync"][1])
    vsync = (row >= mode["vsync"][0]) & (row < mode["vsync"][1])
    ctrl = np.array([CTRL[c] for c in range(4)])
    pixel = np.array(list(BALANCED.values()))[(row + col) % 3]
    lane0 = np.where(de, pixel, ctrl[(~vsync).astype(int) << 1 | (~hsync).astype(int)])
    lanes = np.column_stack([lane0, np.where(de, pixel, CTRL[0]), np.where(de, pixel, CTRL[0])])
    start = mode["vsync"][0] * mode["h_total"]
    decoded = decode(np.concatenate([lanes[start:], lanes[:start + 1000]]))
    assert decoded.errors == []
    timing = recover_timing(decoded)
    assert timing == VideoTiming(**{name: mode[name] for name in (
        "width", "height", "h_total", "v_total", "hsync", "vsync")},
        hsync_active_high=False, vsync_active_high=False)
    (picture,) = frames(decoded, timing)
    assert (picture == np.array(list(BALANCED))[(row + col)[de] % 3].reshape(
        mode["height"], mode["width"], 1)).all()


def _from_vsync(length=2 * FRAME + 40):
    """The stream from frame 0's vsync pulse: pulses start at cycles 0, 84 and 168; hsync
    pulses at 9 + 12j, so cycle t >= 9 is on line (t - 9) // 12 + 1; frame 1's active lines
    start at 24, 36, 48 and 60, frame 2's at 108, 120, 132 and 144."""
    symbols, _ = _video(4)
    return symbols[AT_VSYNC:AT_VSYNC + length].copy()


def test_flags_invalid_symbols():
    symbols = _from_vsync()
    symbols[26, 1] = XNOR_0x10
    symbols[50, 2] = BALANCED_WRONG_FORM
    decoded = decode(symbols)
    assert decoded.errors == [
        "cycle 26, lane 1: 0b1010100101 is neither a control nor a data symbol",
        "cycle 50, lane 2: 0b1111110000 is neither a control nor a data symbol"]
    assert np.argwhere(decoded.invalid).tolist() == [[26, 1], [50, 2]]
    assert decoded.de[26] and decoded.rgb[26, 1] == 0 and decoded.rgb[50, 0] == 0


def test_flags_lanes_out_of_step():
    symbols = _from_vsync()
    symbols[:, 1] = np.concatenate([[CTRL[0]], symbols[:-1, 1]])
    decoded = decode(symbols, limit=3)
    assert decoded.errors == [
        "cycle 24: the lanes disagree on DE (lane 0 data, lane 1 control, lane 2 data)",
        "cycle 32: the lanes disagree on DE (lane 0 control, lane 1 data, lane 2 control)",
        "cycle 36: the lanes disagree on DE (lane 0 data, lane 1 control, lane 2 data)"]
    assert decoded.de[24] and not decoded.de[32]


def test_flags_control_other_than_00_on_lanes_1_and_2():
    symbols = _from_vsync()
    symbols[1, 2] = CTRL[0b01]
    symbols[2, 1] = CTRL[0b11]
    assert decode(symbols).errors == ["cycle 1, lane 2: control C1C0 = 01, not 00",
                                      "cycle 2, lane 1: control C1C0 = 11, not 00"]


BLANK = (CTRL[0b11], CTRL[0], CTRL[0])          # neither pulse, negative polarity


def _delete(first, stop):
    def change(s):
        return np.delete(s, np.s_[first:stop], axis=0)
    return change


def _set(cycles, value):
    def change(s):
        s[cycles] = value
        return s
    return change


def _shift_line(s):
    # Frame 1's row 2, cycles 48-55, one clock later.
    s[49:57] = s[48:56].copy()
    s[48] = BLANK
    return s


def _lower_frame_2(s):
    # Frame 2's first active line blank, and its row 4 (cycles 156-163) active.
    s[156:164] = s[108:116].copy()
    s[108:116] = BLANK
    return s


@pytest.mark.parametrize("change, message", [
    # Row 4 of frame 1, column 3, gone: the hsync pulse after cycle 69 (line 6) comes early.
    (_delete(75, 76), "cycle 69, line 6: 11 clocks to the next hsync pulse, not 12 as on "
                      "line 1"),
    # The pulse at 69 held low at column 11 too.
    (_set((71, 0), CTRL[0b10]), "cycle 69, line 6: hsync pulse 3 clocks long, not 2 as on "
                                "line 1"),
    # Frame 1's row 2 (line 4) ends a pixel early.
    (_set(55, BLANK), "cycle 48, line 4: 7 active pixels, not 8 as on line 2"),
    (_shift_line, "cycle 49, line 4: active pixels start 4 clocks after the hsync pulse, not "
                  "3 as on line 2"),
    # Frame 2's row 4 gone: its vsync pulse comes a line early.
    (_delete(156, 168), "cycle 84, line 7: 72 clocks to the next vsync pulse, not 84 as from "
                        "cycle 0"),
    # Frame 2's vsync pulse half a line longer: low in row 6's columns 0-5 (cycles 180-185).
    (_set((np.s_[180:186], 0), CTRL[0b01]), "cycle 168, line 14: vsync pulse 18 clocks long, "
                                            "not 12 as at cycle 0"),
    # Frame 2's last active line blank.
    (_set(np.s_[144:152], BLANK), "cycle 84, line 7: 3 active lines to the next vsync pulse, "
                                  "not 4 as from cycle 0"),
    # Frame 1's row 1 blank.
    (_set(np.s_[36:44], BLANK), "cycle 48, line 4: 24 clocks after the active line before "
                                "it, not one line of 12"),
    (_lower_frame_2, "cycle 120, line 10: the frame's first active line starts 36 clocks "
                     "after its vsync pulse, not 24 as after the one at cycle 0"),
])
def test_refuses_inconsistent_timing(change, message):
    decoded = decode(change(_from_vsync()))
    with pytest.raises(DecodeError, match=f"^{re.escape(message)}$"):
        recover_timing(decoded)


@pytest.mark.parametrize("symbols, message", [
    (_from_vsync()[:5], "no complete line in 5 clocks: hsync pulses start at cycles []"),
    (_video(2)[0][:100], "no complete frame in 100 clocks: vsync pulses start at cycles [60]"),
    ([(CTRL[0b01],) + (CTRL[0],) * 2] * 2 + [(CTRL[0],) * 3] * 2,
     "hsync is high for 2 of 4 clocks, as long as it is low: no pulse to tell its polarity "
     "by"),
    # Frame 1's vsync pulse a clock late.
    (_set((84, 0), BLANK[0])(_from_vsync(FRAME + 10)),
     "cycle 0, line 0: 85 clocks to the next vsync pulse, not a whole number of 12-clock "
     "lines"),
    # Rows 4 to 6 of a frame: two hsync pulses, no active pixel.
    (_video(1)[0][48:78], "no complete active line in 30 clocks"),
])
def test_refuses_a_stream_without_a_timing(symbols, message):
    with pytest.raises(DecodeError, match=f"^{re.escape(message)}$"):
        recover_timing(decode(symbols))


def test_frames_refuses_a_timing_the_stream_does_not_have():
    decoded = decode(_from_vsync())
    wide = VideoTiming(**{**TINY.__dict__, "width": 9})
    with pytest.raises(DecodeError, match=r"^the frame from cycle 24: row 0, column 8 "
                                          r"\(cycle 32\) is not an active pixel$"):
        frames(decoded, wide)


@pytest.mark.parametrize("symbols, message", [
    (np.zeros(5, dtype=int), r"symbols must be an \(N, 3\) array, one symbol per clock and "
                             r"lane, not shape \(5,\)"),
    (np.zeros((2, 3)), r"symbols must be integers, not float64"),
    ([(0, 0, 0), (0, 0, 1024)], r"symbols must be 10-bit, not 1024 at cycle 1, lane 2"),
])
def test_decode_checks_its_symbols(symbols, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        decode(symbols)


def test_decode_checks_its_limit():
    with pytest.raises(ValueError, match=r"^limit must be a positive integer, not 0$"):
        decode([(CTRL[0],) * 3], limit=0)

"""A DVI 1.0 link's three TMDS lanes decoded and checked, and the video timing and frames
recovered from them.

Nothing here knows the project's encoder. The symbols a compliant encoder can send, the one it
must send for a byte at a given running disparity, and how far that disparity can stray are
derived from the specification alone (DVI 1.0, section 3.2.2 and its Figure 3-5, the T.M.D.S.
encode algorithm; section 3.3, the data and control periods), so that an encoder's bug shows
up as an error here rather than being repeated.
"""

from dataclasses import dataclass

import numpy as np


__all__ = ["CONTROL_SYMBOLS", "DATA_SYMBOLS", "DISPARITY_BOUND", "DecodeError", "Decoded",
           "decode", "VideoTiming", "recover_timing", "frames"]


#: The control symbols by C1C0, written bit 9 first; bit 0 is the first on the wire.
CONTROL_SYMBOLS = {0b00: 0b1101010100, 0b01: 0b0010101011,
                   0b10: 0b0101010100, 0b11: 0b1010101011}

#: The largest running disparity, in either sign, a compliant encoder reaches in a data
#: period (see :func:`decode`).
DISPARITY_BOUND = 8

_SYMBOLS = np.arange(1 << 10)
# Per symbol: ones minus zeros; C1C0 of a control symbol, -1 for every other.
_DISPARITY = 2 * (_SYMBOLS[:, None] >> np.arange(10) & 1).sum(axis=1) - 10
_CONTROL = np.full(_SYMBOLS.size, -1)
_CONTROL[list(CONTROL_SYMBOLS.values())] = list(CONTROL_SYMBOLS)


def _data_tables():
    """For every 10-bit symbol read as a data symbol: whether a compliant encoder can send it,
    its byte, and the balance (ones minus zeros) of its transition-minimised word q_m[7:0]."""
    bit9, bit8 = _SYMBOLS >> 9 & 1, _SYMBOLS >> 8 & 1
    q_m = (_SYMBOLS & 0xFF) ^ (0xFF * bit9)
    q = q_m[:, None] >> np.arange(8) & 1
    # Stage 1 chains q_m[i] = q_m[i-1] XOR D[i] when bit 8 is 1, XNOR when it is 0.
    d = q.copy()
    d[:, 1:] = q[:, 1:] ^ q[:, :-1] ^ (1 - bit8)[:, None]
    byte = (d << np.arange(8)).sum(axis=1)
    ones = d.sum(axis=1)
    xnor = (ones > 4) | ((ones == 4) & (d[:, 0] == 0))
    balance = 2 * q.sum(axis=1) - 8
    valid = (xnor == (bit8 == 0)) & ((balance != 0) | (bit9 != bit8))
    return valid, byte, balance


_VALID, _BYTE, _BALANCE = _data_tables()
#: Every data symbol a compliant encoder can send, in increasing order (see :func:`decode`).
DATA_SYMBOLS = np.flatnonzero(_VALID)

_CONTROL_KIND, _DATA_KIND, _INVALID_KIND = 0, 1, 2
_KIND_NAMES = ("control", "data", "invalid")


class DecodeError(ValueError):
    """A stream whose video timing cannot be recovered; the message names the cycle and the
    line."""


@dataclass
class Decoded:
    """What the three lanes carried on every clock, and what is wrong with it.

    Members
    -------
    de : (N,) bool
        The lanes carry data symbols (at least two of the three do).
    hsync, vsync : (N,) bool
        The pin levels, C0 and C1 of lane 0's control symbols; each holds its last level
        wherever lane 0 sends none, and is low before its first.
    rgb : (N, 3) uint8
        The bytes, red, green and blue (lanes 2, 1 and 0); 0 in blanking and wherever a lane
        sends no data symbol.
    invalid : (N, 3) bool
        Per lane, a symbol that is neither a control symbol nor one of ``DATA_SYMBOLS``.
    disparity : (N, 3) int64
        Per lane, ones minus zeros of the symbols sent in the data period so far, this one
        included; 0 on control symbols, where the count restarts.
    errors : list of str
        The first problems, one line each, in order of cycle then lane.
    """
    de: np.ndarray
    hsync: np.ndarray
    vsync: np.ndarray
    rgb: np.ndarray
    invalid: np.ndarray
    disparity: np.ndarray
    errors: list


def _running_disparity(period, symbols):
    """Per lane, the running disparity within each run of ``period``, and the first cycle of
    the run each cycle belongs to."""
    step = np.where(period, _DISPARITY[symbols], 0)
    total = np.cumsum(step, axis=0)
    start = period & ~np.vstack([np.zeros((1, 3), dtype=bool), period[:-1]])
    cycles = np.arange(len(symbols))[:, None]
    first = np.maximum.accumulate(np.where(start, cycles, 0), axis=0)
    lanes = np.arange(3)[None, :]
    disparity = np.where(period, total - (total - step)[first, lanes], 0)
    return disparity, first


def decode(symbols, *, limit=20):
    """The DE, sync levels and pixels the three lanes carry, with every departure from what a
    DVI-compliant encoder sends.

    A symbol is a control symbol (``CONTROL_SYMBOLS``), a data symbol (``DATA_SYMBOLS``) or
    invalid. Bit 9 of a data symbol says bits 0-7 are the transition-minimised word q_m[7:0]
    inverted, and bit 8 is q_m[8]: 1 for XOR chaining, 0 for XNOR. The encoder chains with
    XNOR exactly when the byte has more than four ones, or four and bit 0 clear, so a symbol
    whose bit 8 is not the chaining its own byte calls for is never sent, and each of the 256
    bytes has one q_m. A balanced q_m[7:0] (four ones) always goes out with bit 9 = not
    bit 8, as does any word at running disparity 0; elsewhere an unbalanced word goes out in
    whichever form pulls the disparity towards 0, and since both signs arise in a data period
    (one unbalanced symbol from 0 gives either), in both forms. 52 bytes have a balanced
    q_m[7:0] and 204 an unbalanced one: 52 + 2 * 204 = 460 data symbols are valid. None is a
    control symbol: stage 1 keeps q_m[7:0] to at most three transitions, and a control
    symbol's bits 0-7 have six.

    A lane's running disparity restarts at 0 with each data period, as the encoder's count
    does in blanking, and stays even. ``DISPARITY_BOUND`` is 8. A balanced word's symbol has
    disparity 0. From a positive disparity, an unbalanced word goes out in the form whose
    bits 0-7 have more zeros, by 2 at least, and bits 8 and 9 add at most +2: no symbol raises
    the disparity, and the most one lowers it is 10 (``0b0000000000``, byte 0xFE), from +2 or
    more to -8 or more. By symmetry, from a negative disparity it rises to +8 at most. From 0,
    bits 8 and 9 differ and bits 0-7 move it by 8 at most, as byte 0x01 does
    (``0b0111111111``). A data period under way at cycle 0 began at an unknown disparity: it
    is counted from 0 and not checked.

    Parameters
    ----------
    symbols : (N, 3) array of int
        Each clock's three 10-bit symbols, lane 0 first, bit 0 the first on the wire.
    limit : int
        How many problems ``errors`` lists at most.

    Returns
    -------
    Decoded
        Its ``errors`` name (cycle, lane, what): invalid symbols; lanes that disagree on DE;
        control symbols other than C1C0 = 00 on lanes 1 and 2; data symbols in the other form
        than a compliant encoder sends at the running disparity before them; and each cycle a
        lane's running disparity goes beyond ``DISPARITY_BOUND``.

    Raises
    ------
    ValueError
        If ``symbols`` is not an (N, 3) array of integers from 0 to 1023, or ``limit`` is
        not a positive integer.
    """
    symbols = _checked(symbols, limit)
    control = _CONTROL[symbols]
    kind = np.where(control >= 0, _CONTROL_KIND,
                    np.where(_VALID[symbols], _DATA_KIND, _INVALID_KIND))
    data = kind == _DATA_KIND
    de = data.sum(axis=1) >= 2
    rgb = np.where(data & de[:, None], _BYTE[symbols], 0)[:, ::-1].astype(np.uint8)
    hsync, vsync = _sync_levels(kind[:, 0] == _CONTROL_KIND, control[:, 0])

    # A lane's data period lasts until its next control symbol: an invalid symbol in it
    # still counts towards the disparity.
    period = kind != _CONTROL_KIND
    disparity, first = _running_disparity(period, symbols)
    found = (_symbol_faults(symbols, kind, control, limit) +
             _disparity_faults(symbols, kind, disparity, first, limit))
    errors = [message for *_, message in sorted(found)[:limit]]
    return Decoded(de, hsync, vsync, rgb, kind == _INVALID_KIND, disparity, errors)


def _checked(symbols, limit):
    """``symbols`` as an (N, 3) int64 array, after checking it and ``limit`` (:func:`decode`)."""
    symbols = np.asarray(symbols)
    if symbols.ndim != 2 or symbols.shape[1] != 3:
        raise ValueError(f"symbols must be an (N, 3) array, one symbol per clock and lane, "
                         f"not shape {symbols.shape}")
    if not np.issubdtype(symbols.dtype, np.integer):
        raise ValueError(f"symbols must be integers, not {symbols.dtype}")
    wide = np.argwhere((symbols < 0) | (symbols >= _SYMBOLS.size))
    if wide.size:
        t, lane = wide[0]
        raise ValueError(f"symbols must be 10-bit, not {symbols[t, lane]} at cycle {t}, "
                         f"lane {lane}")
    if not isinstance(limit, int) or limit < 1:
        raise ValueError(f"limit must be a positive integer, not {limit!r}")
    return symbols.astype(np.int64)


def _sync_levels(is_control, control):
    """The hsync and vsync levels of lane 0, whose symbols are control symbols where
    ``is_control``, with C1C0 ``control``: each held from the last control symbol, low before
    the first."""
    cycles = np.arange(is_control.size)
    last = np.maximum.accumulate(np.where(is_control, cycles, -1))
    level = np.where(last >= 0, control[np.maximum(last, 0)], 0)
    return (level & 1).astype(bool), (level >> 1).astype(bool)


def _symbol_faults(symbols, kind, control, limit):
    """Invalid symbols, lanes that disagree on DE, and control symbols other than C1C0 = 00 on
    lanes 1 and 2, the first ``limit`` of each: (cycle, lane, fault, message) each."""
    found = []
    for t, lane in np.argwhere(kind == _INVALID_KIND)[:limit]:
        found.append((t, lane, 0, f"cycle {t}, lane {lane}: 0b{symbols[t, lane]:010b} is "
                                  f"neither a control nor a data symbol"))
    disagree = np.flatnonzero((kind == _DATA_KIND).any(axis=1) &
                              (kind == _CONTROL_KIND).any(axis=1))
    for t in disagree[:limit]:
        lanes = ", ".join(f"lane {lane} {_KIND_NAMES[kind[t, lane]]}" for lane in range(3))
        found.append((t, -1, 1, f"cycle {t}: the lanes disagree on DE ({lanes})"))
    for t, lane in np.argwhere(control[:, 1:] > 0)[:limit]:
        found.append((t, lane + 1, 2, f"cycle {t}, lane {lane + 1}: control C1C0 = "
                                      f"{control[t, lane + 1]:02b}, not 00"))
    return found


def _disparity_faults(symbols, kind, disparity, first, limit):
    """Data symbols in the other form than a compliant encoder sends at the running disparity
    before them, and each cycle a lane's running disparity goes beyond ``DISPARITY_BOUND``, in
    the data periods that began in the stream (``first``, from :func:`_running_disparity`), the
    first ``limit`` of each: (cycle, lane, fault, message) each."""
    period = kind != _CONTROL_KIND
    checked = period & (first > 0)
    before = disparity - _DISPARITY[symbols] * period
    balance = _BALANCE[symbols]
    inverted = (symbols >> 9 & 1).astype(bool)
    # At disparity 0 the form is fixed, bit 9 = not bit 8; elsewhere it pulls towards 0.
    wants_inverted = np.where(before == 0, (symbols >> 8 & 1) == 0,
                              (before > 0) == (balance > 0))
    wrong_form = checked & (kind == _DATA_KIND) & (balance != 0) & (inverted != wants_inverted)
    beyond = checked & (np.abs(disparity) > DISPARITY_BOUND)
    crossing = beyond & ~np.vstack([np.zeros((1, 3), dtype=bool), beyond[:-1]])
    found = []
    for t, lane in np.argwhere(wrong_form)[:limit]:
        found.append((t, lane, 3, f"cycle {t}, lane {lane}: at running disparity "
                                  f"{before[t, lane]:+d} a compliant encoder sends byte "
                                  f"0x{_BYTE[symbols[t, lane]]:02x} as "
                                  f"0b{symbols[t, lane] ^ 0x2FF:010b}, not "
                                  f"0b{symbols[t, lane]:010b}"))
    for t, lane in np.argwhere(crossing)[:limit]:
        found.append((t, lane, 4, f"cycle {t}, lane {lane}: running disparity "
                                  f"{disparity[t, lane]:+d}, beyond ±{DISPARITY_BOUND}"))
    return found


@dataclass(frozen=True)
class VideoTiming:
    """A video timing as ``golden.scene.MODES`` gives one: columns counted from a line's
    first active pixel, lines from a frame's first active line, pulses as [start, stop).

    Members
    -------
    width, height : int
        Active pixels per line, active lines per frame.
    h_total, v_total : int
        Clocks per line, lines per frame.
    hsync, vsync : tuple of 2 int
        The sync pulses, in columns and lines.
    hsync_active_high, vsync_active_high : bool
        The pulse is the high level: the one each pin holds for the shorter time.
    """
    width: int
    height: int
    h_total: int
    v_total: int
    hsync: tuple
    vsync: tuple
    hsync_active_high: bool
    vsync_active_high: bool


def _edges(level):
    """The cycles at which ``level`` rises, and at which it falls; never cycle 0."""
    change = np.flatnonzero(level[1:] != level[:-1]) + 1
    return change[level[change]], change[~level[change]]


def _polarity(level, name):
    """True if ``level`` is high for less than half the stream."""
    high = int(np.count_nonzero(level))
    if 2 * high == level.size:
        raise DecodeError(f"{name} is high for {high} of {level.size} clocks, as long as it is "
                          f"low: no pulse to tell its polarity by")
    return 2 * high < level.size


def _complete(starts, ends):
    """The runs that start at ``starts`` and end in the stream: their starts and lengths."""
    after = np.searchsorted(ends, starts)
    whole = after < ends.size
    return starts[whole], ends[after[whole]] - starts[whole]


def _first_other(values):
    """The index of the first of ``values`` that differs from the first, or None."""
    other = np.flatnonzero(values != values[0])
    return int(other[0]) if other.size else None


def recover_timing(decoded):
    """The video timing of a decoded stream, the same on every line and every frame.

    Lines are counted from the stream's start: line 0 is the one under way at cycle 0, and
    each hsync pulse starts the next. A frame is what lies between two vsync pulse starts.
    Only complete lines and frames count, not an active line under way at cycle 0 or a frame
    that lacks a vsync pulse start before or after it. A vsync pulse under way at cycle 0 is
    taken to start there (the stream may begin with one) unless a later whole pulse is
    longer: a pulse cut short by the start is only ever shorter.

    Parameters
    ----------
    decoded : Decoded

    Returns
    -------
    VideoTiming

    Raises
    ------
    DecodeError
        If a sync pin has no polarity, if there is no complete line or frame, or if a line or
        frame differs from the first: its hsync or vsync period or pulse, its active pixels'
        number or place, its active lines' number, succession or place after the vsync pulse.
    """
    hsync_high, starts, h_total, hsync_length = _horizontal(decoded)
    rises, width = _active_lines(decoded.de, starts, h_total)
    vsync_high, vstarts, frame_period, vsync_length = _vertical(decoded, starts, h_total)
    lead, height = _frame_lines(rises, vstarts, starts, h_total)
    head = vstarts[0] + lead
    hsync_start = int((starts[0] - head) % h_total)
    vsync_start = int((vstarts[1] - head) // h_total)
    vsync_stop = int((vstarts[1] + vsync_length - head) // h_total)
    return VideoTiming(width=width, height=int(height), h_total=h_total,
                       v_total=int(frame_period) // h_total,
                       hsync=(hsync_start, hsync_start + hsync_length),
                       vsync=(vsync_start, vsync_stop),
                       hsync_active_high=hsync_high, vsync_active_high=vsync_high)


def _where(starts, t):
    """Cycle ``t`` and its line, as the errors name them: lines counted from the stream's
    start, each hsync pulse (starting at ``starts``) starting the next."""
    return f"cycle {t}, line {_line(starts, t)}"


def _line(starts, t):
    """The line of cycle ``t``, for hsync pulses that start at ``starts`` (:func:`_where`)."""
    return int(np.searchsorted(starts, t, side="right"))


def _horizontal(decoded):
    """hsync's polarity (True: high pulses), its pulses' starts, the line's period and the
    pulse's length, the same on every line (:func:`recover_timing`)."""
    n = decoded.de.size
    hsync_high = _polarity(decoded.hsync, "hsync")
    starts, falls = _edges(decoded.hsync == hsync_high)
    if starts.size < 2:
        raise DecodeError(f"no complete line in {n} clocks: hsync pulses start at cycles "
                          f"{starts.tolist()}")
    periods = np.diff(starts)
    h_total = int(periods[0])
    i = _first_other(periods)
    if i is not None:
        raise DecodeError(f"{_where(starts, starts[i])}: {periods[i]} clocks to the next hsync "
                          f"pulse, not {h_total} as on line 1")
    pulses, lengths = _complete(starts, falls)
    i = _first_other(lengths)
    if i is not None:
        raise DecodeError(f"{_where(starts, pulses[i])}: hsync pulse {lengths[i]} clocks long, "
                          f"not {lengths[0]} as on line 1")
    return hsync_high, starts, h_total, int(lengths[0])


def _active_lines(de, starts, h_total):
    """The cycles at which the complete active lines start, and their active pixels, the same
    number at the same place on every line (:func:`recover_timing`)."""
    rises, widths = _complete(*_edges(de))
    if not rises.size:
        raise DecodeError(f"no complete active line in {de.size} clocks")
    width, first = int(widths[0]), _line(starts, rises[0])
    if width >= h_total:
        raise DecodeError(f"{_where(starts, rises[0])}: {width} active pixels in a row, more "
                          f"than a line of {h_total} clocks holds")
    i = _first_other(widths)
    if i is not None:
        raise DecodeError(f"{_where(starts, rises[i])}: {widths[i]} active pixels, not {width} "
                          f"as on line {first}")
    offsets = (rises - starts[0]) % h_total
    i = _first_other(offsets)
    if i is not None:
        raise DecodeError(f"{_where(starts, rises[i])}: active pixels start {offsets[i]} clocks "
                          f"after the hsync pulse, not {offsets[0]} as on line {first}")
    return rises, width


def _vertical(decoded, starts, h_total):
    """vsync's polarity (True: high pulses), its pulses' starts, the frame's period, a whole
    number of ``h_total``-clock lines, and the pulse's length, the same on every frame
    (:func:`recover_timing`)."""
    n = decoded.de.size
    vsync_high = _polarity(decoded.vsync, "vsync")
    pulse = decoded.vsync == vsync_high
    vstarts, vends = _edges(pulse)
    vpulses, vlengths = _complete(vstarts, vends)
    if pulse[0] and vends.size and not (vlengths.size and vends[0] < vlengths[0]):
        vstarts = np.concatenate([[0], vstarts])
        vpulses, vlengths = np.concatenate([[0], vpulses]), np.concatenate([[vends[0]],
                                                                             vlengths])
    if vstarts.size < 2:
        raise DecodeError(f"no complete frame in {n} clocks: vsync pulses start at cycles "
                          f"{vstarts.tolist()}")
    frame_periods = np.diff(vstarts)
    i = _first_other(frame_periods)
    if i is not None:
        raise DecodeError(f"{_where(starts, vstarts[i])}: {frame_periods[i]} clocks to the next "
                          f"vsync pulse, not {frame_periods[0]} as from cycle {vstarts[0]}")
    if frame_periods[0] % h_total:
        raise DecodeError(f"{_where(starts, vstarts[0])}: {frame_periods[0]} clocks to the next "
                          f"vsync pulse, not a whole number of {h_total}-clock lines")
    i = _first_other(vlengths)
    if i is not None:
        raise DecodeError(f"{_where(starts, vpulses[i])}: vsync pulse {vlengths[i]} clocks "
                          f"long, not {vlengths[0]} as at cycle {vpulses[0]}")
    return vsync_high, vstarts, frame_periods[0], vlengths[0]


def _frame_lines(rises, vstarts, starts, h_total):
    """The first frame's clocks from its vsync pulse's start to its first active line, and its
    active lines, the same in every frame, one line apart (:func:`recover_timing`); the
    active lines start at ``rises``, the frames at ``vstarts``."""
    lead = height = None
    for start, stop in zip(vstarts[:-1], vstarts[1:]):
        lines = rises[(rises >= start) & (rises < stop)]
        if not lines.size:
            raise DecodeError(f"{_where(starts, start)}: no active line before the next vsync "
                              f"pulse")
        gaps = np.diff(lines)
        i = _first_other(np.concatenate([[h_total], gaps]))
        if i is not None:
            raise DecodeError(f"{_where(starts, lines[i])}: {gaps[i - 1]} clocks after the "
                              f"active line before it, not one line of {h_total}")
        if height is None:
            lead, height = lines[0] - start, lines.size
        if lines.size != height:
            raise DecodeError(f"{_where(starts, start)}: {lines.size} active lines to the next "
                              f"vsync pulse, not {height} as from cycle {vstarts[0]}")
        if lines[0] - start != lead:
            raise DecodeError(f"{_where(starts, lines[0])}: the frame's first active line "
                              f"starts {lines[0] - start} clocks after its vsync pulse, not "
                              f"{lead} as after the one at cycle {vstarts[0]}")
    return lead, height


def frames(decoded, timing):
    """The complete frames of a decoded stream, in order.

    A frame starts with an active line that follows a blank one; it is complete when all its
    ``timing.height`` lines are in the stream. The first frame of a stream that begins in an
    active line, or right at a frame's first active pixel, is not complete.

    Parameters
    ----------
    decoded : Decoded
    timing : VideoTiming
        The stream's timing, as :func:`recover_timing` finds it.

    Returns
    -------
    list of (height, width, 3) uint8 arrays
        Red, green and blue.

    Raises
    ------
    DecodeError
        If a pixel of a frame is not active.
    """
    de = decoded.de
    rises, _ = _edges(de)
    rises = rises[rises >= timing.h_total]
    heads = rises[~de[rises - timing.h_total]]
    last = heads + (timing.height - 1) * timing.h_total + timing.width
    heads = heads[last <= de.size]
    rows, cols = np.arange(timing.height), np.arange(timing.width)
    index = heads[:, None, None] + rows[None, :, None] * timing.h_total + cols[None, None, :]
    blank = np.argwhere(~de[index])
    if blank.size:
        f, row, col = blank[0]
        raise DecodeError(f"the frame from cycle {heads[f]}: row {row}, column {col} (cycle "
                          f"{index[f, row, col]}) is not an active pixel")
    return list(decoded.rgb[index])

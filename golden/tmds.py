"""The TMDS encoding of DVI 1.0 (section 3.2.2, figure 3-5): bytes and control bits to the
10-bit symbols of the three lanes, one symbol per lane per pixel clock.

Lane 0 carries blue, lane 1 green and lane 2 red (:data:`LANE_CHANNELS`). In blanking, lane 0's
control bits are (C0, C1) = (HSYNC, VSYNC), at the pins' levels; lanes 1 and 2 send (0, 0). Bit 0
of a symbol is the first bit on the wire.

Where DE is high a lane encodes its byte D = D[0..7] in two steps. N1(x) and N0(x) are the
numbers of ones and zeros among the bits of x.

1. Transition minimisation, to a 9-bit word q_m. If N1(D) > 4, or N1(D) = 4 and D[0] = 0, the
   bits are chained by XNOR: q_m[0] = D[0], q_m[i] = NOT (q_m[i-1] XOR D[i]) for i = 1 .. 7, and
   q_m[8] = 0. Otherwise by XOR: q_m[i] = q_m[i-1] XOR D[i], and q_m[8] = 1.
2. DC balance, against the encoder's count cnt. With d = N1(q_m[0..7]) - N0(q_m[0..7]):

   - if cnt = 0 or d = 0: q_out[9] = NOT q_m[8], q_out[8] = q_m[8], q_out[0..7] = q_m[0..7]
     when q_m[8] = 1 and NOT q_m[0..7] when q_m[8] = 0; cnt <- cnt + d when q_m[8] = 1 and
     cnt - d when q_m[8] = 0;
   - else if cnt > 0 and d > 0, or cnt < 0 and d < 0: q_out[9] = 1, q_out[8] = q_m[8],
     q_out[0..7] = NOT q_m[0..7]; cnt <- cnt + 2·q_m[8] - d;
   - else: q_out[9] = 0, q_out[8] = q_m[8], q_out[0..7] = q_m[0..7];
     cnt <- cnt + d - 2·(NOT q_m[8]).

   In every case cnt grows by the disparity of the symbol sent, its ones minus its zeros: cnt is
   the running disparity of the lane since its last blanking. It stays even and within
   [-8, 8], so that a lane's symbols are DC balanced.

Where DE is low a lane sends the control symbol of its (C1, C0), :data:`CONTROL_SYMBOLS`, and
its count is reset to 0.

The model follows the two steps for every byte in every count they reach from 0, once, into a
table over (count, byte); a stream is then one table look-up per symbol.
"""

import numpy as np


__all__ = ["DATA_BITS", "SYMBOL_BITS", "LANES", "LANE_CHANNELS", "CONTROL_SYMBOLS",
           "COUNTS", "encode_lane", "encode"]


#: Bits of a lane's byte and of its symbol.
DATA_BITS = 8
SYMBOL_BITS = 10
#: Lanes of a DVI link.
LANES = 3
#: Lane k carries channel ``LANE_CHANNELS[k]`` of an (R, G, B) pixel: blue, green, red.
LANE_CHANNELS = (2, 1, 0)
#: The control symbols, indexed by (C1 << 1) | C0 (in the specification's order, q_out[9]
#: first: 1101010100, 0010101011, 0101010100, 1010101011).
CONTROL_SYMBOLS = (0b1101010100, 0b0010101011, 0b0101010100, 0b1010101011)

_BYTES = 1 << DATA_BITS
_MASK = _BYTES - 1


def _minimise(byte):
    """Step 1: q_m, its bit 8 set for the XOR chain."""
    ones = bin(byte).count("1")
    xnor = ones > DATA_BITS // 2 or (ones == DATA_BITS // 2 and not byte & 1)
    q_m = byte & 1
    for i in range(1, DATA_BITS):
        bit = ((q_m >> (i - 1)) ^ (byte >> i)) & 1
        q_m |= (bit ^ xnor) << i
    return q_m | (not xnor) << DATA_BITS


def _balance(q_m, cnt):
    """Step 2: (symbol, next count) for q_m at count ``cnt``."""
    q8 = q_m >> DATA_BITS
    d = 2 * bin(q_m & _MASK).count("1") - DATA_BITS
    if cnt == 0 or d == 0:
        invert = not q8
        cnt += d if q8 else -d
    elif (cnt > 0) == (d > 0):
        invert = True
        cnt += 2 * q8 - d
    else:
        invert = False
        cnt += d - 2 * (not q8)
    low = (q_m & _MASK) ^ (_MASK if invert else 0)
    return low | q8 << DATA_BITS | invert << (DATA_BITS + 1), cnt


def _tables():
    """The counts reachable from 0, 0 first, and the tables over (count, byte): at
    ``i·256 + byte`` for the i-th count, the symbol and the next count's ``i·256``."""
    q_ms = [_minimise(byte) for byte in range(_BYTES)]
    counts, steps = [0], {}
    for cnt in counts:
        for byte, q_m in enumerate(q_ms):
            steps[cnt, byte] = symbol, after = _balance(q_m, cnt)
            if after not in counts:
                counts.append(after)
    index = {cnt: i << DATA_BITS for i, cnt in enumerate(counts)}
    symbols = [steps[cnt, byte][0] for cnt in counts for byte in range(_BYTES)]
    nexts = [index[steps[cnt, byte][1]] for cnt in counts for byte in range(_BYTES)]
    return tuple(counts), symbols, nexts


_REACHED, _SYMBOLS, _NEXTS = _tables()
#: The counts an encoder reaches, in increasing order.
COUNTS = tuple(sorted(_REACHED))


def _bits(name, values, n):
    """``values`` as a length-``n`` array of 0 and 1; ValueError naming a bad value."""
    values = np.asarray(values)
    if values.shape != (n,):
        raise ValueError(f"TMDS {name} must have the data's shape ({n},), "
                         f"not {values.shape!r}")
    bad = values[(values != 0) & (values != 1)]
    if bad.size:
        raise ValueError(f"TMDS {name} must be 0 or 1, not {bad[0].item()!r}")
    return values.astype(np.int64)


def encode_lane(data, de, c0, c1):
    """The symbols of one lane, its count 0 at the start.

    Parameters
    ----------
    data : array-like of int, shape (N,)
        Bytes, 0 .. 255; ignored where ``de`` is 0.
    de, c0, c1 : array-like of 0 or 1 (or bool), shape (N,)
        Data enable, and the control bits sent where it is 0.

    Returns
    -------
    numpy.ndarray of uint16, shape (N,)

    Raises
    ------
    ValueError
        If ``data`` is not one-dimensional or holds a value outside 0 .. 255, or if ``de``,
        ``c0`` or ``c1`` differs from it in shape or holds a value other than 0 and 1.
    """
    data = np.asarray(data)
    if data.ndim != 1:
        raise ValueError(f"TMDS data must be one-dimensional, not of shape {data.shape!r}")
    bad = data[(data < 0) | (data > _MASK)]
    if bad.size:
        raise ValueError(f"TMDS data must be bytes, 0 to {_MASK}, not {bad[0].item()!r}")
    n = len(data)
    de = _bits("de", de, n)
    control = np.array(CONTROL_SYMBOLS)[_bits("c1", c1, n) << 1 | _bits("c0", c0, n)]
    # ``at`` is the count's row in the tables: 0 for count 0.
    symbols, at = [], 0
    for byte, active, ctl in zip(data.astype(np.int64).tolist(), de.tolist(), control.tolist()):
        if active:
            key = at + byte
            symbols.append(_SYMBOLS[key])
            at = _NEXTS[key]
        else:
            symbols.append(ctl)
            at = 0
    return np.array(symbols, dtype=np.uint16)


def encode(rgb, de, hsync, vsync):
    """The symbols of a DVI link's three lanes.

    Parameters
    ----------
    rgb : array-like of uint8, shape (N, 3)
        Pixels, R, G, B.
    de, hsync, vsync : array-like of 0 or 1 (or bool), shape (N,)
        Data enable and the sync pins' levels.

    Returns
    -------
    numpy.ndarray of uint16, shape (N, 3)
        Column k is lane k (:data:`LANE_CHANNELS`).

    Raises
    ------
    ValueError
        If ``rgb`` is not of shape (N, 3), or as :func:`encode_lane`.
    """
    rgb = np.asarray(rgb)
    if rgb.ndim != 2 or rgb.shape[1] != LANES:
        raise ValueError(f"TMDS rgb must be of shape (N, {LANES}), not {rgb.shape!r}")
    zeros = np.zeros(len(rgb), dtype=np.int64)
    controls = [(hsync, vsync)] + [(zeros, zeros)] * (LANES - 1)
    return np.stack([encode_lane(rgb[:, channel], de, c0, c1)
                     for channel, (c0, c1) in zip(LANE_CHANNELS, controls)], axis=1)

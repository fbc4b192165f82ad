"""Logarithms and powers of two in fixed point, by table, as the colour stage computes them:
every logarithm has ``LOG_FRAC`` fraction bits.

L(x) = e·2**LOG_FRAC + LOG_TABLE[k], e = floor(log2 x) and k the ``LOG_MANTISSA_BITS`` bits
after x's leading one; L(0) = 0. It is within 1/32 of log2 x. Back the other way,
:func:`exp2_scale` multiplies by 2**(l/2**LOG_FRAC): ``EXP2_TABLE`` for l's fraction, a shift
for its integer part.
"""

import math

import numpy as np


__all__ = ["LOG_FRAC", "LOG_MANTISSA_BITS", "LOG_TABLE", "EXP2_BITS", "EXP2_TABLE",
           "log2_fixed", "exp2_scale"]


LOG_FRAC = 5
#: The bits after a logarithm's leading one that its fraction's table reads.
LOG_MANTISSA_BITS = 6
#: log2(1 + m) for the middle of each of those bins, LOG_FRAC bits, at most 2**LOG_FRAC - 1.
LOG_TABLE = tuple(min((1 << LOG_FRAC) - 1,
                      round((1 << LOG_FRAC) * math.log2(1 + (k + 0.5) / (1 << LOG_MANTISSA_BITS))))
                  for k in range(1 << LOG_MANTISSA_BITS))
#: 2**(f/2**LOG_FRAC) for each fraction f of a logarithm, EXP2_BITS fraction bits.
EXP2_BITS = 8
EXP2_TABLE = tuple(round(2.0 ** (f / (1 << LOG_FRAC) + EXP2_BITS)) for f in range(1 << LOG_FRAC))


def log2_fixed(x):
    """L(x), element-wise on non-negative int64 below 2**53."""
    x = np.asarray(x, dtype=np.int64)
    e = np.frexp(np.maximum(x, 1).astype(np.float64))[1].astype(np.int64) - 1
    shift = e - LOG_MANTISSA_BITS
    mantissa = np.where(shift >= 0, x >> np.maximum(shift, 0), x << np.maximum(-shift, 0)) & \
        ((1 << LOG_MANTISSA_BITS) - 1)
    return np.where(x > 0, (e << LOG_FRAC) + np.asarray(LOG_TABLE)[mantissa], 0)


def exp2_scale(value, log):
    """value·2**(log/2**LOG_FRAC) by the table, element-wise on int64: (value·
    EXP2_TABLE[log mod 2**LOG_FRAC]) shifted left by (log >> LOG_FRAC) - EXP2_BITS, or right,
    an arithmetic shift that floors, where that is negative. A left shift wraps modulo 2**64,
    which keeps every low bit that the colour stage reads."""
    value, log = np.asarray(value, dtype=np.int64), np.asarray(log, dtype=np.int64)
    product = value * np.asarray(EXP2_TABLE, dtype=np.int64)[log & ((1 << LOG_FRAC) - 1)]
    shift = (log >> LOG_FRAC) - EXP2_BITS
    return np.where(shift >= 0, product << np.clip(shift, 0, 63),
                    product >> np.clip(-shift, 0, 63))

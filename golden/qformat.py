"""Fixed-point Q formats, named the way Amaranth RFC 41 names them.

``SQ(i, f)`` is a signed number with ``i`` integer bits (the sign included) and ``f`` fraction
bits; ``UQ(i, f)`` is unsigned. A value ``x`` is held as the integer ``round(x * 2**f)``. Only
the host quantizes floats; inside the pipeline every step is an integer operation.
"""

from dataclasses import dataclass

import numpy as np


__all__ = ["QFormat", "SQ", "UQ", "to_unsigned", "from_unsigned"]


@dataclass(frozen=True)
class QFormat:
    """A two's-complement (or unsigned) fixed-point format.

    Parameters
    ----------
    signed : bool
    int_bits : int
        Integer bits, the sign bit included when ``signed``.
    frac_bits : int
        Fraction bits.
    """
    signed: bool
    int_bits: int
    frac_bits: int

    def __post_init__(self):
        if self.int_bits + self.frac_bits < 1:
            raise ValueError(f"a Q format needs at least one bit, not {self.int_bits}.{self.frac_bits}")

    def __str__(self):
        return f"{'SQ' if self.signed else 'UQ'}({self.int_bits}.{self.frac_bits})"

    @property
    def width(self):
        return self.int_bits + self.frac_bits

    @property
    def min_int(self):
        return -(1 << (self.width - 1)) if self.signed else 0

    @property
    def max_int(self):
        return (1 << (self.width - (1 if self.signed else 0))) - 1

    @property
    def min_value(self):
        return self.min_int / (1 << self.frac_bits)

    @property
    def max_value(self):
        return self.max_int / (1 << self.frac_bits)

    @property
    def lsb(self):
        return 2.0 ** -self.frac_bits

    def quantize(self, value):
        """Round half up, ``floor(x * 2**f + 1/2)``, as the host loads a frame register.

        Raises
        ------
        OverflowError
            If the rounded value does not fit the format.
        """
        scaled = np.floor(np.asarray(value, dtype=np.float64) * (1 << self.frac_bits) + 0.5)
        if np.any(scaled < self.min_int) or np.any(scaled > self.max_int):
            raise OverflowError(f"{value!r} does not fit {self} "
                                f"[{self.min_value!r}, {self.max_value!r}]")
        if scaled.ndim == 0:
            return int(scaled)
        return scaled.astype(np.int64)

    def to_float(self, raw):
        return np.asarray(raw, dtype=np.float64) / (1 << self.frac_bits)

    def to_unsigned(self, raw):
        """The ``width``-bit pattern of ``raw``, as a register or a port carries it."""
        return to_unsigned(raw, self.width)

    def from_unsigned(self, bits):
        """Inverse of :meth:`to_unsigned`; works on integers and NumPy arrays."""
        return from_unsigned(bits, self.width, self.signed)


def to_unsigned(raw, width):
    """The ``width``-bit two's complement pattern of the integer ``raw``."""
    return int(raw) & ((1 << width) - 1)


def from_unsigned(bits, width, signed=True):
    """The integer whose ``width``-bit pattern is ``bits`` (an integer or an int64 array;
    ``width`` <= 63 for arrays)."""
    bits = np.asarray(bits, dtype=np.int64) if not isinstance(bits, int) else bits
    bits = bits & ((1 << width) - 1)
    if signed:
        bits = bits - ((bits >> (width - 1)) & 1) * (1 << width)
    return bits


def SQ(int_bits, frac_bits):
    return QFormat(True, int_bits, frac_bits)


def UQ(int_bits, frac_bits):
    return QFormat(False, int_bits, frac_bits)

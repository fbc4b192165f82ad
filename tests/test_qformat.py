import numpy as np
import pytest

from golden.qformat import SQ, UQ


def test_widths_and_limits():
    q = SQ(4, 3)
    assert (q.width, q.min_int, q.max_int) == (7, -64, 63)
    assert (q.min_value, q.max_value, q.lsb) == (-8.0, 7.875, 0.125)
    u = UQ(4, 3)
    assert (u.width, u.min_int, u.max_int) == (7, 0, 127)
    assert str(q) == "SQ(4.3)" and str(u) == "UQ(4.3)"


@pytest.mark.parametrize("value, raw", [
    (0.0625, 1),     # exactly half an LSB (1/8) rounds up
    (-0.0625, 0),    # half up, not half away from zero
    (0.1875, 2),     # 1.5 LSB
    (-0.1875, -1),   # -1.5 LSB
    (0.06, 0),       # just under half
    (-7.95, -64),
    (7.875, 63),
])
def test_quantize_rounds_half_up(value, raw):
    assert SQ(4, 3).quantize(value) == raw


def test_quantize_refuses_overflow():
    with pytest.raises(OverflowError, match=r"^7\.95 does not fit SQ\(4\.3\) \[-8\.0, 7\.875\]$"):
        SQ(4, 3).quantize(7.95)
    with pytest.raises(OverflowError):
        UQ(4, 3).quantize(-0.1)


def test_bit_patterns_round_trip():
    q = SQ(4, 3)
    assert q.to_unsigned(-1) == 0x7F
    assert q.from_unsigned(0x7F) == -1
    assert q.from_unsigned(0x40) == -64
    assert q.from_unsigned(0x3F) == 63
    raw = np.arange(-64, 64)
    assert np.array_equal(q.from_unsigned(raw & 0x7F), raw)

import pytest

from golden.formats import Formats


def test_default_intermediates_fit_int64():
    formats = Formats()
    assert max(formats.intermediate_widths().values()) <= 63
    # Products of the widths given by the formats, checked by hand for the defaults.
    assert formats.intermediate_widths()["A·V_v (sum of 3 products)"] == \
        formats.coef.width + formats.view.width + 2


def test_refuses_intermediate_over_63_bits():
    with pytest.raises(ValueError, match=r"^intermediate A·V_v \(sum of 3 products\) needs 64 "
                                         r"bits, more than the 63"):
        Formats(coef_frac=24, view_frac=32)


def test_refuses_left_shift():
    with pytest.raises(ValueError, match=r"^vg_shift is -1: a truncation cannot shift left"):
        Formats(coef_frac=10, view_frac=10, vg_frac=21)


def test_refuses_negative_fraction():
    with pytest.raises(ValueError, match=r"^pos_frac must be a non-negative integer, not -1$"):
        Formats(pos_frac=-1)

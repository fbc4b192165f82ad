import pytest

from golden.formats import Formats


def test_default_intermediates_fit_int64():
    # By hand, from the default formats of docs/ARCHITECTURE.md: A and n SQ(2.22), 24 bits; V_v
    # SQ(4.27), 31; V_g SQ(4.22), 26; F SQ(19.18), 37; lambda UQ(20.17), 37; u SQ(2.30), 32;
    # s SQ(5.26), 31; k UQ(0.32), 32; |V_g|^2 UQ(6.24), 30; and P, |P| < 2**17 + 2**20·8 m
    # < 2**24 m, 24 integer bits and a sign, SQ(25.18), 43. A product of an a-bit and a b-bit
    # number takes a + b bits, a sum of three products 2 more.
    assert Formats().intermediate_widths() == {
        "A·V_v (sum of 3 products)": 57,        # 24 + 31 + 2
        "n·V_g (sum of 3 products)": 52,        # 24 + 26 + 2
        "|F|·2**div_shift": 58,                 # 37 + 21
        "lambda·V_g": 63,                       # 37 + 26: the widest, all that int64 holds
        "r_h + lambda·V_g": 43,                 # P's width: the sum is P
        "u·V_g (sum of 3 products)": 60,        # 32 + 26 + 2
        "s^2": 62,                              # 31 + 31
        "k·|V_g|^2": 62,                        # 32 + 30
        "|F|·2**sphere_div_shift": 62,          # 37 + 25
    }


def test_default_shifts():
    # Each truncation drops the fraction bits its product has beyond its result's, by hand
    # from the default fraction sizes (coef 22, view 27, vg 22, g 22, pos 18, lam 17, u 30,
    # s 26, k 32, v2 24); docs/ARCHITECTURE.md quotes each one.
    f = Formats()
    assert f.vg_shift == 27                     # A·V_v: 22 + 27 - 22
    assert f.g_shift == 22                      # n·V_g: 22 + 22 - 22
    assert f.div_shift == 21                    # |F|·2**s / |G| has 18 + s - 22 = 17 bits
    assert f.p_shift == 21                      # lambda·V_g: 17 + 22 - 18
    assert f.s_shift == 26                      # w·V_g: 30 + 22 - 26
    assert f.v2_shift == 20                     # V_g·V_g: 22 + 22 - 24
    assert f.kv2_shift == 4                     # k·|V_g|^2: 32 + 24 - 2·26
    assert f.sphere_div_shift == 25             # F·2**s / G has 18 + s - 26 = 17 bits
    # s's error is 1 + 8·sqrt(3)·2**(26 - 30 - 1) = 1.433 LSB; 2**e_shift >= 2·1.433 = 2.87.
    assert f.e_shift == 2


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

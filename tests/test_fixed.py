"""Hand-worked vectors for every rounding, overflow and selection rule of the fixed model."""

import re

import numpy as np
import pytest

from golden.fixed import divide, dot_normal, intersect, nearest, rotate, view_vectors
from golden.fixed import FrameRegisters, frame_registers
from golden.formats import Formats
from golden.scene import SceneError
from tests.conftest import small_scene


F = Formats()


def test_view_vector_steps():
    regs = FrameRegisters(a=(0,) * 9, eye=(0, 0, 0), view=(100, 50, -30, 7),
                          normals=(), offsets=())
    vv = view_vectors(regs, [0, 2], [0, 1, 3])
    assert vv[0, 0].tolist() == [100, 50, -30]
    assert vv[1, 2].tolist() == [100, 50 - 2 * 7, -30 + 3 * 7]


def test_rotate_truncates_towards_minus_infinity():
    one = 1 << F.coef_frac
    s = F.vg_shift
    # The identity: V_g = floor(V_v·one / 2**vg_shift).
    a = (one, 0, 0, 0, one, 0, 0, 0, one)
    vv = np.array([5 << F.view_frac, -1, (1 << s) * 3 - 1])
    out = rotate(F, a, vv)
    # one·v >> (coef_frac + view_frac - vg_frac) = floor(v·2**(vg_frac - view_frac))
    expected = [(5 << F.view_frac) * one >> F.vg_shift, -1 * one >> F.vg_shift,
                ((1 << s) * 3 - 1) * one >> F.vg_shift]
    assert out.tolist() == expected
    assert expected[1] == -1                     # -1 of the finer grid floors to -1, not 0
    # A half-turn about Y: (x, y, z) -> (-x, y, -z), exact.
    a = (-one, 0, 0, 0, one, 0, 0, 0, -one)
    v = 1 << F.view_frac
    out = rotate(F, a, np.array([v, 2 * v, 3 * v]))
    unit = 1 << F.vg_frac
    assert out.tolist() == [-unit, 2 * unit, -3 * unit]


def test_dot_normal():
    one = 1 << F.coef_frac
    vg = np.array([[3, -5, 7], [0, -1, 0]])
    # n = (0, 1, 0) with the default formats (G has as many fraction bits as V_g): G = V_y.
    assert F.g_frac == F.vg_frac
    assert dot_normal(F, (0, one, 0), vg).tolist() == [-5, -1]
    # n = (0.5, 0, 0.5): G = (3 + 7)/2 and (0 + 0)/2, and -1/2 LSB floors to -1.
    half = one // 2
    assert dot_normal(F, (half, 0, half), np.array([[3, 0, 7], [0, 0, -1]])).tolist() == [5, -1]


def _lam(f_metres_raw, g_raw):
    q, hit = divide(F, np.array([f_metres_raw]), np.array([g_raw]))
    return int(q[0]), bool(hit[0])


def test_divide_exact_quotient():
    # F = -300 m, G = -0.25: lambda = 1200 exactly.
    f = -300 << F.pos_frac
    g = -(1 << F.g_frac) // 4
    assert _lam(f, g) == (1200 << F.lam_frac, True)
    # Truncation: 1/3 with lam_frac fraction bits is floor(2**lam_frac / 3).
    assert _lam(1 << F.pos_frac, 3 << F.g_frac) == ((1 << F.lam_frac) // 3, True)
    # Both positive also means lambda > 0: F = 7 LSB, G = 1.0, lambda = 7 LSB.
    assert _lam(7, 1 << F.g_frac) == (7, True)


@pytest.mark.parametrize("f, g", [(5, 0), (-5, 0), (0, 0), (0, 7), (0, -7), (5, -7), (-5, 7)])
def test_divide_no_hit(f, g):
    assert _lam(f, g) == (0, False)


def test_divide_overflow_boundary():
    limit = 1 << F.lam.width
    # G = 2**div_shift LSB makes the quotient F itself: the largest that fits is a hit...
    g = 1 << F.div_shift
    assert _lam(limit - 1, g) == (limit - 1, True)
    assert _lam(-(limit - 1), -g) == (limit - 1, True)
    # ...and one more is out of range: no hit, never a wrap.
    assert _lam(limit, g) == (0, False)
    assert _lam(-limit, -g) == (0, False)


def test_divide_zero_quotient_is_no_hit():
    # lambda > 0 but below one LSB: quantized lambda = 0, which is not > 0.
    assert _lam(1, (1 << F.g_frac) * 15) == (0, False)


def test_nearest_takes_smallest_hit_lowest_index_on_tie():
    lams = np.array([[5, 9, 0, 4, 0], [7, 3, 6, 4, 0]])
    hits = np.array([[True, True, False, True, False], [True, True, True, True, False]])
    lam, hit, index = nearest(lams, hits)
    assert lam.tolist() == [5, 3, 6, 4, 0]
    assert hit.tolist() == [True, True, True, True, False]
    assert index.tolist() == [0, 1, 1, 0, 0]


def test_intersect_truncates():
    eye = (10, -20, 30)
    vg = np.array([[1 << F.vg_frac, -1, 3]])
    lam = np.array([1 << F.lam_frac])
    p = intersect(F, eye, lam, vg)
    # lambda = 1: P = r_h + V_g at pos_frac, each floored.
    assert p.tolist() == [[10 + (1 << F.pos_frac), -20 - 1, 30 + (3 >> (F.vg_frac - F.pos_frac))]]


def test_refuses_a_pitch_too_fine_for_the_view_format():
    scene = small_scene()
    fine = scene.__class__(**{**scene.__dict__, "pixel_pitch_m": 1e-9})
    finest = 64 * F.view.lsb * 4
    with pytest.raises(SceneError, match=re.escape(
            f"screen.pixel_pitch_m = 1e-09: the view-vector format {F.view} rounds it by up to "
            f"{F.view.lsb / 2:.3g} m, which across 64 pixels must stay below 1/16 of a pixel; "
            f"the pitch must be at least {finest:.3g} m")):
        frame_registers(fine, F)
    frame_registers(scene.__class__(**{**scene.__dict__, "pixel_pitch_m": finest}), F)

"""Hand-worked vectors for every rounding, overflow and selection rule of the fixed model."""

import math
import re

import numpy as np
import pytest

from golden.fixed import divide, dot_normal, intersect, rotate, view_vectors
from golden.fixed import FrameRegisters, frame_registers, trace_fixed_raw
from golden.formats import Formats
from golden.nearest import nearest, nearest_hit
from golden.scene import SceneError
from hdl.nearest import NearestHit
from tests.conftest import small_scene
from tests.rtl import run_pipeline


F = Formats()


def test_view_vector_steps():
    regs = FrameRegisters(a=(0,) * 9, eye=(0, 0, 0), view=(100, 50, -30, 7), kinds=(),
                          normals=(), offsets=(), ks=(), d0s=(), lam_min=1)
    vv = view_vectors(regs, [0, 2], [0, 1, 3])
    assert vv[0, 0].tolist() == [100, 50, -30]
    assert vv[1, 2].tolist() == [100, 50 - 2 * 7, -30 + 3 * 7]


def test_rotate_truncates_towards_minus_infinity():
    # By hand for the default formats: A is SQ(2.22), so 1.0 is 2**22 = 4194304; V_v SQ(4.27),
    # 5.0 m is 5·2**27 = 671088640; V_g = floor(A·V_v / 2**27) has 22 fraction bits. With the
    # identity, V_g = floor(v·2**22 / 2**27) = floor(v / 32), floored towards minus infinity.
    assert (F.coef_frac, F.view_frac, F.vg_frac) == (22, 27, 22)
    one = 4194304
    a = (one, 0, 0, 0, one, 0, 0, 0, one)
    vv = np.array([[671088640, -1, 402653183],           # 5.0 m, -1 LSB, 3.0 m - 1 LSB
                   [31, -32, -33]])
    assert rotate(F, a, vv).tolist() == [
        [20971520,      # 671088640 / 32 = 5·2**22: 5.0 m, exact
         -1,            # floor(-1/32) = -1, not 0
         12582911],     # floor(402653183 / 32) = floor(12582911.97): 3.0 m - 1 LSB
        [0,             # floor(31/32)
         -1,            # -32/32, exact
         -2]]           # floor(-33/32) = floor(-1.03)
    # A half-turn about Y: (x, y, z) -> (-x, y, -z). 1, 2 and 3 m are exact: 2**27·k / 32 =
    # 4194304·k. One LSB of V_v is 1/32 of V_g's: -1/32 floors to -1, +1/32 to 0.
    a = (-one, 0, 0, 0, one, 0, 0, 0, -one)
    vv = np.array([[134217728, 268435456, 402653184], [1, 1, 1]])
    assert rotate(F, a, vv).tolist() == [[-4194304, 8388608, -12582912], [-1, 0, -1]]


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
    q, meets, overflow = divide(F, np.array([f_metres_raw]), np.array([g_raw]))
    return int(q[0]), bool(meets[0]), bool(overflow[0])


def test_divide_exact_quotient():
    # F = -300 m, G = -0.25: lambda = 1200 exactly.
    f = -300 << F.pos_frac
    g = -(1 << F.g_frac) // 4
    assert _lam(f, g) == (1200 << F.lam_frac, True, False)
    # Truncation: 1/3 with lam_frac fraction bits is floor(2**lam_frac / 3).
    assert _lam(1 << F.pos_frac, 3 << F.g_frac) == ((1 << F.lam_frac) // 3, True, False)
    # Both positive also means lambda > 0: F = 7 LSB of a position, G = 1.0: lambda = 7·2**-18
    # m, which is 3.5 LSB of lambda's 17 fraction bits, truncated to 3.
    assert (F.pos_frac, F.lam_frac) == (18, 17)
    assert _lam(7, 1 << F.g_frac) == (3, True, False)


@pytest.mark.parametrize("f, g", [(5, 0), (-5, 0), (0, 0), (0, 7), (0, -7), (5, -7), (-5, 7)])
def test_divide_does_not_meet(f, g):
    assert _lam(f, g) == (0, False, False)


def test_divide_overflow_boundary():
    limit = 1 << F.lam.width
    # G = 2**div_shift LSB makes the quotient F itself: the largest that fits meets...
    g = 1 << F.div_shift
    assert _lam(limit - 1, g) == (limit - 1, True, False)
    assert _lam(-(limit - 1), -g) == (limit - 1, True, False)
    # ...and one more overflows: it still meets, q is 0, never a wrap.
    assert _lam(limit, g) == (0, True, True)
    assert _lam(-limit, -g) == (0, True, True)
    # Opposite signs never overflow: they do not meet.
    assert _lam(limit, -g) == (0, False, False)


def test_divide_zero_quotient_meets():
    # lambda > 0 but below one LSB: F = 2**-18 m, G = 15, lambda = 2**-18/15 m, 1/30 of an LSB
    # of lambda; the quotient floors to 0. It meets (lambda_min >= 1 rejects it later).
    assert (F.pos_frac, F.lam_frac) == (18, 17)
    assert _lam(1, (1 << F.g_frac) * 15) == (0, True, False)


def test_nearest_takes_smallest_quotient_lowest_index_on_tie():
    big = (1 << F.lam.width) - 1
    # Columns, three units each (q, meets, overflow; q = 0 unless it meets without overflow,
    # as the divider gives it):
    #   0: 5, 9, 4, all meet                       -> 2
    #   1: 7, 3, 3, all meet                       -> 1, the lowest of the tie
    #   2: only unit 1 meets                       -> 1
    #   3: none meets                              -> 0, not met
    #   4: unit 0 overflows, unit 1 is 8           -> 1: an overflow is larger than any q
    #   5: units 0 and 1 overflow, 2 does not meet -> 0, the lowest of the tie
    #   6: unit 0 meets with q = 0, unit 1 is 1   -> 0: a zero quotient is the nearest
    #   7: only unit 1 meets, and overflows        -> 1, met
    #   8: unit 0 is the largest q, unit 2 overflows -> 0
    qs = np.array([[5, 7, 0, 0, 0, 0, 0, 0, big],
                   [9, 3, 6, 0, 8, 0, 1, 0, 0],
                   [4, 3, 0, 0, 0, 0, 0, 0, 0]])
    meets = np.array([[1, 1, 0, 0, 1, 1, 1, 0, 1],
                      [1, 1, 1, 0, 1, 1, 1, 1, 0],
                      [1, 1, 0, 0, 0, 0, 0, 0, 1]], dtype=bool)
    overflows = np.array([[0, 0, 0, 0, 1, 1, 0, 0, 0],
                          [0, 0, 0, 0, 0, 1, 0, 1, 0],
                          [0, 0, 0, 0, 0, 0, 0, 0, 1]], dtype=bool)
    index, met = nearest(qs, meets, overflows)
    assert index.tolist() == [2, 1, 1, 0, 1, 0, 0, 1, 0]
    assert met.tolist() == [True, True, True, False, True, True, True, True, True]



# The units' answers of K = 2 surfaces and O = 1 object, (q, meets, overflow, certain, face)
# per unit, as the units give them (q is 0 unless the unit meets without overflow), with
# q_min = 5, and the answer that NearestHit gives, worked by hand.
Q_MIN = 5
MISS = (0, False, False, True, 0)
NEAREST_CASES = {
    # The smallest q is surface 1's, exactly q_min: a hit.
    "nearest_at_q_min": ([(10, 1, 0, 1, 0), (5, 1, 0, 1, 0), MISS],
                         dict(hit=1, oor=0, best_q=5, index=1, object=0, best_face=0)),
    # Surface 0 and the object tie: the object stands first and wins, with its face.
    "object_wins_a_tie": ([(7, 1, 0, 1, 0), MISS, (7, 1, 0, 1, 3)],
                          dict(hit=1, oor=0, best_q=7, index=0, object=1, best_face=3)),
    # Two surfaces tie: the lower index wins.
    "lower_surface_wins_a_tie": ([(6, 1, 0, 1, 0), (6, 1, 0, 1, 0), MISS],
                                 dict(hit=1, oor=0, best_q=6, index=0, object=0, best_face=0)),
    # Nearer than q_min: out of range, q driven to 0, the surface still named.
    "below_q_min": ([(4, 1, 0, 1, 0), MISS, MISS],
                    dict(hit=0, oor=1, best_q=0, index=0, object=0, best_face=0)),
    # Only an overflow: it meets, and is out of range.
    "only_an_overflow": ([MISS, (0, 1, 1, 1, 0), MISS],
                         dict(hit=0, oor=1, best_q=0, index=1, object=0, best_face=0)),
    # An overflow is farther than every quotient: surface 0 is the nearest.
    "overflow_is_farthest": ([(30, 1, 0, 1, 0), MISS, (0, 1, 1, 1, 1)],
                             dict(hit=1, oor=0, best_q=30, index=0, object=0, best_face=0)),
    # The nearest is uncertain: out of range, though a farther surface is certain.
    "uncertain_nearest": ([(20, 1, 0, 1, 0), (8, 1, 0, 0, 0), MISS],
                          dict(hit=0, oor=1, best_q=0, index=1, object=0, best_face=0)),
    # The object wins the tie below q_min: out of range, named with its face.
    "object_below_q_min": ([MISS, (4, 1, 0, 1, 0), (4, 1, 0, 1, 2)],
                           dict(hit=0, oor=1, best_q=0, index=0, object=1, best_face=2)),
    # Nothing meets: sky, every field 0.
    "sky": ([MISS, MISS, MISS],
            dict(hit=0, oor=0, best_q=0, index=0, object=0, best_face=0)),
}


def golden_nearest_hit(cases):
    # (field, unit, case): each field of the answers, a unit a row, a case a column.
    q, meets, overflow, certain, face = np.array([units for units, _ in cases]).transpose(2, 1, 0)
    out = nearest_hit(q, meets.astype(bool), overflow.astype(bool), certain.astype(bool), face,
                      Q_MIN, surfaces=2)
    return [{name: int(value[t]) for name, value in out.items()} for t in range(len(cases))]


def rtl_nearest_hit(cases):
    dut = NearestHit(surfaces=2, q_bits=F.lam.width, objects=1, face_bits=2)

    def bits(flags):
        return sum(int(flag) << k for k, flag in enumerate(flags))
    inputs = []
    for units, _ in cases:
        q, meets, overflow, certain, face = zip(*units)
        inputs.append([(dut.q[k], q[k]) for k in range(3)] +
                      [(dut.face[k], face[k]) for k in range(3)] +
                      [(dut.meets, bits(meets)), (dut.overflow, bits(overflow)),
                       (dut.certain, bits(certain)), (dut.q_min, Q_MIN)])
    return run_pipeline(dut, inputs, {name: getattr(dut, name) for name in cases[0][1]},
                        dut.latency)


@pytest.mark.parametrize("implementation", [golden_nearest_hit, rtl_nearest_hit])
def test_nearest_hit_hand_worked(implementation):
    cases = [NEAREST_CASES[name] for name in sorted(NEAREST_CASES)]
    got = implementation(cases)
    assert dict(zip(sorted(NEAREST_CASES), got)) == \
        {name: NEAREST_CASES[name][1] for name in sorted(NEAREST_CASES)}


ONE = 1 << F.coef_frac
UP = (0, ONE, 0)
EAST = (ONE, 0, 0)
NORTH = (0, 0, ONE)
TINY = (1, 0, 0)                    # n = (2**-coef_frac, 0, 0): G = 1 LSB, lambda overflows
DOWN = (0, -(1 << F.u_frac), 0)     # a sphere's w = -u, straight down


def _metres(x, frac=F.pos_frac):
    return int(x * (1 << frac))


def _plane(normal, f_m):
    return ("plane", normal, _metres(f_m), 0, 0)


def _sphere(k, f_m, d0):
    return ("sphere", DOWN, _metres(f_m), k, d0)


# The one pixel traced below: identity A, V_v = (1, -0.5, 0) m, so V_g = (1, -0.5, 0) m exactly
# (V_v·2**coef_frac >> vg_shift is V_v >> (view_frac - vg_frac)). The eye is at (1, 2, 0) m.
#   UP, F = -10 m:  G = -0.5, lambda = 20 m, P = (21, -8, 0) m
#   EAST, F = 5 m:  G = 1,    lambda = 5 m,  P = (6, -0.5, 0) m
#   NORTH:          G = 0, never meets
#   UP, F = +10 m:  behind the eye (F > 0 > G), does not meet
#   TINY, F = 5 m:  G = 2**-22, lambda = 5·2**22 >= 2**lam_int: overflows
#   the sphere, k = 1/16, F = 1000 m: s = 0.5, |V_g|^2 = 1.25, disc = 1/4 - 1.25/16 = 11/64,
#     G = s + isqrt(disc) (the integer square root is the only inexact step), lambda ~ 1093 m;
#     certain with d0 = 0 (disc >= 4·s + 0 in LSBs), uncertain with d0 = 2**58.
EYE_M = (1.0, 2.0, 0.0)
K16 = 1 << (F.k_frac - 4)
SPHERE_Q = (_metres(1000) << F.sphere_div_shift) // \
    ((1 << (F.s_frac - 1)) + math.isqrt(11 << (2 * F.s_frac - 6)))
HIT_UP = dict(hit=True, oor=False, surface=0, object=0, face=0, lam=20 << F.lam_frac,
              x=_metres(21), y=_metres(-8), z=0)
HIT_EAST = dict(hit=True, oor=False, surface=1, object=0, face=0, lam=5 << F.lam_frac,
                x=_metres(6), y=_metres(-0.5), z=0)
OUT = dict(hit=False, oor=True, object=0, face=0, lam=0, x=0, y=0, z=0)
SKY = dict(hit=False, oor=False, surface=0, object=0, face=0, lam=0, x=0, y=0, z=0)

TRACE_CASES = {
    "nearest_of_two": ([_plane(UP, -10), _plane(EAST, 5)], 1, HIT_EAST),
    "at_lambda_min": ([_plane(UP, -10), _plane(EAST, 5)], 5 << F.lam_frac, HIT_EAST),
    "below_lambda_min": ([_plane(UP, -10), _plane(EAST, 5)], (5 << F.lam_frac) + 1,
                         dict(OUT, surface=1)),
    "overflow_is_farthest": ([_plane(UP, -10), _plane(TINY, 5)], 1, HIT_UP),
    "only_an_overflow": ([_plane(NORTH, 1), _plane(TINY, 5)], 1, dict(OUT, surface=1)),
    "sky": ([_plane(NORTH, 1), _plane(UP, 10)], 1, SKY),
    "certain_sphere": ([_sphere(K16, 1000, 0)], 1,
                       dict(hit=True, oor=False, surface=0, object=0, face=0, lam=SPHERE_Q,
                            x=_metres(1) + (SPHERE_Q << F.vg_frac >> F.p_shift),
                            y=_metres(2) - (SPHERE_Q << (F.vg_frac - 1) >> F.p_shift), z=0)),
    "uncertain_sphere_nearest": ([_sphere(K16, 1000, 1 << 58), _plane(EAST, 5000)], 1,
                                 dict(OUT, surface=0)),
    "uncertain_sphere_farther": ([_sphere(K16, 1000, 1 << 58), _plane(EAST, 5)], 1, HIT_EAST),
}


@pytest.mark.parametrize("name", sorted(TRACE_CASES))
def test_trace_selects_hit_out_of_range_or_sky(name):
    units, lam_min, want = TRACE_CASES[name]
    kinds, normals, offsets, ks, d0s = zip(*units)
    regs = FrameRegisters(
        a=(ONE, 0, 0, 0, ONE, 0, 0, 0, ONE), eye=tuple(_metres(e) for e in EYE_M),
        view=(1 << F.view_frac, -(1 << (F.view_frac - 1)), 0, 1 << (F.view_frac - 4)),
        kinds=kinds, normals=normals, offsets=offsets, ks=ks, d0s=d0s, lam_min=lam_min)
    raw = trace_fixed_raw(regs, F, [0], [0])
    assert {name: int(value[0, 0]) for name, value in raw.items()} == \
        {name: int(value) for name, value in want.items()}


def test_intersect_truncates():
    eye = (10, -20, 30)
    vg = np.array([[1 << F.vg_frac, -1, 3]])
    lam = np.array([1 << F.lam_frac])
    p = intersect(F, eye, lam, vg)
    # lambda = 1: P = r_h + V_g at pos_frac, each floored.
    assert p.tolist() == [[10 + (1 << F.pos_frac), -20 - 1, 30 + (3 >> (F.vg_frac - F.pos_frac))]]


def test_refuses_a_pitch_too_fine_for_the_view_format():
    scene = small_scene(width=64, height=48)
    fine = scene.__class__(**{**scene.__dict__, "pixel_pitch_m": 1e-9})
    finest = 64 * F.view.lsb * 4
    with pytest.raises(SceneError, match=re.escape(
            f"screen.pixel_pitch_m = 1e-09: the view-vector format {F.view} rounds it by up to "
            f"{F.view.lsb / 2:.3g} m, which across 64 pixels must stay below 1/16 of a pixel; "
            f"the pitch must be at least {finest:.3g} m")):
        frame_registers(fine, F)
    frame_registers(scene.__class__(**{**scene.__dict__, "pixel_pitch_m": finest}), F)

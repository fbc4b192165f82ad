"""The sphere unit against golden.fixed.sphere_unit, and golden's sphere unit by hand."""

import math
from fractions import Fraction

import numpy as np
import pytest

from golden.fixed import frame_registers, rotate, sphere_unit, view_vectors
from golden.formats import Formats
from hdl.sphere import SphereUnit
from tests.conftest import small_scene
from tests.rtl import run_pipeline


F = Formats()
OUTPUTS = ("q", "meets", "overflow", "certain")


def rtl_sphere(w, k, f, d0, vgs):
    """(q, meets, overflow, certain) per V_g, the registers held through the run."""
    dut = SphereUnit(F)
    inputs = [[(dut.vg[i], int(v[i])) for i in range(3)] for v in vgs]
    constants = [(dut.w[i], int(w[i])) for i in range(3)] + \
        [(dut.k, int(k)), (dut.f, int(f)), (dut.d0, int(d0))]
    got = run_pipeline(dut, inputs, {name: getattr(dut, name) for name in OUTPUTS},
                       dut.latency, constants)
    return [tuple(o[name] for name in OUTPUTS) for o in got]


def golden_sphere(w, k, f, d0, vgs):
    out = sphere_unit(F, w, k, f, d0, np.array(vgs, dtype=np.int64))
    return list(zip(*(x.astype(int).tolist() for x in out)))


IMPLEMENTATIONS = {"golden": golden_sphere, "rtl": rtl_sphere}


def _raw(x, frac):
    """An exact value (a Fraction, an int or a float that is exact) in a format's LSBs,
    asserting it is representable."""
    scaled = Fraction(x) * (1 << frac)
    assert scaled.denominator == 1, x
    return int(scaled)


def _down(length_m):
    """A view vector straight down, ``Formats.vg``."""
    return (0, -_raw(length_m, F.vg_frac), 0)


DOWN = (0, -(1 << F.u_frac), 0)        # w = -u for an eye straight above the sphere's top

# By hand, R = 3000 m and a = 1000 m: rho = 4000, R/rho = 3/4, k = 1 - 9/16 = 7/16 and
# F = a(2R + a)/rho = 1750 m, all exact. Straight down with |V| = L, s = L, |V|^2 = L^2,
# disc = L^2 - (7/16)·L^2 = (3L/4)^2, G = 7L/4 and lambda = 1000/L, exact wherever L, L^2 and
# 3L/4 are (the square root and the shifts then drop nothing):
#   L = 1:       lambda = 1000, disc = 9/16.
#   L = 1/2:     lambda = 2000.
#   L = 2**-22 (one LSB): |V|^2 truncates to 0, disc = s^2 = 2**-44, G = 2s = 2**-21 and
#                lambda = 1750·2**21 >= 2**lam_int: overflows.
#   up, L = 1:   s = -1, not toward the sphere; disc = 9/16 >= 4s + d0, so "certain".
#   level, (1, 0, 0): s = 0, disc = -7/16 < 0: neither.
# certain is disc >= (s << e_shift) + d0: at L = 1, disc - 4·s is 9·2**48 - 2**28 LSBs, the
# largest d0 for which it holds.
HAND_K = _raw(Fraction(7, 16), F.k_frac)
HAND_F = _raw(1750, F.pos_frac)
LAM = 1 << F.lam_frac
HAND_VECTORS = [
    (_down(1), (1000 * LAM, 1, 0, 1)),
    (_down(0.5), (2000 * LAM, 1, 0, 1)),
    ((0, -1, 0), (0, 1, 1, 1)),
    ((0, _raw(1, F.vg_frac), 0), (0, 0, 0, 1)),
    ((_raw(1, F.vg_frac), 0, 0), (0, 0, 0, 0)),
]
MARGIN = (9 << 48) - (1 << 28)


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
def test_hand_worked(impl):
    assert (F.s_frac, F.e_shift) == (26, 2)          # the LSB counts of the margin above
    sphere = IMPLEMENTATIONS[impl]
    vgs, want = zip(*HAND_VECTORS)
    assert sphere(DOWN, HAND_K, HAND_F, 0, vgs) == list(want)
    assert sphere(DOWN, HAND_K, HAND_F, MARGIN, [_down(1)]) == [(1000 * LAM, 1, 0, 1)]
    assert sphere(DOWN, HAND_K, HAND_F, MARGIN + 1, [_down(1)]) == [(1000 * LAM, 1, 0, 0)]
    # The tangent: with k = 1/2 (rho = sqrt(2)·R), V = (1/2, -1/2, 0) has s = 1/2 and
    # |V|^2 = 1/2, so disc = 1/4 - 1/4 = 0 exactly; it meets, G = s and lambda = 2F, and it is
    # uncertain (0 < 4·s).
    tangent = (_raw(0.5, F.vg_frac), -_raw(0.5, F.vg_frac), 0)
    assert sphere(DOWN, _raw(Fraction(1, 2), F.k_frac), HAND_F, 0, [tangent]) == \
        [(3500 * LAM, 1, 0, 0)]


# Eyes straight above the top of a sphere: (radius, altitude) in metres.
STRAIGHT_DOWN = [(3000.0, 1000.0), (1000.0, 50.0), (6371000.0, 300.0), (6371000.0, 12000.0),
                 (2.0 ** 26, 60000.0)]


@pytest.mark.parametrize("impl", sorted(IMPLEMENTATIONS))
def test_straight_down_lambda_is_altitude(impl):
    """Straight down from altitude a, the ray meets the sphere after a metres: lambda·|V| = a.
    With |V| = L a multiple of 2**-12 m, s = L and |V|^2 = L^2 are exact. k rounds by at most
    2**-33, which moves disc by 2**-33·L^2 and, with R/rho >= 3/4 here, the root by under
    2**-33·L; the root truncates by under 2**-26. So G >= L is off by under
    2**-26 + 2**-33·L, lambda relatively by 2**-26/L + 2**-33. F >= a rounds by 2**-19 m,
    which adds 2**-19 m to lambda·L, and the quotient truncates by under one LSB of lambda,
    L·2**-17 m. (The products of these errors are far below the bound's slack.)"""
    sphere = IMPLEMENTATIONS[impl]
    lengths = [0.25, 1.0, 3.0, 7.5]
    for radius, altitude in STRAIGHT_DOWN:
        r, a = Fraction(radius), Fraction(altitude)
        k = a * (2 * r + a) / (r + a) ** 2
        f = a * (2 * r + a) / (r + a)
        want_k = math.floor(k * (1 << F.k_frac) + Fraction(1, 2))
        want_f = math.floor(f * (1 << F.pos_frac) + Fraction(1, 2))
        # The host's registers for this eye are the same.
        scene = small_scene(surfaces=[dict(kind="sphere", radius_m=radius)],
                            position_m=[-0.5, altitude - 1.2, 0.3], pitch_deg=0.0,
                            yaw_deg=0.0, roll_deg=0.0)
        assert scene.eye_position().tolist() == [0.0, altitude, 0.0]
        regs = frame_registers(scene, F)
        assert (regs.normals[0], regs.ks[0], regs.offsets[0]) == (DOWN, want_k, want_f)
        got = sphere(DOWN, want_k, want_f, regs.d0s[0], [_down(x) for x in lengths])
        for length, (q, meets, overflow, certain) in zip(lengths, got):
            assert (meets, overflow, certain) == (1, 0, 1)
            tol = length * F.lam.lsb + altitude * (2.0 ** -26 / length + 2.0 ** -33) + 2.0 ** -19
            assert abs(q * F.lam.lsb * length - altitude) <= tol, (radius, altitude, length)


SCENES = {
    "earth_300m": dict(surfaces=[dict(kind="sphere", radius_m=6371000.0)],
                       position_m=[0.0, 300.0, 0.0], pitch_deg=-3.0),
    # The eye 5.2 m up: the horizon at 8 km.
    "earth_5m": dict(surfaces=[dict(kind="sphere", radius_m=6371000.0)],
                     position_m=[0.0, 4.0, 0.0], pitch_deg=-1.0, roll_deg=4.0),
    "earth_12km_banked": dict(surfaces=[dict(kind="sphere", radius_m=6371000.0)],
                              position_m=[0.0, 12000.0, 0.0], pitch_deg=-4.0, roll_deg=-30.0),
    # The largest sphere from 60 km: its horizon is beyond lambda's range.
    "largest_60km": dict(surfaces=[dict(kind="sphere", radius_m=2.0 ** 26)],
                         position_m=[100.0, 60000.0, -50.0], pitch_deg=-4.0),
    # A hill seen from off its top: w has three non-zero components.
    "hill_off_top": dict(surfaces=[dict(kind="sphere", radius_m=1500.0)],
                         position_m=[300.0, 700.0, 200.0], pitch_deg=-60.0, yaw_deg=90.0),
}


def _near_horizon(rng, w, k, count):
    """V_g grazing the sphere's horizon: the angle from w = -u has cosine sqrt(k)·(1 + delta),
    delta of either sign and of magnitude 1e-13 .. 1e-2, a random azimuth and a length of
    2**-10 .. 7.9 m, so that lambda ranges beyond 2**lam_int."""
    down = np.asarray(w, dtype=np.float64) / (1 << F.u_frac)
    down /= np.linalg.norm(down)
    side = rng.normal(size=(count, 3))
    side -= np.outer(side @ down, down)
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    delta = rng.choice([-1.0, 1.0], count) * 10.0 ** rng.uniform(-13, -2, count)
    cos = np.clip(math.sqrt(k / (1 << F.k_frac)) * (1 + delta), -1.0, 1.0)
    sin = np.sqrt(1 - cos * cos)
    length = 2.0 ** rng.uniform(-10, math.log2(7.9), count)
    v = length[:, None] * (cos[:, None] * down + sin[:, None] * side)
    return np.round(v * (1 << F.vg_frac)).astype(np.int64)


def _anywhere(rng, count):
    """V_g in random directions, 2**-10 .. 7.9 m long."""
    v = rng.normal(size=(count, 3))
    v *= (2.0 ** rng.uniform(-10, math.log2(7.9), count) / np.linalg.norm(v, axis=1))[:, None]
    return np.round(v * (1 << F.vg_frac)).astype(np.int64)


#: The longest V_g the formats allow on each axis (|V_g| < 8).
AXES = [tuple(s * F.vg.max_int if i == j else 0 for j in range(3))
        for i in range(3) for s in (1, -1)]


def test_matches_golden():
    rng = np.random.default_rng(17)
    outcomes = []
    for name, kwargs in SCENES.items():
        scene = small_scene(**kwargs)
        regs = frame_registers(scene, F)
        assert regs.kinds == ("sphere",)
        w, k, f, d0 = regs.normals[0], regs.ks[0], regs.offsets[0], regs.d0s[0]
        rows = rng.integers(0, scene.height_px, 40)
        cols = rng.integers(0, scene.width_px, 40)
        pixels = rotate(F, regs.a, view_vectors(regs, rows, cols)).reshape(-1, 3)[:40]
        vgs = np.concatenate([pixels, _near_horizon(rng, w, k, 60), _anywhere(rng, 10), AXES])
        want = golden_sphere(w, k, f, d0, vgs)
        got = rtl_sphere(w, k, f, d0, vgs)
        bad = [(name, vgs[t].tolist(), got[t], want[t]) for t in range(len(vgs))
               if got[t] != want[t]]
        assert not bad, bad[:5]
        outcomes += want
    q, meets, overflow, certain = (np.array(x) for x in zip(*outcomes))
    # Every flag takes both values, and the sample holds hits that are certain and in range,
    # that overflow, and that are uncertain.
    for flag in (meets, overflow, certain):
        assert 0 < flag.sum() < len(flag)
    assert (q > 0).any()
    assert (meets & ~overflow & certain).sum() > 50
    assert (meets & overflow).sum() > 5
    assert (meets & ~certain).sum() > 5


import math
import tomllib

import numpy as np
import pytest

from golden.iteration import (closed_form_lambda, closed_form_sphere, contraction,
                              horizon_distance, iterate_lambda, iterate_sphere)
from golden.reference import sphere_lambda
from golden.scene import DEFAULT_SCENE_TOML, attitude_matrix, parse_scene


EARTH = 6371000.0


def _scene(radius, eye, pitch, yaw=0.0, roll=5.0):
    """The default screen and eye offset, the aircraft placed so that the eye is at ``eye``."""
    doc = tomllib.loads(DEFAULT_SCENE_TOML)
    offset = attitude_matrix(yaw, pitch, roll) @ np.asarray(doc["eye"]["offset_m"])
    doc["aircraft"].update(position_m=[float(x) for x in np.asarray(eye) - offset],
                           yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll)
    doc["surface"] = [dict(kind="sphere", radius_m=radius)]
    return parse_scene(doc)


SCENES = {
    "earth, 5 m over the tangent point": (EARTH, (0.0, 5.0, 0.0), -4.0),
    "earth, 1 km, off the tangent point": (EARTH, (3000.0, 1000.0, -2000.0), -5.0, 30.0),
    "earth, 12 km": (EARTH, (0.0, 12000.0, 0.0), -8.0),
    "100 km sphere, off the tangent point": (100000.0, (20000.0, 300.0, 5000.0), -20.0, -60.0),
    "1 km sphere, far off the tangent point": (1000.0, (-1350.0, 100.0, 0.0), -5.0),
}


@pytest.mark.parametrize("params", SCENES.values(), ids=SCENES.keys())
def test_closed_form_is_the_exact_crossing(params):
    scene = _scene(*params)
    radius = params[0]
    view = scene.view_vectors() @ scene.attitude().T
    exact = sphere_lambda(radius, scene.eye_position(), view)
    closed = closed_form_sphere(scene, radius)
    hit = ~np.isnan(exact)
    assert 1000 < hit.sum() < hit.size
    assert np.array_equal(np.isnan(closed), ~hit)
    assert np.max(np.abs(closed[hit] / exact[hit] - 1)) < 1e-9


def test_closed_form_by_hand():
    # From (0, 100, 0) along (1, -1, 0) to the sphere of radius 1000: |(l, 1100 - l, 0)|^2 = 1e6,
    # l^2 - 1100 l + 105000 = 0, the nearer root 550 - sqrt(197500). Straight down (0, -2, 0):
    # 100 m to the top, l = 50. Level, (1, 0, 0): the ray passes 100 m above the sphere's top;
    # up, (0, 1, 0): away from it. Both miss.
    view = np.array([[1.0, -1.0, 0.0], [0.0, -2.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    lam = closed_form_lambda(1000.0, (0.0, 100.0, 0.0), view)
    assert lam[:2] == pytest.approx([550 - math.sqrt(197500), 50.0])
    assert np.isnan(lam[2:]).all()


def test_horizon_distance():
    # sqrt(2Ra + a^2): 100 m above a sphere of 1000 m, sqrt(210000); from (-1350, 100, 0),
    # |e|^2 - R^2 = 1350^2 + 1100^2 - 1000^2 = 2032500.
    assert horizon_distance(1000.0, (0.0, 100.0, 0.0)) == pytest.approx(math.sqrt(210000.0))
    assert horizon_distance(1000.0, (-1350.0, 100.0, 0.0)) == pytest.approx(math.sqrt(2032500.0))
    assert horizon_distance(EARTH, (0.0, 12000.0, 0.0)) == pytest.approx(
        math.sqrt(2 * EARTH * 12000 + 12000 ** 2))


def test_iterates_by_hand():
    # From (0, 100, 0) along (1, -1, 0), R = 1000: lambda_0 = 100 (eq. 14) at P_0 = (100, 0, 0);
    # d_c = 10000/2000 = 5, lambda_1 = 105 at P_1 = (105, -5, 0); d_c = 11050/2000 = 5.525,
    # lambda_2 = 105.525; the limit is the crossing 550 - sqrt(197500) = 105.5903.
    eye, view = (0.0, 100.0, 0.0), np.array([[1.0, -1.0, 0.0]])
    assert [float(iterate_lambda(1000.0, eye, view, k)[0]) for k in (0, 1, 2)] == \
        pytest.approx([100.0, 105.0, 105.525])
    assert iterate_lambda(1000.0, eye, view, 60)[0] == pytest.approx(550 - math.sqrt(197500),
                                                                     rel=1e-12)
    # Straight down the flat earth is already the sphere: exact from the start.
    assert iterate_lambda(1000.0, eye, np.array([[0.0, -2.0, 0.0]]), 0)[0] == 50.0


def test_undefined_and_missing_rays():
    eye = (0.0, 100.0, 0.0)
    # Eq. 8 divides by V_y: level and rising rays have no lambda.
    assert np.isnan(iterate_lambda(1000.0, eye, np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
                                   4)).all()
    # The horizon from 100 m above R = 1000 is at sin(depression) = sqrt(1 - (1000/1100)^2)
    # = 0.4166. A ray at 0.41 passes above the sphere; eq. 14 puts it at 100/0.41 = 243.9 on the
    # plane, within the horizon distance sqrt(210000) = 458.3, and its iterates climb slowly:
    # still a (wrong) point after 5 steps, past the horizon distance and so NaN after 20.
    s = 0.41
    miss = np.array([[math.sqrt(1 - s * s), -s, 0.0]])
    assert np.isnan(sphere_lambda(1000.0, eye, miss)).all()
    assert iterate_lambda(1000.0, eye, miss, 0)[0] == pytest.approx(100 / 0.41)
    assert np.isfinite(iterate_lambda(1000.0, eye, miss, 5)).all()
    assert np.isnan(iterate_lambda(1000.0, eye, miss, 20)).all()


def test_negative_iterations_refused():
    with pytest.raises(ValueError, match=r"^iterations must be a non-negative integer, not -1$"):
        iterate_lambda(1000.0, (0.0, 100.0, 0.0), np.array([[1.0, -1.0, 0.0]]), -1)


# Off the tangent point. Each ray ends at P* = (-600, -200, 0) on the sphere of radius 1000 (600
# short of the tangent point, outward normal m = (-0.6, 0.8, 0)) after lambda* = 300, heading +X
# and falling by 1 per unit of V_y: V = (h, -1, 0), eye = P* - 300·V. The rate there is
# g' = (V·P*)/(R|V_y|) = (-600 h + 200)/1000 = 0.2 - 0.6 h.
OFF = {1.0: -0.4, 2.5: -1.3, 4.0: -2.2}


@pytest.mark.parametrize("h", OFF)
def test_rate_off_the_tangent_point(h):
    view = np.array([[h, -1.0, 0.0]])
    eye = np.array([-600.0, -200.0, 0.0]) - 300.0 * view[0]
    assert sphere_lambda(1000.0, eye, view)[0] == pytest.approx(300.0)
    assert closed_form_lambda(1000.0, eye, view)[0] == pytest.approx(300.0)
    assert contraction(1000.0, eye, view, np.array([300.0]))[0] == pytest.approx(OFF[h])


def test_converges_off_the_tangent_point_while_the_rate_is_above_minus_one():
    view = np.array([[1.0, -1.0, 0.0]])
    eye = np.array([-600.0, -200.0, 0.0]) - 300.0 * view[0]
    assert iterate_lambda(1000.0, eye, view, 60)[0] == pytest.approx(300.0, rel=1e-12)


def test_bounded_oscillation_at_rate_minus_1_3():
    # h = 2.5, eye (-1350, 100, 0): g(l) = 100 + |eye + l·V|^2/2000
    # = 1016.25 - 3.475 l + 0.003625 l^2 (|eye|^2 = 1832500, eye·V = -3475, |V|^2 = 7.25).
    # g' = -1.3 at the fixed point 300: a quadratic map whose fixed point has a multiplier in
    # (1 - sqrt(6), -1) has an attracting 2-cycle, the roots of
    # c^2 l^2 + c(b + 1) l + (a c + b + 1) = 0 for g = a + b l + c l^2.
    a, b, c = 1016.25, -3.475, 0.003625
    cycle = np.sort(np.roots([c * c, c * (b + 1), a * c + b + 1]))
    view = np.array([[2.5, -1.0, 0.0]])
    eye = (-1350.0, 100.0, 0.0)
    late = sorted(float(iterate_lambda(1000.0, eye, view, k)[0]) for k in (400, 401))
    assert late == pytest.approx(list(cycle), rel=1e-9)
    assert cycle[0] < 300 < cycle[1]                   # finite, and wrong: no crossing there


def test_escape_at_rate_minus_2_2():
    view = np.array([[4.0, -1.0, 0.0]])
    eye = (-1800.0, 100.0, 0.0)
    assert np.isnan([iterate_lambda(1000.0, eye, view, k)[0] for k in (20, 50, 51)]).all()


def _tangent_case(altitude, pitch):
    scene = _scene(EARTH, (0.0, altitude, 0.0), pitch)
    view = scene.view_vectors() @ scene.attitude().T
    exact = sphere_lambda(EARTH, scene.eye_position(), view)
    fraction = exact * np.linalg.norm(view, axis=-1) / horizon_distance(EARTH,
                                                                        scene.eye_position())
    return scene, view, exact, fraction


@pytest.mark.parametrize("altitude, pitch", [(5.0, -4.0), (1000.0, -6.0), (12000.0, -9.0)])
def test_converges_at_half_the_horizon_distance(altitude, pitch):
    # Over the tangent point the rate at the fraction f of the horizon distance is about
    # 2f^2/(1 + f^2): 0.4 at f = 1/2, so 40 steps are 0.4^40 ~ 1e-16; at f = 0.9 it is 0.895,
    # and 40 steps leave ~0.01 of the initial error f^2/(1 + f^2) ~ 0.45.
    scene, view, exact, fraction = _tangent_case(altitude, pitch)
    lam = iterate_sphere(scene, EARTH, 40)
    half = fraction <= 0.5
    far = fraction >= 0.9
    assert half.sum() > 1000 and far.sum() >= 5
    assert np.max(np.abs(lam[half] / exact[half] - 1)) < 1e-12
    assert np.min(np.abs(lam[far] / exact[far] - 1)) > 1e-3


def test_rate_over_the_tangent_point():
    # The rate g' = 2f^2/(1 + f^2), to first order in a/R: 5 m over a sphere of 6371 km.
    scene, view, exact, fraction = _tangent_case(5.0, -4.0)
    rate = contraction(EARTH, scene.eye_position(), view, exact)
    hit = ~np.isnan(exact)
    assert fraction[hit].max() > 0.9
    assert np.max(np.abs(rate[hit] - 2 * fraction[hit] ** 2 / (1 + fraction[hit] ** 2))) < 1e-5
    # ...and the iterates approach lambda* at that rate, from below.
    lam = [iterate_sphere(scene, EARTH, k) for k in (6, 7)]
    middle = hit & (fraction > 0.3) & (fraction < 0.7)
    ratio = (exact - lam[1])[middle] / (exact - lam[0])[middle]
    assert np.all(lam[1][middle] < exact[middle])
    assert np.max(np.abs(ratio - rate[middle])) < 1e-2

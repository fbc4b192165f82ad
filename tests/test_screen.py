import math

import numpy as np
import pytest

from golden.frame import Frame
from golden.reference import trace_float
from golden.scene import default_scene, parse_scene
from golden.screen import footprint_errors, screen_errors


PITCH = 0.01


def _scene(surfaces, width=5, height=3, position=(0.0, 100.0, 0.0), yaw=0.0, pitch=0.0,
           roll=0.0):
    """The eye at the aircraft's origin, the screen 1 m ahead of it (U_3 = 1) and centred on the
    u axis, pixels of 1 cm: with width 5 and height 3, pixel (r, c) looks along
    V_v = (1, 0.01·(1 - r), 0.01·(c - 2))."""
    return parse_scene({
        "aircraft": dict(position_m=list(position), yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll),
        "eye": dict(offset_m=[0.0, 0.0, 0.0]),
        "screen": dict(width_px=width, height_px=height, pixel_pitch_m=PITCH,
                       center_m=[1.0, 0.0, 0.0]),
        "timing": dict(h_total=width + 4, v_total=height + 2, pixel_clock_mhz=25.0),
        "surface": surfaces})


def _frame(scene, points, lam=None):
    """A frame that hits only at ``points``: {(row, col): (P, surface index)}."""
    shape = (scene.height_px, scene.width_px)
    xyz = np.full(shape + (3,), np.nan)
    lams = np.full(shape, np.nan)
    surface = np.full(shape, -1, dtype=np.int16)
    for (r, c), (p, k) in points.items():
        xyz[r, c] = p
        surface[r, c] = k
        lams[r, c] = np.nan if lam is None else lam[r, c]
    hit = surface >= 0
    return Frame(xyz[..., 0], xyz[..., 1], xyz[..., 2], lams, hit, surface)


WALL = [dict(kind="plane", normal=[1.0, 0.0, 0.0], d_m=10.0)]       # the plane x = 10


def test_scene_helper_pixels():
    view = _scene(WALL).view_vectors()
    assert view[1, 2] == pytest.approx([1.0, 0.0, 0.0])
    assert view[0, 4] == pytest.approx([1.0, 0.01, 0.02])


def test_point_along_the_ray_of_the_axis_pixel():
    # The eye at (0, 100, 0) looks along +X at the wall x = 10. The centre pixel's ray is the
    # wall's normal: P 2 m beyond the wall projects back onto the ray, 0 px; it is 2 m off the
    # wall, and lambda = |P - r_h|/|V_v| = 12, so 2/(12·0.01) footprints.
    scene = _scene(WALL)
    errors = screen_errors(scene, _frame(scene, {(1, 2): ((12.0, 100.0, 0.0), 0)}))
    assert errors.px[1, 2] == pytest.approx(0.0, abs=1e-12)
    assert errors.surface[1, 2] == pytest.approx(2 / 0.12)
    others = np.ones(errors.px.shape, bool)
    others[1, 2] = False
    assert np.isnan(errors.px[others]).all() and np.isnan(errors.surface[others]).all()


def test_projection_is_along_the_normal_not_the_ray():
    # Pixel (0, 4) looks along (1, 0.01, 0.02); at lambda = 12, P = (12, 100.12, 0.24). Moved
    # onto the wall along its normal: Q = (10, 100.12, 0.24), seen at (0.012, 0.024) on the
    # screen, (0.002, 0.004) from the pixel's centre: sqrt(0.2^2 + 0.4^2) px.
    scene = _scene(WALL)
    errors = screen_errors(scene, _frame(scene, {(0, 4): ((12.0, 100.12, 0.24), 0)}))
    assert errors.px[0, 4] == pytest.approx(math.sqrt(0.2))
    assert errors.surface[0, 4] == pytest.approx(2 / 0.12)


@pytest.mark.parametrize("pixel, point, px", [
    ((1, 2), (10.0, 100.0, 0.03), 0.3),              # 3 cm across at 10 m: 0.003 on the screen
    ((0, 4), (10.0, 100.14, 0.17), 0.5),             # (0.04, -0.03) off (10, 100.1, 0.2)
    ((1, 2), (10.0, 100.0, 0.1), 1.0),               # one pitch at 10 m
    ((1, 3), (10.0, 100.0, 0.1), 0.0),               # ...which is where pixel (1, 3) looks
])
def test_displacement_within_the_plane(pixel, point, px):
    scene = _scene(WALL)
    errors = screen_errors(scene, _frame(scene, {pixel: (point, 0)}))
    assert errors.px[pixel] == pytest.approx(px, abs=1e-9)
    assert errors.surface[pixel] == pytest.approx(0.0, abs=1e-12)


def test_yawed_view_uses_the_transpose_of_the_attitude():
    # Yaw 90 degrees: the nose u points to -Z, the right wing w to +X, v stays up. The wall
    # z = -10 is 10 m ahead; P 3 cm towards w and 4 cm up is 0.5 px from the centre pixel, and
    # a point one pitch towards +X at 10 m is where pixel (1, 3) looks.
    scene = _scene([dict(kind="plane", normal=[0.0, 0.0, 1.0], d_m=-10.0)], yaw=90.0)
    errors = screen_errors(scene, _frame(scene, {(1, 2): ((0.03, 100.04, -10.0), 0),
                                                 (1, 3): ((0.1, 100.0, -10.0), 0)}))
    assert errors.px[1, 2] == pytest.approx(0.5)
    assert errors.px[1, 3] == pytest.approx(0.0, abs=1e-9)


def test_general_attitude_on_the_axis():
    # Any attitude: a point t = 50 m down the optical axis, displaced by (dv, dw) = (0.3, -0.4)
    # across it, on the plane through it facing the eye, is 0.5·U_3/t = 0.01 m from the centre
    # on the screen: 1 px.
    scene = _scene(WALL, yaw=30.0, pitch=-3.0, roll=5.0)
    a = scene.attitude()
    axis = a @ [1.0, 0.0, 0.0]
    eye = scene.eye_position()
    point = eye + 50.0 * axis + a @ [0.0, 0.3, -0.4]
    scene = _scene([dict(kind="plane", normal=list(axis), d_m=float(axis @ (eye + 50 * axis)))],
                   yaw=30.0, pitch=-3.0, roll=5.0)
    errors = screen_errors(scene, _frame(scene, {(1, 2): (point, 0)}))
    assert errors.px[1, 2] == pytest.approx(1.0)
    assert errors.surface[1, 2] == pytest.approx(0.0, abs=1e-9)


def test_point_behind_the_eye_is_infinitely_far():
    scene = _scene([dict(kind="plane", normal=[1.0, 0.0, 0.0], d_m=-5.0)])
    errors = screen_errors(scene, _frame(scene, {(1, 2): ((-5.0, 100.0, 0.0), 0)}))
    assert errors.px[1, 2] == math.inf
    assert errors.surface[1, 2] == pytest.approx(0.0)


def test_the_named_surface_is_used():
    # Two walls; the point on x = 10 is named as on x = 12: 2 m off it, and projected onto it,
    # (12, 100, 0.03) is seen 0.0025 m from the centre, 0.25 px.
    scene = _scene(WALL + [dict(kind="plane", normal=[1.0, 0.0, 0.0], d_m=12.0)])
    errors = screen_errors(scene, _frame(scene, {(1, 2): ((10.0, 100.0, 0.03), 1)}))
    assert errors.px[1, 2] == pytest.approx(0.25)
    assert errors.surface[1, 2] == pytest.approx(2 / (math.sqrt(100.0009) * PITCH))


SMALL_SPHERE = [dict(kind="sphere", radius_m=1000.0)]


@pytest.mark.parametrize("point, lam", [((600.6, -199.2, 0.0), math.sqrt(9355921.0)),
                                        ((599.4, -200.8, 0.0), math.sqrt(9364081.0))])
def test_sphere_point_displaced_radially(point, lam):
    # The sphere of radius 1000 with centre (0, -1000, 0) holds (600, -200, 0): (600, 800, 0)
    # from the centre. (600.6, -199.2, 0) is 1001/1000 of that from the centre, (599.4, -200.8, 0)
    # 999/1000: 1 m outside, 1 m inside, both projected onto (600, -200, 0). A 1x1 screen, the
    # nose straight down from (0, 2800, 0): v points to +X, so Q is seen at D_v = (3000, 600, 0),
    # 0.2 m up the screen: 20 px. lambda = |P - r_h| / 1: |(600.6, -2999.2, 0)|^2 = 360720.36 +
    # 8995200.64, |(599.4, -3000.8, 0)|^2 = 359280.36 + 9004800.64.
    scene = _scene(SMALL_SPHERE, width=1, height=1, position=(0.0, 2800.0, 0.0), pitch=-90.0)
    errors = screen_errors(scene, _frame(scene, {(0, 0): (point, 0)}))
    assert errors.px[0, 0] == pytest.approx(20.0)
    assert errors.surface[0, 0] == pytest.approx(1 / (lam * PITCH))


def test_sphere_distance_without_cancellation():
    # 1 mm above the top of the earth, 100 m below the eye looking straight down: 1e-3 m off the
    # sphere, lambda = 99.999. |P - c| - R would lose the millimetre's last six digits to R.
    scene = _scene([dict(kind="sphere", radius_m=6371000.0)], width=1, height=1,
                   position=(0.0, 100.0, 0.0), pitch=-90.0)
    errors = screen_errors(scene, _frame(scene, {(0, 0): ((0.0, 1e-3, 0.0), 0)}))
    assert errors.surface[0, 0] == pytest.approx(1e-3 / (99.999 * PITCH), rel=1e-9)
    assert errors.px[0, 0] == pytest.approx(0.0, abs=1e-12)


def test_footprint_errors():
    # The reference hits the wall at (10, 100, 0) with lambda 10; a point (0.03, 0.04) away is
    # 0.05 m off, half a footprint of 10·0.01 m. Where only one of the two hits: NaN.
    scene = _scene(WALL)
    lam = np.full((3, 5), 10.0)
    reference = _frame(scene, {(1, 2): ((10.0, 100.0, 0.0), 0), (0, 0): ((10.0, 100.1, -0.2), 0)},
                       lam)
    frame = _frame(scene, {(1, 2): ((10.0, 100.03, 0.04), 0), (2, 4): ((10.0, 99.9, 0.2), 0)})
    errors = footprint_errors(scene, frame, reference)
    assert errors[1, 2] == pytest.approx(0.5)
    assert np.isnan(errors[0, 0]) and np.isnan(errors[2, 4])
    assert np.count_nonzero(~np.isnan(errors)) == 1


@pytest.mark.parametrize("surfaces", [
    [dict(kind="horizontal", height_m=0.0)],
    [dict(kind="horizontal", height_m=0.0), dict(kind="plane", normal=[0.3, 1.0, 0.1], d_m=40.0)],
    [dict(kind="sphere", radius_m=6371000.0)],
    [dict(kind="sphere", radius_m=100000.0)],
], ids=["plane", "two planes", "earth", "small sphere"])
def test_the_reference_keeps_the_rule(surfaces):
    # The float reference's own points are on their surfaces and their rays: a convention that
    # differed between golden.reference and golden.screen (A or its transpose, the pixel centres)
    # would put them pixels away.
    base = default_scene()
    scene = parse_scene({
        "aircraft": dict(position_m=list(base.position_m), yaw_deg=base.yaw_deg,
                         pitch_deg=base.pitch_deg, roll_deg=base.roll_deg),
        "eye": dict(offset_m=list(base.eye_offset_m)),
        "screen": dict(width_px=base.width_px, height_px=base.height_px,
                       pixel_pitch_m=base.pixel_pitch_m, center_m=list(base.screen_center_m)),
        "timing": dict(mode=base.timing.mode), "surface": surfaces})
    frame = trace_float(scene)
    errors = screen_errors(scene, frame)
    assert frame.hit.sum() > 100_000
    assert np.nanmax(errors.px) < 1e-6 and np.nanmax(errors.surface) < 1e-6
    assert np.array_equal(np.isnan(errors.px), ~frame.hit)

import numpy as np
import pytest

from golden.reference import plane_lambda, sphere_lambda, trace_float
from tests.conftest import small_scene


def test_points_lie_on_ray_and_surface():
    scene = small_scene(surfaces=[dict(kind="horizontal", height_m=0.0),
                                  dict(kind="plane", normal=[0.3, 1.0, 0.1], d_m=40.0)])
    frame = trace_float(scene)
    assert frame.hit.any() and (~frame.hit).any()
    eye = scene.eye_position()
    view = scene.view_vectors() @ scene.attitude().T
    hit = frame.hit
    # On the ray from the eye along V (eq. 1)...
    assert np.allclose(frame.point()[hit], eye + frame.lam[hit, None] * view[hit])
    # ...and on the surface it names (eq. 10).
    for k, surface in enumerate(scene.surfaces):
        on = hit & (frame.surface == k)
        assert np.allclose(frame.point()[on] @ np.asarray(surface.normal), surface.d_m,
                           atol=1e-6)
    # The nearest positive crossing (eq. 3): no other surface crosses the ray nearer.
    for k, surface in enumerate(scene.surfaces):
        lam_k = plane_lambda(surface.normal, surface.d_m, eye, view)
        assert not np.any(lam_k[hit] < frame.lam[hit] - 1e-9)
    assert np.all(np.isnan(frame.x[~hit])) and np.all(frame.surface[~hit] == -1)


def test_horizontal_special_cases_match_general_plane():
    eye = np.array([3.0, 120.0, -7.0])
    view = np.random.default_rng(1).normal(size=(100, 3))
    # Eq. 13: lambda = -(Y_h - d_y)/V_y, against eq. 11 with n = (0, 1, 0).
    eq13 = -(eye[1] - 25.0) / view[:, 1]
    expected = np.where(eq13 > 0, eq13, np.nan)
    assert np.allclose(plane_lambda((0.0, 1.0, 0.0), 25.0, eye, view), expected,
                       equal_nan=True)
    # Eq. 14, the plane XZ itself.
    eq14 = -eye[1] / view[:, 1]
    assert np.allclose(plane_lambda((0.0, 1.0, 0.0), 0.0, eye, view),
                       np.where(eq14 > 0, eq14, np.nan), equal_nan=True)


def test_plane_parallel_ray_and_behind_eye_miss():
    eye = np.array([0.0, 10.0, 0.0])
    view = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    assert np.allclose(plane_lambda((0.0, 1.0, 0.0), 0.0, eye, view), [np.nan, np.nan, 10.0],
                       equal_nan=True)


def test_sphere_nearest_root():
    radius = 1000.0
    eye = np.array([0.0, 100.0, 0.0])
    # Straight down: the top of the sphere, 100 m below. Straight up: no positive root.
    # Horizontal: misses the sphere tangent at the origin, 100 m above it.
    view = np.array([[0.0, -2.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    lam = sphere_lambda(radius, eye, view)
    assert lam[0] == pytest.approx(50.0)
    assert np.isnan(lam[1]) and np.isnan(lam[2])
    # Random rays that hit: P lies on the sphere, closer than the far root.
    rng = np.random.default_rng(2)
    view = rng.normal(size=(500, 3)) - [0.0, 2.0, 0.0]
    lam = sphere_lambda(radius, eye, view)
    hit = ~np.isnan(lam)
    p = eye + lam[hit, None] * view[hit]
    assert np.allclose(np.linalg.norm(p - [0.0, -radius, 0.0], axis=-1), radius)
    # The eye is outside, so the entry point is the nearer one: the ray goes into the sphere.
    assert np.all(np.einsum("ij,ij->i", view[hit], p - [0.0, -radius, 0.0]) < 0)

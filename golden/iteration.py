"""The sphere of Example 1 by the paper's own route, eq. 8, iterated in float64.

The sphere of radius R touches the plane XZ at the origin from below, centre c = (0, -R, 0). A
point P on it satisfies x^2 + y^2 + z^2 + 2Ry = 0, that is y = -d_c with d_c = |P|^2 / (2R): the
sphere is the plane y = -d_c, with d_c depending on the point sought (eq. 7). Eq. 8 with n = (0,
1, 0) is then lambda = -(Y_h + d_c) / V_y, and the paper leaves open how d_c is found. The
obvious way is a fixed-point iteration started from the flat earth (eq. 14, d_c = 0):

    lambda_0 = -Y_h / V_y,    lambda_{n+1} = g(lambda_n) = -(Y_h + |r_h + lambda_n·V|^2 / (2R)) / V_y.

g is a parabola in lambda, and its fixed points are the two crossings of the ray with the
sphere. At the nearer one P*, with outward unit normal m = (P* - c)/R,

    g'(lambda*) = (V·P*) / (R·|V_y|) = 1 + (V·m) / |V_y|.

With the eye above the tangent point (X_h = Z_h = 0, Y_h > 0) the iterates rise monotonically from
lambda_0 to lambda*, at the rate g' ~ 2f^2 / (1 + f^2) for a point at a fraction f of the horizon
distance: fast near the eye, ever slower towards the horizon, where g' -> 1. In general g' is
about the signed distance of P* beyond the tangent point along the ray's heading over
R·tan(depression). Looking away from the tangent point the points are farther beyond it and the
iteration slower. Looking towards it, points short of it have g' < 0, and once they are short of
it by more than R·tan(depression), g' < -1: the iterates oscillate about lambda* instead of
converging, in a bounded cycle for -2 < g' < -1, growing without bound for g' < -2.

The closed form F/G of eq. 15 (:func:`closed_form_lambda`) is the exact answer without iteration.
"""

import numpy as np

from .reference import pixel_views
from .scene import sphere_geometry


__all__ = ["iterate_lambda", "iterate_sphere", "closed_form_lambda", "closed_form_sphere",
           "contraction", "horizon_distance"]


def horizon_distance(radius, eye):
    """The distance from the eye to its horizon on the sphere, sqrt(|r_h - c|^2 - R^2) =
    sqrt(2Ra + a^2) with a the eye's height above the sphere; NaN if the eye is not outside."""
    geometry = sphere_geometry(radius, eye)
    return geometry.horizon if geometry.altitude > 0 else float("nan")


def iterate_lambda(radius, eye, view, iterations):
    """Eq. 8 iterated ``iterations`` times from eq. 14, for rays from ``eye`` along ``view``
    (shape (..., 3), g-system); lambda of shape ``view.shape[:-1]``.

    ``iterations = 0`` gives the flat-earth lambda_0 = -Y_h / V_y. The result is NaN where eq. 8
    is undefined or the iteration has visibly diverged:

    - V_y >= 0: the ray does not descend, and eq. 8 divides by n·V = V_y;
    - an iterate overflows to infinity (or NaN): the iteration grew without bound;
    - the last iterate is not positive (possible when the eye is below the plane XZ, off the
      tangent point), or its point is farther from the eye than the horizon distance
      sqrt(|r_h - c|^2 - R^2), which no visible point of the sphere is: the ray misses the sphere
      and lambda keeps growing, or the iterates oscillate out of range.

    These checks judge the last iterate only, and anything that passes them is returned as it
    is: a ray just past the horizon, whose iterates climb slowly, and a bounded oscillation about
    the sphere (off the tangent point, where -2 < g' < -1) give a finite, wrong lambda, and an
    oscillating ray may be NaN after K steps and finite after K + 1.
    """
    if iterations < 0:
        raise ValueError(f"iterations must be a non-negative integer, not {iterations!r}")
    eye = np.asarray(eye, dtype=float)
    view = np.asarray(view, dtype=float)
    v_y = view[..., 1]
    descends = v_y < 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lam = -eye[1] / v_y
        for _ in range(iterations):
            point = eye + lam[..., None] * view
            d_c = np.einsum("...i,...i", point, point) / (2.0 * radius)
            lam = -(eye[1] + d_c) / v_y
        reach = horizon_distance(radius, eye)
        length = lam * np.linalg.norm(view, axis=-1)
        ok = descends & np.isfinite(lam) & (lam > 0)
        if np.isfinite(reach):
            ok &= length <= reach
    return np.where(ok, lam, np.nan)


def iterate_sphere(scene, radius_m, iterations):
    """:func:`iterate_lambda` for every pixel of ``scene``: lambda of shape (height, width),
    V = A·V_v the g-system view vectors and r_h the scene's eye."""
    view = pixel_views(scene)
    return iterate_lambda(radius_m, scene.eye_position(), view, iterations)


def closed_form_lambda(radius, eye, view):
    """The nearest crossing of the sphere as one division, lambda = F/G (eq. 15), NaN on a miss.

    With e = r_h - c, rho = |e|, u = e/rho, a = rho - R the eye's height above the sphere:
    F = a(2R + a)/rho, G = -(u·V) + sqrt((u·V)^2 - k|V|^2), k = a(2R + a)/rho^2; the ray hits iff
    u·V < 0 and (u·V)^2 >= k|V|^2. a(2R + a) = rho^2 - R^2 is formed as X^2 + Y^2 + Z^2 + 2RY, so
    a few metres above a sphere of 6,371 km lose nothing to cancellation. Defined for an eye
    outside the sphere (a > 0); NaN everywhere otherwise.
    """
    view = np.asarray(view, dtype=float)
    geometry = sphere_geometry(radius, eye)
    if not geometry.altitude > 0:
        return np.full(view.shape[:-1], np.nan)
    u_v = view @ geometry.u
    disc = u_v * u_v - geometry.k * np.einsum("...i,...i", view, view)
    hit = (u_v < 0) & (disc >= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = -u_v + np.sqrt(np.where(hit, disc, 0.0))
        lam = geometry.f / g
    return np.where(hit, lam, np.nan)


def closed_form_sphere(scene, radius_m):
    """:func:`closed_form_lambda` for every pixel of ``scene``, shape (height, width)."""
    view = pixel_views(scene)
    return closed_form_lambda(radius_m, scene.eye_position(), view)


def contraction(radius, eye, view, lam):
    """g'(lambda) = (V·P) / (R·|V_y|), P = r_h + lambda·V: the iteration's local rate at lambda.

    At the sphere's nearer crossing it is 1 + (V·m)/|V_y|; the iteration converges there iff it
    lies in (-1, 1). NaN where V_y >= 0 or ``lam`` is NaN.
    """
    eye = np.asarray(eye, dtype=float)
    view = np.asarray(view, dtype=float)
    point = eye + np.asarray(lam)[..., None] * view
    v_y = view[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.einsum("...i,...i", view, point) / (radius * -v_y)
    return np.where(v_y < 0, rate, np.nan)

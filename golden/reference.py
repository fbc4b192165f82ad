"""The float reference: eqs. 1-21 in float64, vectorized over the whole frame.

It is the measure of accuracy, never a pass/fail tolerance on hardware: the hardware is compared
bit for bit with :mod:`golden.fixed`.
"""

import numpy as np

from .frame import Frame, nearest_hit


__all__ = ["trace_float", "plane_lambda", "sphere_lambda"]


def plane_lambda(normal, d, eye, view):
    """Eqs. 11 and 15: lambda = F/G with F = d - n·r_h, G = n·V; NaN unless lambda > 0."""
    f = d - np.dot(normal, eye)
    g = view @ np.asarray(normal)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = f / g
    return np.where((g != 0) & (lam > 0), lam, np.nan)


def sphere_lambda(radius, eye, view):
    """The exact nearest positive root of |r_h + lambda·V - c| = R, c = (0, -R, 0) (eq. 4)."""
    rel = np.asarray(eye) - np.array([0.0, -radius, 0.0])
    a = np.einsum("...i,...i", view, view)
    b = view @ rel
    c = np.dot(rel, rel) - radius * radius
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    # The two roots as q/a and c/q, free of cancellation.
    q = -(b + np.copysign(root, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.stack([q / a, c / q])
    roots = np.where((roots > 0) & (disc >= 0)[None], roots, np.inf)
    lam = roots.min(axis=0)
    return np.where(np.isfinite(lam), lam, np.nan)


def surface_lambdas(scene, eye, view):
    """lambda per surface, shape (K, height, width), NaN where that surface is not hit."""
    return np.stack([plane_lambda(s.normal, s.d_m, eye, view) if s.is_plane
                     else sphere_lambda(s.radius_m, eye, view) for s in scene.surfaces])


def trace_float(scene):
    """Trace every pixel of ``scene``: V_g = A·V_v and r_h = r0 + A·h (eq. 21), the nearest
    positive lambda (eq. 3), P = r_h + lambda·V_g (eq. 20)."""
    view = scene.view_vectors() @ scene.attitude().T
    eye = scene.eye_position()
    lam, surface = nearest_hit(surface_lambdas(scene, eye, view))
    point = eye + lam[..., None] * view
    return Frame(point[..., 0], point[..., 1], point[..., 2], lam, ~np.isnan(lam), surface)

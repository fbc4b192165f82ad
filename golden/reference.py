"""The float reference: eqs. 1-21 in float64, vectorized over the whole frame.

It is the measure of accuracy, never a pass/fail tolerance on hardware: the hardware is compared
bit for bit with :mod:`golden.fixed`.
"""

import numpy as np

from .frame import Frame, nearest_hit


__all__ = ["trace_float", "trace_rays", "plane_lambda", "sphere_lambda", "object_lambda"]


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


def object_lambda(obj, eye, view):
    """The slab method on a convex ``golden.objects.Solid``: (lambda, face), lambda the entry,
    the largest F/G over the faces the ray enters (G < 0), where it is positive and no later
    than the exit, the smallest over the faces it leaves (G > 0); NaN and face -1 elsewhere.
    A ray parallel to a face (G = 0) misses where the eye is outside it (F < 0). On a tie of
    entries the lower face wins."""
    shape = view.shape[:-1]
    entry, face = np.zeros(shape), np.full(shape, -1, dtype=np.int16)
    exit_, blocked = np.full(shape, np.inf), np.zeros(shape, dtype=bool)
    for index, normal, d in obj.faces():
        f = d - float(np.dot(normal, eye))
        g = view @ normal
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = f / g
        enters = (g < 0) & (lam > entry)
        entry = np.where(enters, lam, entry)
        face = np.where(enters, index, face).astype(np.int16)
        exit_ = np.where(g > 0, np.minimum(exit_, lam), exit_)
        blocked |= (g == 0) & (f < 0)
    hit = (face >= 0) & (entry <= exit_) & ~blocked
    return np.where(hit, entry, np.nan), np.where(hit, face, -1).astype(np.int16)


def surface_lambdas(scene, eye, view):
    """lambda per surface, shape (K, height, width), NaN where that surface is not hit."""
    return np.stack([plane_lambda(s.normal, s.d_m, eye, view) if s.is_plane
                     else sphere_lambda(s.radius_m, eye, view) for s in scene.surfaces])


def trace_float(scene):
    """Trace every pixel of ``scene``: V_g = A·V_v and r_h = r0 + A·h (eq. 21), the nearest
    positive lambda (eq. 3), P = r_h + lambda·V_g (eq. 20)."""
    return trace_rays(scene, scene.view_vectors() @ scene.attitude().T)


def trace_rays(scene, view):
    """Trace the rays ``view`` (V_g, shape (..., 3), in the g-system) from the scene's eye, as
    :func:`trace_float` traces its pixels'."""
    eye = scene.eye_position()
    hits = [object_lambda(obj, eye, view) for obj in scene.objects]
    # The objects first, so that they win a tie (a runway on the ground).
    lam, order = nearest_hit(np.stack([lam for lam, _ in hits] +
                                      list(surface_lambdas(scene, eye, view))))
    objects, surfaces = len(scene.objects), len(scene.surfaces)
    on_object = (order >= 0) & (order < objects)
    surface = np.where(order < 0, -1, np.where(on_object, surfaces + order, order - objects))
    face = np.where(order < 0, -1, 0)
    for j, (_, faces) in enumerate(hits):
        face = np.where(order == j, faces, face)
    point = eye + lam[..., None] * view
    return Frame(point[..., 0], point[..., 1], point[..., 2], lam, ~np.isnan(lam),
                 surface.astype(np.int16), face=face.astype(np.int16))

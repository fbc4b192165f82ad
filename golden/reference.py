"""The float reference: eqs. 1-21 in float64, vectorized over the whole frame.

It is the measure of accuracy, never a pass/fail tolerance on hardware: the hardware is compared
bit for bit with :mod:`golden.fixed`.
"""

import numpy as np

from .frame import Frame, nearest_hit


__all__ = ["pixel_views", "trace_float", "trace_rays", "plane_lambda", "sphere_lambda",
           "object_lambda", "footprint"]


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


def pixel_views(scene):
    """V_g = A·V_v of every pixel's centre ray, shape (height, width, 3), in the g-system."""
    return scene.view_vectors() @ scene.attitude().T


def trace_float(scene):
    """Trace every pixel of ``scene``: V_g = A·V_v and r_h = r0 + A·h (eq. 21), the nearest
    positive lambda (eq. 3), P = r_h + lambda·V_g (eq. 20)."""
    return trace_rays(scene, pixel_views(scene))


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


def footprint(scene, frame):
    """The Jacobian of each centre ray's point on its surface, (X, Z), with respect to the
    pixel's column and row: shape (height, width, 2, 2), [..., axis, step], axis 0 X and 1 Z,
    step 0 a column and 1 a row, in metres; NaN where the centre ray meets no surface.

    A step of the ray's direction by a (a pixel's column or row on the screen, in the
    g-system) moves the point P = r_h + lambda·V on the surface of normal n by
    lambda·(a - V·(n·a)/(n·V)). A sphere's normal at P is P less its centre.

    ``frame`` is the centre rays' (:func:`trace_float`).
    """
    view = pixel_views(scene)
    # A column's step and a row's, as the scene lays its pixels out (Scene.view_vectors).
    corner = scene.view_vectors(np.arange(2), np.arange(2)) @ scene.attitude().T
    steps = (corner[0, 1] - corner[0, 0], corner[1, 0] - corner[0, 0])
    normal = np.zeros(view.shape)
    point = frame.point()
    for k, surface in enumerate(scene.surfaces):
        on = frame.hit & (frame.surface == k)
        normal[on] = surface.normal if surface.is_plane else \
            point[on] - np.array([0.0, -surface.radius_m, 0.0])
    on = frame.hit & (frame.surface < len(scene.surfaces))
    jacobian = np.full(view.shape[:-1] + (2, 2), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        nv = np.where(on, np.einsum("...i,...i", normal, view), np.nan)
        for step, a in enumerate(steps):
            move = frame.lam[..., None] * (a - view * ((normal @ a) / nv)[..., None])
            jacobian[..., 0, step] = np.where(on, move[..., 0], np.nan)
            jacobian[..., 1, step] = np.where(on, move[..., 2], np.nan)
    return jacobian

"""Accuracy in screen space: how far a reported point is from where its pixel looks, in pixels.

The footprint measure of :mod:`golden.accuracy` asks that P be within a fraction of a footprint
(lambda·pitch) of the float reference's point. Near the horizon a ray grazes the surface, so a
small error in the ray's direction moves P a long way *along* the surface: the footprint measure
charges that in full, although the picture barely changes. The screen measure splits the error
into the two things a viewer can see:

- ``px``: project P onto the surface it names, along the surface's normal, and reproject that
  point through the exact eye. Its distance from the centre of the pixel that reported it, in
  pixels, is how far the picture is displaced.
- ``surface``: the distance of P from the surface, in footprints lambda·pitch with lambda =
  |P - r_h| / |V_v|: how far off the surface the point is, at the scale of the pixel there.

Both use only the scene's exact geometry (eye, attitude, view vectors, surfaces), never a second
model, so they judge a model on its own.
"""

from dataclasses import dataclass

import numpy as np

from .scene import sphere_power


__all__ = ["ScreenErrors", "project_onto_surfaces", "screen_errors", "footprint_errors"]


@dataclass(frozen=True)
class ScreenErrors:
    """Per-pixel errors, float64 arrays of shape (height, width), NaN where the frame misses.

    ``px`` is in pixels (+inf where the projected point is not in front of the eye);
    ``surface`` in footprints lambda·pitch.
    """
    px: np.ndarray
    surface: np.ndarray


def _sphere_parts(surface, point):
    """|P - c| and the signed distance |P - c| - R of P from the sphere ``surface``, the latter
    as (|P - c|^2 - R^2) / (|P - c| + R): no cancellation of R against |P - c|."""
    norm = np.linalg.norm(point - surface.center, axis=-1)
    return norm, sphere_power(surface.radius_m, point) / (norm + surface.radius_m)


def project_onto_surfaces(scene, frame):
    """Each hit point P moved onto the surface ``frame.surface`` names, along its normal, and
    |P's distance from that surface| in metres; both NaN where the frame misses.

    A plane r·n = d (unit n): Q = P - (n·P - d)·n. The sphere of radius R with centre
    c = (0, -R, 0): Q = c + R·(P - c)/|P - c|. An object (``golden.objects``): Q on the plane
    of the face ``frame.face`` names, and the distance the larger of P's from that plane and
    of how far P lies outside any of the object's half-spaces, so that a point on the plane
    but off the face counts too.
    """
    point = frame.point()
    projected = np.full(point.shape, np.nan)
    distance = np.full(frame.shape, np.nan)
    for k, surface in enumerate(scene.surfaces):
        on = frame.hit & (frame.surface == k)
        p = point[on]
        if surface.is_plane:
            normal = np.asarray(surface.normal)
            offset = p @ normal - surface.d_m
            projected[on] = p - offset[:, None] * normal
            distance[on] = np.abs(offset)
        else:
            norm, offset = _sphere_parts(surface, p)
            projected[on] = surface.center + \
                surface.radius_m * (p - surface.center) / norm[:, None]
            distance[on] = np.abs(offset)
    for j, obj in enumerate(scene.objects):
        for index, normal, d in obj.faces():
            on = frame.hit & (frame.surface == len(scene.surfaces) + j) & (frame.face == index)
            p = point[on]
            offset = p @ normal - d
            projected[on] = p - offset[:, None] * normal
            distance[on] = np.maximum(np.abs(offset), np.maximum(obj.outside(p), 0.0))
    return projected, distance


def screen_errors(scene, frame):
    """The screen-space errors of ``frame`` (metres; ``surface`` indexing ``scene.surfaces``).

    ``px``: Q, P projected onto its surface, seen from the exact eye r_h: D = Q - r_h,
    D_v = A^T·D, the screen point (D_v[1], D_v[2])·U_3/D_v[0]; its distance from the pixel's
    centre (the view vector's last two components) over the pitch. D_v[0] <= 0 gives +inf.
    ``surface``: P's distance from the surface over lambda·pitch, lambda = |P - r_h| / |V_v|.
    """
    u3, _, _, pitch = scene.view_constants()
    eye = scene.eye_position()
    view = scene.view_vectors()
    projected, distance = project_onto_surfaces(scene, frame)

    d_v = (projected - eye) @ scene.attitude()          # row vectors: D @ A = (A^T·D)^T
    ahead = d_v[..., 0] > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        on_screen = d_v[..., 1:] * (u3 / d_v[..., 0])[..., None]
    px = np.linalg.norm(on_screen - view[..., 1:], axis=-1) / pitch
    px = np.where(frame.hit & ~ahead, np.inf, px)

    lam = np.linalg.norm(frame.point() - eye, axis=-1) / np.linalg.norm(view, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        surface = distance / (lam * pitch)
    nan = ~frame.hit
    return ScreenErrors(px=np.where(nan, np.nan, px), surface=np.where(nan, np.nan, surface))


def footprint_errors(scene, frame, reference):
    """The older measure: |P - P_ref| / (lambda_ref·pitch) where both frames hit, NaN elsewhere
    (the measure of :func:`golden.accuracy.measure`)."""
    both = frame.hit & reference.hit
    with np.errstate(invalid="ignore"):
        error = np.linalg.norm(frame.point() - reference.point(), axis=-1) \
            / (reference.lam * scene.pixel_pitch_m)
    return np.where(both, error, np.nan)

"""The accuracy guarantee: error bounds derived from the formats, and the host's per-frame limits.

The rule (docs/accuracy.md): every point the hardware reports as a hit, projected onto the surface
it names and reprojected through the exact eye, lands within 1/8 pixel of its pixel's centre, and
lies within 1/8 of lambda·pitch of that surface. This module bounds, from the formats and the
scene alone, the distance of a reported point from its surface as ``c0 + lambda·c1`` per surface,
and the direction error of V_g. From them the host loads, once per frame:

- ``lam_min``: the smallest lambda for which both parts of the rule follow from the bounds; the
  hardware answers "out of range" below it.
- ``d0`` per sphere: with the term ``s << e_shift`` of the hardware, a bound on the error of the
  discriminant; a sphere hit is certain only where the discriminant exceeds it, which proves
  that the ray V_g meets the exact sphere, so that its error bound applies.

Every bound is an upper bound by construction (triangle inequalities, worst-case roundings); the
sweep of ``tests/test_accuracy.py`` checks that no reported point breaks the rule.
"""

import math
from dataclasses import dataclass


__all__ = ["RULE_PX", "RULE_FOOTPRINT", "SurfaceBound", "FrameBounds", "frame_bounds"]


#: A reported point reprojects within this many pixels of its pixel's centre...
RULE_PX = 1 / 8
#: ...and lies within this many lambda·pitch of its surface.
RULE_FOOTPRINT = 1 / 8
#: Relative slack for the second-order terms the bounds below linearize.
_SLACK = 0.99
_SQRT3 = math.sqrt(3.0)


@dataclass(frozen=True)
class SurfaceBound:
    """The distance of a reported point from this surface is at most ``c0 + lambda·c1``
    (metres, lambda the hardware's); ``d0`` is a sphere's constant discriminant error bound
    (m^2), 0 for a plane; ``lam_min`` is this surface's smallest guaranteed lambda (inf when
    none)."""
    c0: float
    c1: float
    d0: float
    lam_min: float


@dataclass(frozen=True)
class FrameBounds:
    direction_m: float      # |V_g - A·V_v|, metres, over the frame
    position_m: float       # |P - (r_h + lambda_q·V_g)|: the eye's rounding and P's truncation
    view_min_m: float       # the shortest and longest exact view vector of the frame
    view_max_m: float
    surfaces: tuple
    objects: SurfaceBound = None    # every face of every object, a plane's bound

    @property
    def lam_min(self):
        return max(s.lam_min for s in self.surfaces + ((self.objects,) if self.objects else ()))


def frame_bounds(scene, formats):
    """The bounds of :class:`FrameBounds` for ``scene`` with ``formats``."""
    fm = formats
    u3, v0, w0, pitch = scene.view_constants()
    corners = [math.sqrt(u3 * u3 + v * v + w * w) for v in (v0, v0 - (scene.height_px - 1) * pitch)
               for w in (w0, w0 + (scene.width_px - 1) * pitch)]
    v_max = max(corners)
    v_min = u3            # the screen plane is U_3 from the eye: no view vector is shorter
    # V_v: U_3, V_0, W_0 and the pitch each rounded by half an LSB, the pitch stepped across the
    # screen; A: every entry rounded by half an LSB (spectral norm <= Frobenius norm).
    half_view = fm.view.lsb / 2
    dvv = half_view * math.sqrt(1 + (1 + scene.height_px) ** 2 + (1 + scene.width_px) ** 2)
    da = 3 * fm.coef.lsb / 2
    direction = (1 + da) * dvv + da * v_max + _SQRT3 * fm.vg.lsb
    vg_max = v_max + direction
    vg_min = v_min - direction
    # P = r_h_q + floor(lambda_q·V_g): r_h rounded by half an LSB, the product truncated by
    # under one LSB, per component.
    position = _SQRT3 * 1.5 * fm.pos.lsb
    eps = fm.lam.lsb      # the quotient's truncation

    def bound(c0, c1, d0):
        return SurfaceBound(c0, c1, d0, _lam_min(c0, c1, pitch, u3, v_min, v_max, direction,
                                                 position))

    surfaces = []
    for surface in scene.surfaces:
        if surface.is_plane:
            surfaces.append(bound(*_plane(fm, vg_max, position, eps)))
        else:
            surfaces.append(bound(*_sphere(fm, surface, scene.eye_position(), vg_min, vg_max,
                                           position, eps)))
    # An object's reported point is its entry face's plane unit's, and every other face's
    # quotient bounds it the same way (docs/objects.md).
    objects = bound(*_plane(fm, vg_max, position, eps)) if scene.objects else None
    return FrameBounds(direction, position, v_min, v_max, tuple(surfaces), objects)


def _plane(fm, vg_max, position, eps):
    """n·P - d = (F_q - F) + lambda_q·(n - n_q)·V_g + (the G truncation)·lambda_q - (quotient
    truncation)·G + n·(P's rounding): G's error c1 grows with lambda, the rest does not."""
    c1 = _SQRT3 * fm.coef.lsb / 2 * vg_max + fm.g.lsb
    c0 = fm.offset.lsb / 2 + position + eps * (vg_max + c1)
    return c0, c1, 0.0


def _sphere(fm, surface, eye, vg_min, vg_max, position, eps):
    """The sphere: s's error ds (u rounded, s truncated), the discriminant's error
    2·ds·s + d0 (s^2 - s_exact^2, k rounded, |V_g|^2 and k|V_g|^2 truncated), which a certain hit
    exceeds, so that the ray V_g meets the exact sphere (disc_exact >= 0). Then, with
    G_exact = s_exact + sqrt(disc_exact) >= s_exact >= sqrt(k)|V_g|, the error of G times
    sqrt(disc_exact)/G_exact is at most G_exact·eta, and the distance from the sphere is at most
    |f(lambda_q)|/R for f(lambda) = |e + lambda·V_g|^2 - R^2, whose slope at the exact root is
    2·rho·sqrt(disc_exact) and whose curvature is 2|V_g|^2."""
    g = surface.sphere_geometry(eye)
    ds = fm.s.lsb + vg_max * _SQRT3 * fm.u.lsb / 2
    dk = fm.k.lsb / 2
    dkv = dk * vg_max ** 2 + g.k * fm.v2.lsb + fm.disc.lsb
    d0 = ds * ds + dkv + 2 * fm.disc.lsb
    s_min = math.sqrt(g.k) * vg_min
    eta = 3 * ds + fm.root.lsb + (2 * ds * ds + d0) / s_min
    df = fm.offset.lsb / 2
    # The relative error of G where the hit is certain (disc >= its error bound E), for the
    # curvature term: |dG| <= ds + root LSB + sqrt(E), E <= 2·ds·s + d0.
    zeta = (ds + fm.root.lsb) / s_min + math.sqrt(2 * ds * (1 + ds / s_min) / s_min
                                                  + d0 / (s_min * s_min))
    if zeta >= 0.5:
        return math.inf, math.inf, d0
    lam_far = 2 * g.horizon / vg_min     # the nearer root is at most the tangent's length
    c_abs = (df + 2 * eps * vg_max) / s_min
    slope = 2 * g.rho / surface.radius_m
    curve = vg_max ** 2 / surface.radius_m * (lam_far * zeta + c_abs)
    c1 = slope * eta + curve * zeta
    c0 = position + slope * (eps * eta + df + 2 * eps * vg_max) + curve * (eps * zeta + c_abs)
    return c0, c1, d0


def _lam_min(c0, c1, pitch, u3, v_min, v_max, direction, position):
    """The smallest lambda at which c0 + lambda·c1 keeps both parts of the rule.

    Surface: the measure's lambda, |P - r_h|/|V_v|, is at least
    lambda_q·(1 - direction/v_min) - position/v_min. Screen: the reprojected direction is off by
    at most |V_g - A·V_v|/|V_v| plus (position + distance)/|P - r_h|, and an angle alpha moves the
    point on the screen by at most alpha·|V_v|^2/U_3."""
    if not (math.isfinite(c0) and math.isfinite(c1)):
        return math.inf
    along = 1 - direction / v_min
    per_lam = _SLACK * RULE_FOOTPRINT * pitch * along - c1
    lam_surface = (c0 + RULE_FOOTPRINT * pitch * position / v_min) / per_lam \
        if per_lam > 0 else math.inf
    per_lam = _SLACK * along * (RULE_PX * u3 * pitch / v_max - direction / along) - c1
    lam_screen = (c0 + position) / per_lam if per_lam > 0 else math.inf
    return max(lam_surface, lam_screen)

"""The colour stage's per-frame registers, and their quantization from the scene, as the host
computes them once a frame; ``golden.shading`` specifies what the hardware does with them."""

import math
from dataclasses import dataclass

import numpy as np

from .artwork import face_colours
from .footprint import C_FRAC, D_FRAC, K_BITS, S_LIMIT, STEP_COLUMNS
from .logarithm import LOG_FRAC
from .shading import (HAZE_LOG_RANGE, OFFSET_BITS, SKY_SCALE_BITS, SKY_SHIFT,
                      WEIGHT_BITS, ShadingError, sky_pre)


__all__ = ["ColourRegisters", "colour_registers", "step_register", "step_registers"]


@dataclass(frozen=True)
class ColourRegisters:
    """The colour stage's per-frame registers, as integers; colours are (r, g, b).

    Members
    -------
    lod_offset : int
        Added to L(lambda) - L(|V_y|) for the level of detail, LOG_FRAC fraction bits.
    haze_offset : int
        Added to L(lambda) for the haze table's index.
    haze_on : bool
    sky_scale : int
        Scales V_y to 256·sin(elevation), unsigned ``SKY_SCALE_BITS``.
    sky_horizon, sky_zenith, haze : tuple of 3 int
    faces : tuple of tuples of (r, g, b)
        Per object, per face (2·slab + side), its colour; an open face's is black.
    steps : tuple of tuples of 4 int
        Per surface unit, the anisotropic filter's (K_col, S_col, K_row, S_row)
        (``golden.footprint``); empty for the isotropic filter.
    """
    lod_offset: int
    haze_offset: int
    haze_on: bool
    sky_scale: int
    sky_horizon: tuple
    sky_zenith: tuple
    haze: tuple
    faces: tuple
    steps: tuple = ()


def _centre_distance(scene):
    return float(np.linalg.norm(np.asarray(scene.screen_center_m) -
                                np.asarray(scene.eye_offset_m)))


def step_register(k, formats):
    """k_a = (n·a)/F as its register pair (K, S): K = round(k_a·2**(S + C_FRAC - lam_frac)),
    S the largest shift up to S_LIMIT that keeps |K| below 2**(K_BITS - 1), K saturated
    where even S = 0 does not."""
    limit = (1 << (K_BITS - 1)) - 1
    for shift in range(S_LIMIT, -1, -1):
        value = round(k * 2.0 ** (shift + C_FRAC - formats.lam.frac_bits))
        if abs(value) <= limit:
            return value, shift
    return int(math.copysign(limit, k)), 0


def step_registers(scene, formats):
    """Per surface, (K_col, S_col, K_row, S_row): k_a for a column's step (A's third column)
    and a row's (minus its second), on the surface's plane, or on the plane that touches a
    sphere below the eye, its normal the local vertical and F minus the eye's altitude."""
    eye = scene.eye_position()
    attitude = scene.attitude()
    registers = []
    for surface in scene.surfaces:
        if surface.is_plane:
            normal = np.asarray(surface.normal)
            f = surface.d_m - float(np.dot(normal, eye))
        else:
            g = surface.sphere_geometry(eye)
            normal, f = g.u, -g.altitude
        pair = []
        for (column, _), sign in STEP_COLUMNS.values():
            # A's registers are row-major: X's register of a step is in A's row 0.
            step = sign * attitude[:, column]
            pair += step_register(float(np.dot(normal, step)) / f, formats)
        registers.append(tuple(pair))
    return tuple(registers)


def colour_registers(scene, formats, anisotropic=False):
    """Quantize the scene's shading for one frame, as the host does: for the isotropic
    filter, or for the ``anisotropic`` one.

    Raises
    ------
    ShadingError
        If the eye is so near the screen that the sky's scale overflows its register.
    """
    shading = scene.shading
    centre = _centre_distance(scene)
    texels = math.log2(scene.pixel_pitch_m / shading.texture.texel_m) - formats.lam.frac_bits
    if anisotropic:
        lod_offset = round((texels - D_FRAC) * (1 << LOG_FRAC))
    else:
        stretch = (math.log2(centre) + formats.vg.frac_bits) * 3 / 4
        lod_offset = round((texels + stretch) * (1 << LOG_FRAC))
    haze_on = shading.haze_m > 0
    haze_offset = round((math.log2(centre / shading.haze_m) - formats.lam.frac_bits -
                         HAZE_LOG_RANGE[0]) * (1 << LOG_FRAC)) if haze_on else 0
    for name, value in (("lod", lod_offset), ("haze", haze_offset)):
        if not -(1 << (OFFSET_BITS - 1)) <= value < 1 << (OFFSET_BITS - 1):
            raise ShadingError(f"shading: the {name} offset {value} does not fit its "
                               f"{OFFSET_BITS}-bit register; the pixel pitch, texel size or "
                               f"haze distance is too extreme")
    scale = 2.0 ** (SKY_SHIFT + WEIGHT_BITS + sky_pre(formats) - formats.vg.frac_bits)
    sky_scale = round(scale / centre)
    if sky_scale >= 1 << SKY_SCALE_BITS:
        raise ShadingError(f"screen.center_m: the screen, {centre:.4g} m from the eye, is too "
                           f"near for the sky's gradient register; it must be at least "
                           f"{scale / ((1 << SKY_SCALE_BITS) - 0.5):.3g} m")
    faces = []
    for obj in scene.objects:
        colours = dict(face_colours(obj))
        faces.append(tuple(tuple(int(c) for c in np.round(colours.get(f, (0.0, 0.0, 0.0))))
                           for f in range(2 * len(obj.slabs))))
    return ColourRegisters(lod_offset, haze_offset, haze_on, sky_scale, shading.sky_horizon,
                           shading.sky_zenith, shading.haze, tuple(faces),
                           step_registers(scene, formats) if anisotropic else ())

"""The colour stage's per-frame registers, and their quantization from the scene, as the host
computes them once a frame; ``golden.shading`` specifies what the hardware does with them."""

import math
from dataclasses import dataclass

import numpy as np

from .artwork import face_colours
from .shading import (HAZE_LOG_RANGE, LOG_FRAC, OFFSET_BITS, SKY_SCALE_BITS, SKY_SHIFT,
                      WEIGHT_BITS, ShadingError, sky_pre)


__all__ = ["ColourRegisters", "colour_registers"]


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
    """
    lod_offset: int
    haze_offset: int
    haze_on: bool
    sky_scale: int
    sky_horizon: tuple
    sky_zenith: tuple
    haze: tuple
    faces: tuple


def _centre_distance(scene):
    return float(np.linalg.norm(np.asarray(scene.screen_center_m) -
                                np.asarray(scene.eye_offset_m)))


def colour_registers(scene, formats):
    """Quantize the scene's shading for one frame, as the host does.

    Raises
    ------
    ShadingError
        If the eye is so near the screen that the sky's scale overflows its register.
    """
    shading = scene.shading
    centre = _centre_distance(scene)
    stretch = (math.log2(centre) + formats.vg.frac_bits) * 3 / 4
    lod_offset = round((math.log2(scene.pixel_pitch_m / shading.texture.texel_m) -
                        formats.lam.frac_bits + stretch) * (1 << LOG_FRAC))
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
                           shading.sky_zenith, shading.haze, tuple(faces))

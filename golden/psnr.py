"""How well a frame filters the texture: its PSNR against the float picture supersampled, beside
point sampling's (``golden.render``)."""

import math

import numpy as np

from .render import render_float


__all__ = ["psnr", "REFERENCE_SAMPLES", "filtering_psnr"]


def psnr(image, reference, where=None):
    """Peak signal-to-noise ratio of ``image`` against ``reference`` (both (..., 3) in
    [0, 255]), in dB, over the pixels ``where`` (all by default); inf where they are equal."""
    error = (np.asarray(image, dtype=np.float64) - reference) ** 2
    if where is not None:
        error = error[np.asarray(where, dtype=bool)]
    mse = float(np.mean(error))
    return math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


#: The rays per pixel side of the reference that filtered frames are measured against.
REFERENCE_SAMPLES = 8


def filtering_psnr(scene, image):
    """How well ``image`` (the hardware's or the fixed model's frame of ``scene``) filters the
    texture, against the float reference supersampled ``REFERENCE_SAMPLES`` x
    ``REFERENCE_SAMPLES``, beside point sampling (the float reference's one ray per pixel):
    {"filtered_db", "point_db", "gain_db"}, each over the whole frame, and the same over the
    ground where the texture is minified (the pixel's footprint lambda·pitch beyond a texel),
    where point sampling aliases ("..._minified_db"); and the reference image itself."""
    from .reference import trace_float
    reference = render_float(scene, REFERENCE_SAMPLES)
    point = render_float(scene, 1)
    frame = trace_float(scene)
    minified = frame.hit & (frame.surface < len(scene.surfaces)) & \
        (np.nan_to_num(frame.lam) * scene.pixel_pitch_m > scene.shading.texture.texel_m)
    figures = {}
    for suffix, where in (("", None), ("_minified", minified)):
        filtered, sampled = psnr(image, reference, where), psnr(point, reference, where)
        figures.update({f"filtered{suffix}_db": filtered, f"point{suffix}_db": sampled,
                        f"gain{suffix}_db": filtered - sampled})
    figures["minified_pixels"] = int(minified.sum())
    return figures, reference

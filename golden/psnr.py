"""How well a frame filters the texture: its PSNR against the float picture supersampled, beside
point sampling's (``golden.render``).

The supersampled picture is the costly part, ``REFERENCE_SAMPLES``² rays a pixel; a caller that
measures the same scene again (``cpproc sim`` run after run) gives a cache directory, where it is
kept as ``reference-<key>.npy``, the key a digest of everything the picture depends on: the
scene's geometry and timing, its shading and texture, the samples and ``REFERENCE_VERSION``.
"""

import dataclasses
import hashlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .render import point_sampled, render_float
from .shading import Texture


__all__ = ["psnr", "REFERENCE_SAMPLES", "REFERENCE_VERSION", "reference_key", "reference_image",
           "filtering_psnr"]


#: The rays per pixel side of the reference that filtered frames are measured against.
REFERENCE_SAMPLES = 8
#: The float picture's model: a change to what ``golden.render`` or ``golden.reference`` draws
#: must change it, so that no cache returns a picture of the old model.
REFERENCE_VERSION = 1


def psnr(image, reference, where=None):
    """Peak signal-to-noise ratio of ``image`` against ``reference`` (both (..., 3) in
    [0, 255]), in dB, over the pixels ``where`` (all by default); inf where they are equal."""
    error = (np.asarray(image, dtype=np.float64) - reference) ** 2
    if where is not None:
        error = error[np.asarray(where, dtype=bool)]
    mse = float(np.mean(error))
    return math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


def _canonical(value):
    """``value`` as nested tuples of exact text, equal exactly for values that draw alike: a
    float by its hex digits, an array by its type, shape and bytes, a texture by the bits the
    hardware holds (not where it was read from), a dataclass by its fields but ``source``."""
    if isinstance(value, Texture):
        texel_exp, level0 = value.key()
        return ("Texture", texel_exp, hashlib.sha256(level0).hexdigest())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__,) + tuple(
            (f.name, _canonical(getattr(value, f.name))) for f in dataclasses.fields(value)
            if f.name != "source")
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape,
                hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest())
    if isinstance(value, (tuple, list)):
        return tuple(_canonical(v) for v in value)
    if isinstance(value, float):
        return value.hex()
    if value is None or isinstance(value, (bool, int, str)):
        return value
    raise TypeError(f"no canonical form for a {type(value).__name__}: {value!r}")


def reference_key(scene, samples=REFERENCE_SAMPLES):
    """The digest that names the float picture of ``scene`` at ``samples``² rays a pixel: a
    hex string, equal exactly when the scene (but its source), the samples and
    ``REFERENCE_VERSION`` are."""
    text = repr((REFERENCE_VERSION, samples, _canonical(scene)))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def reference_image(scene, samples=REFERENCE_SAMPLES, *, cache_dir=None, progress=None):
    """``golden.render.render_float(scene, samples)``, read from ``cache_dir`` where it was
    written before, else drawn and written there.

    Parameters
    ----------
    scene : golden.scene.Scene
    samples : int
    cache_dir : path-like or None
        The cache's directory, made if missing; None draws the picture every time.
    progress : callable or None
        ``progress(done, total)`` in pixels, as ``render_float`` calls it; once, with every
        pixel done, when the picture is read from the cache.
    """
    path = None if cache_dir is None else \
        Path(cache_dir) / f"reference-{reference_key(scene, samples)}.npy"
    if path is not None and path.is_file():
        image = np.load(path, allow_pickle=False)
        if progress is not None:
            pixels = scene.width_px * scene.height_px
            progress(pixels, pixels)
        return image
    image = render_float(scene, samples, progress=progress)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        # Written whole and then renamed: a reader never sees half a picture.
        fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=".reference-", suffix=".npy")
        try:
            with os.fdopen(fd, "wb") as file:
                np.save(file, image, allow_pickle=False)
            os.replace(temporary, path)
        except BaseException:
            os.unlink(temporary)
            raise
    return image


def filtering_psnr(scene, image, *, cache_dir=None, progress=None):
    """How well ``image`` (the hardware's or the fixed model's frame of ``scene``) filters the
    texture, against the float picture supersampled ``REFERENCE_SAMPLES`` x
    ``REFERENCE_SAMPLES`` (:func:`reference_image`), beside point sampling (the float
    picture's one ray per pixel, ``golden.render.point_sampled``).

    Returns {"filtered_db", "point_db", "gain_db"}, each over the whole frame, the same over
    the ground where the texture is minified (the pixel's footprint lambda·pitch beyond a
    texel), where point sampling aliases ("..._minified_db"), and "minified_pixels"; and the
    reference picture itself.

    Parameters
    ----------
    scene : golden.scene.Scene
    image : array (height, width, 3)
    cache_dir : path-like or None
        Where the reference is kept between calls (:func:`reference_image`); None: nowhere.
    progress : callable or None
        ``progress(done, total)``, the reference's pixels drawn of all its pixels.
    """
    reference = reference_image(scene, cache_dir=cache_dir, progress=progress)
    # The point-sampled picture's rays are the pixels' centres: their frame says where the
    # texture is minified.
    point, frame = point_sampled(scene)
    minified = frame.hit & (frame.surface < len(scene.surfaces)) & \
        (np.nan_to_num(frame.lam) * scene.pixel_pitch_m > scene.shading.texture.texel_m)
    figures = {}
    for suffix, where in (("", None), ("_minified", minified)):
        filtered, sampled = psnr(image, reference, where), psnr(point, reference, where)
        figures.update({f"filtered{suffix}_db": filtered, f"point{suffix}_db": sampled,
                        f"gain{suffix}_db": filtered - sampled})
    figures["minified_pixels"] = int(minified.sum())
    return figures, reference

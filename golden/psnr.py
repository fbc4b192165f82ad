"""How well a frame filters the texture: its PSNR against the float picture supersampled, beside
point sampling's (``golden.render``), over the ground and by the length of the pixels'
footprints on it (docs/colour.md § The measure).

The supersampled picture is the costly part, samples² rays a pixel; a caller that measures the
same scene again (``cpproc sim`` run after run) gives a cache directory, where it is kept as
``reference-<key>.npz``, the key a digest of everything the picture depends on: the scene's
geometry and timing, its shading and texture, the samples and ``REFERENCE_VERSION``.
"""

import dataclasses
import hashlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .reference import footprint, pixel_views
from .render import point_sampled, render_reference
from .shading import Texture


__all__ = ["psnr", "REFERENCE_SAMPLES", "REFERENCE_VERSION", "FOOTPRINT_BINS", "bin_names",
           "reference_key", "reference_file", "reference_image", "footprint_texels", "sharpness",
           "filtering_psnr"]


#: The rays per pixel side of the reference that ``cpproc sim`` measures its frames against.
REFERENCE_SAMPLES = 8
#: The float picture's model: a change to what ``golden.render`` or ``golden.reference`` draws,
#: or to what the cache holds, must change it, so that no cache returns a picture of the old.
REFERENCE_VERSION = 2
#: The footprint lengths, in level-0 texels, between the bins the ground is measured in.
FOOTPRINT_BINS = (1, 4, 16)


def bin_names():
    """The bins' names, shortest footprints first: "under 1", "1-4", "4-16", "over 16"."""
    edges = FOOTPRINT_BINS
    return ([f"under {edges[0]:g}"] + [f"{a:g}-{b:g}" for a, b in zip(edges, edges[1:])] +
            [f"over {edges[-1]:g}"])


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


def reference_file(cache_dir, scene, samples=REFERENCE_SAMPLES):
    """Where :func:`reference_image` keeps the picture of ``scene`` in ``cache_dir``."""
    return Path(cache_dir) / f"reference-{reference_key(scene, samples)}.npz"


def reference_image(scene, samples=REFERENCE_SAMPLES, *, cache_dir=None, progress=None):
    """``golden.render.render_reference(scene, samples)``, (image, ground), read from
    ``cache_dir`` where it was written before, else drawn and written there.

    Parameters
    ----------
    scene : golden.scene.Scene
    samples : int
    cache_dir : path-like or None
        The cache's directory, made if missing; None draws the picture every time.
    progress : callable or None
        ``progress(done, total)`` in pixels, as ``render_reference`` calls it; once, with every
        pixel done, when the picture is read from the cache.
    """
    path = None if cache_dir is None else reference_file(cache_dir, scene, samples)
    if path is not None and path.is_file():
        with np.load(path, allow_pickle=False) as data:
            image, ground = data["image"], data["ground"]
        if progress is not None:
            pixels = scene.width_px * scene.height_px
            progress(pixels, pixels)
        return image, ground
    image, ground = render_reference(scene, samples, progress=progress)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        # Written whole and then renamed: a reader never sees half a picture.
        fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=".reference-", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as file:
                np.savez(file, image=image, ground=ground)
            os.replace(temporary, path)
        except BaseException:
            os.unlink(temporary)
            raise
    return image, ground


def footprint_texels(scene, frame):
    """The length of each pixel's footprint on the surface its centre ray meets, in texels of
    the texture's level 0: the larger singular value of ``golden.reference.footprint``'s
    Jacobian over texel_m, so the long axis of the ellipse that a circle one pixel across maps
    to. NaN where the centre ray meets no surface. ``frame`` is the centre rays'
    (``golden.reference.trace_float``)."""
    j = footprint(scene, frame) / scene.shading.texture.texel_m
    total = np.sum(j * j, axis=(-2, -1))
    det = j[..., 0, 0] * j[..., 1, 1] - j[..., 0, 1] * j[..., 1, 0]
    return np.sqrt((total + np.sqrt(np.maximum(total * total - 4 * det * det, 0.0))) / 2)


def sharpness(image, reference, where):
    """The across-view sharpness of ``image`` against ``reference`` over the pixels ``where``:
    the energy of the differences between neighbours along each row (summed over the
    channels), over the pairs whose pixels are both in ``where``, as a fraction of the
    reference's. None where no pair is."""
    pairs = where[:, 1:] & where[:, :-1]
    if not pairs.any():
        return None

    def energy(picture):
        step = np.diff(np.asarray(picture, dtype=np.float64), axis=1)
        return float(np.sum(step[pairs] ** 2))
    truth = energy(reference)
    return None if truth == 0 else energy(image) / truth


def filtering_psnr(scene, image, *, samples=REFERENCE_SAMPLES, cache_dir=None,
                   progress=None):
    """How well ``image`` (the hardware's or the fixed model's frame of ``scene``) filters the
    texture, against the float picture supersampled ``samples`` x ``samples``
    (:func:`reference_image`), beside point sampling (the float picture's one ray per pixel,
    ``golden.render.point_sampled``), on the same pixels (docs/colour.md § The measure).

    The pixels counted are the ground's: those every one of whose reference rays meets a
    surface. Returns (figures, reference image), the figures a dict:
    - "samples", "ground_pixels";
    - "filtered_db", "point_db", "gain_db": over the ground;
    - "bins": per bin of :data:`FOOTPRINT_BINS` (:func:`footprint_texels` of the centre ray),
      {"texels": its name, "pixels", "filtered_db", "point_db", "gain_db"}, the figures None
      where the bin has no pixel;
    - "sharpness": {"near": ..., "far": ...}, the ground's half nearer the eye and the farther
      (split at the median distance lambda·|V| of its pixels), each {"filtered": ...,
      "point": ...}, :func:`sharpness` against the reference.

    Parameters
    ----------
    scene : golden.scene.Scene
    image : array (height, width, 3)
    samples : int
        The reference's rays a pixel's side.
    cache_dir : path-like or None
        Where the reference is kept between calls (:func:`reference_image`); None: nowhere.
    progress : callable or None
        ``progress(done, total)``, the reference's pixels drawn of all its pixels.
    """
    reference, ground = reference_image(scene, samples, cache_dir=cache_dir, progress=progress)
    point, frame = point_sampled(scene)
    ground = ground & frame.hit & (frame.surface < len(scene.surfaces))
    length = footprint_texels(scene, frame)

    def measure(where):
        if not where.any():
            return {"filtered_db": None, "point_db": None, "gain_db": None}
        filtered, sampled = psnr(image, reference, where), psnr(point, reference, where)
        return {"filtered_db": filtered, "point_db": sampled, "gain_db": filtered - sampled}

    figures = {"samples": samples, "ground_pixels": int(ground.sum())} | measure(ground)
    edges = (0.0,) + FOOTPRINT_BINS + (math.inf,)
    figures["bins"] = []
    for name, low, high in zip(bin_names(), edges, edges[1:]):
        where = ground & (length >= low) & (length < high)
        figures["bins"].append({"texels": name, "pixels": int(where.sum())} | measure(where))
    distance = np.where(ground, frame.lam * np.linalg.norm(pixel_views(scene), axis=-1),
                        np.nan)
    middle = np.nanmedian(distance) if ground.any() else 0.0
    figures["sharpness"] = {}
    for half, where in (("near", ground & (distance <= middle)),
                        ("far", ground & (distance > middle))):
        figures["sharpness"][half] = {"filtered": sharpness(image, reference, where),
                                      "point": sharpness(point, reference, where)}
    return figures, reference

"""The float picture: the colours that the colour stage approximates, in float64, on the float
reference's rays (``golden.reference``).

A ray that meets a surface shows the nearest texel of the texture's level 0, one that meets an
object its face's colour (``golden.artwork.face_colours``), each hazed by exactly
1 - exp(-distance / haze_m); a ray that meets nothing shows the sky, from the horizon's colour to
the zenith's by sin(elevation). A pixel is the mean of samples x samples rays on a regular grid
across it: one sample is point sampling, ``golden.psnr.REFERENCE_SAMPLES`` the measure of the
filtered frames.
"""

import numpy as np

from .artwork import face_colours
from .frame import Frame
from .reference import trace_rays


__all__ = ["sample_views", "ray_colours", "hazed", "render_float", "render_reference",
           "point_sampled"]


def sample_views(scene, rows, cols, samples):
    """V_g, in the g-system, of the samples x samples rays through each pixel of ``rows`` x
    ``cols``: shape (len(rows), len(cols), samples, samples, 3), the rays of a pixel across
    its columns (axis 3) and down its rows (axis 2)."""
    offsets = ((np.arange(samples) + 0.5) / samples - 0.5) * scene.pixel_pitch_m
    centre = scene.view_vectors(rows, cols)[:, :, None, None, :]
    vv = np.empty(centre.shape[:2] + (samples, samples, 3))
    vv[..., 0] = centre[..., 0]
    vv[..., 1] = centre[..., 1] - offsets[:, None]
    vv[..., 2] = centre[..., 2] + offsets[None, :]
    # One product a row of pixels, as trace_float's, not one a pixel.
    return (vv.reshape(len(rows), -1, 3) @ scene.attitude().T).reshape(vv.shape)


def ray_colours(scene, view, frame):
    """The colour of each of the rays ``view`` (shape (..., 3)) that ``frame`` traced
    (``golden.reference.trace_rays``): shape (3, ...), red, green and blue in [0, 255]."""
    shading, texture = scene.shading, scene.shading.texture
    surfaces = len(scene.surfaces)
    n = texture.size
    on = frame.hit & (frame.surface < surfaces)

    def texel(coordinate):
        # n is a power of two: the mask is the coordinate modulo n, negative ones too.
        return np.floor(np.where(on, coordinate, 0.0) / texture.texel_m).astype(np.int64) & \
            (n - 1)
    index = texel(frame.z) * n + texel(frame.x)
    # Channel by channel: a pass over interleaved channels has an inner loop of three.
    planes = np.ascontiguousarray(texture.levels[0].reshape(-1, 3).T)
    colour = [np.where(on, np.take(plane, index), 0.0) for plane in planes]
    for k, obj in enumerate(scene.objects):
        for face, rgb in face_colours(obj):
            mask = frame.hit & (frame.surface == surfaces + k) & (frame.face == face)
            colour = [np.where(mask, c, plane) for c, plane in zip(rgb, colour)]
    colour = hazed(scene, colour, view, np.where(frame.hit, frame.lam, 0.0))
    norm = _norm(view)
    w = np.clip(view[..., 1] / norm, 0.0, 1.0)
    return np.stack([np.where(frame.hit, plane, horizon + (zenith - horizon) * w)
                     for plane, horizon, zenith in zip(colour, shading.sky_horizon,
                                                       shading.sky_zenith)])


def _norm(view):
    return np.sqrt(view[..., 0] * view[..., 0] + view[..., 1] * view[..., 1] +
                   view[..., 2] * view[..., 2])


def hazed(scene, colour, view, lam):
    """The colours ``colour`` (red, green and blue planes, each of ``lam``'s shape) of the
    points lambda·``view`` from the eye, blended towards the scene's haze by exactly
    1 - exp(-distance/haze_m); as they are where the haze is off."""
    shading = scene.shading
    if shading.haze_m <= 0:
        return colour
    h = 1 - np.exp(-(lam * _norm(view)) / shading.haze_m)
    return [plane + (haze - plane) * h for haze, plane in zip(shading.haze, colour)]


def render_float(scene, samples=1, *, tile_rays=1 << 14, progress=None):
    """The float picture of ``scene``, samples x samples rays a pixel: (height, width, 3)
    float64 in [0, 255]. The picture of :func:`render_reference`, which takes the same
    arguments."""
    return render_reference(scene, samples, tile_rays=tile_rays, progress=progress)[0]


def render_reference(scene, samples=1, *, tile_rays=1 << 14, progress=None):
    """The float picture of ``scene``, samples x samples rays a pixel, and where it is ground:
    (image, ground), image (height, width, 3) float64 in [0, 255], ground (height, width) bool,
    true where every ray of the pixel meets a surface (not an object, not the sky).

    The rays are traced and coloured a tile of pixels at a time, fewer than ``tile_rays``
    rays: whole rows where they fit, else equal parts of a row. The default keeps a tile's
    float64 arrays below 128 KiB, glibc's threshold for mapping memory afresh from the system:
    above it every array is faulted in again page by page, which doubles the time. A tile's
    size changes a pixel by float64 rounding at most: the linear algebra library may order a
    product's terms by the size of the matrices.

    Parameters
    ----------
    scene : golden.scene.Scene
    samples : int
        Rays a pixel's side, at least 1.
    tile_rays : int
        The bound on a tile's rays; a tile holds at least one pixel.
    progress : callable or None
        Called as ``progress(done, total)`` after each tile, with the pixels drawn and the
        picture's.

    Raises
    ------
    ValueError
        If ``samples`` is not a positive integer.
    """
    if not isinstance(samples, int) or samples < 1:
        raise ValueError(f"the samples a pixel's side must be a positive integer, "
                         f"not {samples!r}")
    height, width = scene.height_px, scene.width_px
    image = np.empty((height, width, 3))
    ground = np.empty((height, width), dtype=bool)
    row_rays = width * samples * samples
    if row_rays < tile_rays:
        band = (tile_rays - 1) // row_rays
        tiles = [(np.arange(r, min(height, r + band)), np.arange(width))
                 for r in range(0, height, band)]
    else:
        part = -(-width // (row_rays // tile_rays + 1))
        tiles = [(np.arange(r, r + 1), np.arange(c, min(width, c + part)))
                 for r in range(height) for c in range(0, width, part)]
    done = 0
    for rows, cols in tiles:
        pixels, frame = _pixels(scene, rows, cols, samples)
        image[rows[:, None], cols] = pixels
        on = frame.hit & (frame.surface < len(scene.surfaces))
        ground[rows[:, None], cols] = on.reshape(len(rows), len(cols), -1).all(axis=-1)
        done += len(rows) * len(cols)
        if progress is not None:
            progress(done, height * width)
    return image, ground


def point_sampled(scene):
    """``render_float(scene, 1)``, and the frame of its rays, one through each pixel's centre:
    ``golden.reference.trace_float``'s frame, from the same trace."""
    image, frame = _pixels(scene, np.arange(scene.height_px), np.arange(scene.width_px), 1)
    return image, Frame(**{name: getattr(frame, name).reshape(image.shape[:2])
                           for name in Frame.FIELDS})


def _pixels(scene, rows, cols, samples):
    """The pixels of ``rows`` x ``cols``, (len(rows), len(cols), 3), and the frame of their
    rays, shape (len(rows), len(cols)·samples²)."""
    views = sample_views(scene, rows, cols, samples)
    # The rays of a row in one array, as trace_float lays out a row's pixels: each product
    # over a row, not over each pixel's few rays, is faster and for one sample the same bits.
    view = views.reshape(len(rows), -1, 3)
    frame = trace_rays(scene, view)
    colour = ray_colours(scene, view, frame).reshape((3,) + views.shape[:-1])
    return np.moveaxis(colour.mean(axis=(-2, -1)), 0, -1), frame

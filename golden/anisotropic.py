"""The anisotropic filter that the colour stage is to have (issue 22), in float64: the design
that its fixed-point form will follow, which ``make pictures`` measures beside the hardware's
trilinear filter. No processor draws it yet (docs/colour.md § Anisotropic filtering, the
design).

Per pixel on a surface, with J the Jacobian of its footprint in level-0 texels
(``golden.reference.footprint`` over texel_m), its columns the steps of a column and of a row:

1. The major axis u is J's longer column and w the other; major = |u|, minor = |det J|/major
   (the footprint's area over its length).
2. n taps, the fewest powers of two that cut the footprint into pieces no longer than they
   are wide: n = min(taps, 2**ceil(log2(major/minor))), at least 1.
3. The level of detail log2(max(minor, major/n)), clamped to the texture's levels.
4. Tap i of n at the pixel's point plus u·(2i + 1 - n)/(2n): the centres of n equal pieces of
   the major axis. Each is a trilinear sample at that level; below it, at level 0, each axis's
   bilinear weight is that of a box as wide as the piece's extent along the axis,
   |u_axis|/n + |w_axis|, over the texels' edges: where the piece is under a texel wide, the
   texels' edges stay sharp (``golden.shading.sharpen`` is the same box for a square
   footprint of 2**-m texels).
5. The pixel's colour is the taps' mean.
"""

import numpy as np

from .reference import footprint, pixel_views
from .render import hazed, point_sampled


__all__ = ["bilinear_float", "trilinear_float", "filtered_float", "anisotropic_float"]


def bilinear_float(level, x, z, extent=None):
    """Bilinear samples of ``level`` (n, n, 3) at (x, z) in its texels, texel (i, j) centred
    at (i + 1/2, j + 1/2), tiled: shape x.shape + (3,). With ``extent`` ((ex, ez), each as
    x), each axis's weight of the second texel is a box of that width's, clamp((f - 1/2)/e +
    1/2, 0, 1), where e is under 1."""
    n = level.shape[0]
    sx, sz = np.asarray(x, dtype=np.float64) - 0.5, np.asarray(z, dtype=np.float64) - 0.5
    i0, j0 = np.floor(sx).astype(np.int64), np.floor(sz).astype(np.int64)
    fx, fz = sx - i0, sz - j0
    if extent is not None:
        ex, ez = (np.clip(e, 1e-9, 1.0) for e in extent)
        fx, fz = np.clip((fx - 0.5) / ex + 0.5, 0, 1), np.clip((fz - 0.5) / ez + 0.5, 0, 1)
    texels = level.astype(np.float64)
    i0, j0 = i0 % n, j0 % n
    i1, j1 = (i0 + 1) % n, (j0 + 1) % n
    fx, fz = fx[..., None], fz[..., None]
    top = texels[j0, i0] * (1 - fx) + texels[j0, i1] * fx
    bottom = texels[j1, i0] * (1 - fx) + texels[j1, i1] * fx
    return top * (1 - fz) + bottom * fz


def trilinear_float(texture, x, z, lod, extent=None):
    """Trilinear samples of ``texture`` at (x, z) in level 0's texels and the level of detail
    ``lod``, clamped to [0, its last level]; ``extent`` is level 0's boxes
    (:func:`bilinear_float`)."""
    top = len(texture.levels) - 1
    lod = np.clip(np.asarray(lod, dtype=np.float64), 0, top)
    d = np.minimum(np.floor(lod).astype(np.int64), top)
    t = (lod - d)[..., None]
    colour = np.zeros(np.shape(x) + (3,))
    for level in range(top + 1):
        for k, weight in ((d == level, 1 - t), (np.minimum(d + 1, top) == level, t)):
            if not k.any():
                continue
            box = None if extent is None or level > 0 else tuple(e[k] for e in extent)
            colour[k] += weight[k] * bilinear_float(texture.levels[level], x[k] / 2 ** level,
                                                    z[k] / 2 ** level, box)
    return colour


def filtered_float(texture, x, z, jacobian, taps):
    """Steps 1 to 5 of the module's filter: the colours (..., 3) at (x, z) in level 0's texels
    of footprints ``jacobian`` (..., 2, 2) in texels, [..., axis, step], with at most ``taps``
    taps, a power of two."""
    x, z, j = (np.asarray(a, dtype=np.float64) for a in (x, z, jacobian))
    lengths = np.hypot(j[..., 0, :], j[..., 1, :])
    longer = np.argmax(lengths, axis=-1)[..., None, None]
    u = np.take_along_axis(j, np.broadcast_to(longer, j.shape[:-1] + (1,)), axis=-1)[..., 0]
    w = np.take_along_axis(j, np.broadcast_to(1 - longer, j.shape[:-1] + (1,)), axis=-1)[..., 0]
    major = np.max(lengths, axis=-1)
    det = np.abs(j[..., 0, 0] * j[..., 1, 1] - j[..., 0, 1] * j[..., 1, 0])
    minor = det / np.maximum(major, 1e-300)
    with np.errstate(divide="ignore"):
        ratio = np.log2(np.maximum(major, 1e-300) / np.maximum(minor, 1e-300))
    n = np.minimum(taps, 2.0 ** np.ceil(np.maximum(ratio, 0)))
    with np.errstate(divide="ignore"):
        lod = np.log2(np.maximum(minor, major / n))
    extent = tuple(np.abs(u[..., a]) / n + np.abs(w[..., a]) for a in (0, 1))
    colour = np.zeros(x.shape + (3,))
    for i in range(taps):
        # Tap i of n for i < n; a design of ``taps`` taps a pixel serves fewer by repeating.
        share = ((2 * (i % n) + 1 - n) / (2 * n))
        colour += trilinear_float(texture, x + share * u[..., 0], z + share * u[..., 1], lod,
                                  extent)
    return colour / taps


def anisotropic_float(scene, taps=8):
    """The float picture of ``scene`` with the filter of ``taps`` taps on its surfaces: the
    point-sampled picture (``golden.render.point_sampled``) whose pixels on a surface show
    :func:`filtered_float` at their centre ray's point, hazed as the float picture hazes,
    (height, width, 3) float64."""
    image, frame = point_sampled(scene)
    texture = scene.shading.texture
    on = frame.hit & (frame.surface < len(scene.surfaces))
    jacobian = footprint(scene, frame)[on] / texture.texel_m
    colour = filtered_float(texture, frame.x[on] / texture.texel_m,
                            frame.z[on] / texture.texel_m, jacobian, taps)
    view = pixel_views(scene)[on]
    image[on] = np.stack(hazed(scene, list(np.moveaxis(colour, -1, 0)), view, frame.lam[on]),
                         axis=-1)
    return image

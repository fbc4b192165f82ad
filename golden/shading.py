"""The colour stage: what colour the hardware gives every pixel, bit for bit.

The texture is one square RGB image, a power of two on a side, tiled over the ground: texel
(i, j) covers X in [i, i + 1)·texel_m and Z in [j, j + 1)·texel_m, modulo the size (the
image's column is i, its row j). ``texel_m`` is 2**texel_exp metres. Its mip levels halve the
side down to 2 x 2, each texel the rounded mean of four: (a + b + c + d + 2) >> 2 per channel.
Every surface is textured by its hit point's (X, Z); an object's face has a colour of its own.

Per pixel, in integers (``LOG_FRAC`` fraction bits on every logarithm, ``WEIGHT_BITS`` on the
bilinear weights and blends):

1. log2 by a table: L(x) = e·2**LOG_FRAC + LOG_TABLE[k], e = floor(log2 x) and k the
   ``LOG_MANTISSA_BITS`` bits after x's leading one; L(0) = 0. Within 1/32 of log2 x.
2. The level of detail: lod = L(lambda) - (L(|V_y|) - (L(|V_y|) >> 2)) + ``lod_offset``, log2
   of the footprint lambda·pitch in texels, stretched by the grazing angle's stretch over level
   ground, |V|/|V_y| (|V| taken as the centre ray's), to the power 3/4: between the footprint's
   area (1/2), which aliases along the ray, and its long axis (1), which blurs across it. Clamped to
   [0, (levels - 1)·2**LOG_FRAC]: the level d is its integer part, the trilinear weight t its
   fraction. Below level 0 the texture is magnified by 2**m, m = min(-lod >> LOG_FRAC,
   ``MAGNIFY_LIMIT``).
3. At level d (n = size >> d texels a side): s = (x >> (pos_frac + texel_exp - WEIGHT_BITS + d))
   - 2**(WEIGHT_BITS - 1), the texel coordinate less half a texel; i0 = (s >> WEIGHT_BITS) mod n,
   i1 = (i0 + 1) mod n, the weight f = :func:`sharpen`(s mod 2**WEIGHT_BITS, m), which is the
   plain bilinear weight unless magnified, and there the texels' edges as a pixel's box
   filter sees them; the same for z. Bilinear:
   lerp(lerp(T[j0][i0], T[j0][i1], fx), lerp(T[j1][i0], T[j1][i1], fx), fz), where
   lerp(a, b, w) = a + (((b - a)·w + 2**(bits - 1)) >> bits) per channel, bits = WEIGHT_BITS.
4. Trilinear: lerp of levels d and d + 1 by t, bits = LOG_FRAC (t = 0 at the last level).
5. Haze: h = HAZE_TABLE[clamp(L(lambda) + haze_offset, 0, HAZE_ENTRIES - 1)] (0 when haze is
   off), the table of 256·(1 - exp(-distance/haze_m)) over log2(distance/haze_m) in
   ``HAZE_LOG_RANGE``; the colour becomes lerp(colour, haze, h).
6. The sky: w = clamp(((V_y >> sky_pre)·sky_scale) >> SKY_SHIFT, 0, 256), about
   256·sin(elevation), and the colour lerp(horizon, zenith, w); sky_pre = vg's width less
   ``SKY_VY_BITS``, so that the product is one 18 x 18 multiplier's.

A hit shows its hazed colour (the texture on a surface, the face's colour on an object), a pixel
out of range the haze colour, and the sky its gradient.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


__all__ = ["WEIGHT_BITS", "LOG_FRAC", "HAZE_LOG_RANGE", "HAZE_ENTRIES", "HAZE_TABLE", "SKY_SHIFT",
           "SKY_SCALE_BITS", "SKY_VY_BITS", "OFFSET_BITS", "sky_pre", "TEXTURE_SIZES",
           "TEXEL_EXPONENTS", "COLOUR_FIELDS", "Texture", "Shading", "ShadingError",
           "ColourRegisters", "colour_registers", "log2_fixed", "lerp", "default_texture_image",
           "shade", "face_colours", "OBJECT_COLOURS", "SUN", "render_float", "psnr",
           "REFERENCE_SAMPLES", "filtering_psnr", "LOG_MANTISSA_BITS", "LOG_TABLE",
           "MAGNIFY_LIMIT", "sharpen"]


WEIGHT_BITS = 8
LOG_FRAC = 5
#: The bits after a logarithm's leading one that its fraction's table reads.
LOG_MANTISSA_BITS = 6
#: log2(1 + m) for the middle of each of those bins, LOG_FRAC bits, at most 2**LOG_FRAC - 1.
LOG_TABLE = tuple(min((1 << LOG_FRAC) - 1,
                      round((1 << LOG_FRAC) * math.log2(1 + (k + 0.5) / (1 << LOG_MANTISSA_BITS))))
                  for k in range(1 << LOG_MANTISSA_BITS))
#: The most octaves of magnification the weights are sharpened for.
MAGNIFY_LIMIT = 7
#: log2(distance / haze_m) from the first entry of the haze table to beyond its last.
HAZE_LOG_RANGE = (-9, 3)
HAZE_ENTRIES = (HAZE_LOG_RANGE[1] - HAZE_LOG_RANGE[0]) << LOG_FRAC
#: 256·(1 - exp(-distance / haze_m)) at the middle of each entry's interval, rounded.
HAZE_TABLE = tuple(
    round(256 * (1 - math.exp(-2.0 ** (HAZE_LOG_RANGE[0] + (i + 0.5) / (1 << LOG_FRAC)))))
    for i in range(HAZE_ENTRIES))
SKY_SHIFT = 18
SKY_SCALE_BITS = 17
#: Width of the signed lod and haze offsets.
OFFSET_BITS = 14
#: V_y's bits that the sky's gradient multiplies.
SKY_VY_BITS = 18
#: The sides a texture may have: a 256 x 256 texture and its levels take 144 of the
#: ECP5-85k's 208 block RAMs.
TEXTURE_SIZES = (4, 8, 16, 32, 64, 128, 256)
#: texel_m = 2**e for these e: the coordinate's shift must stay right of WEIGHT_BITS.
TEXEL_EXPONENTS = range(-4, 9)
#: The colour stage's output fields.
COLOUR_FIELDS = ("r", "g", "b")

#: Objects by kind, and towards the sun: a face's colour is its kind's, lit by its normal.
OBJECT_COLOURS = {"facet": (95, 95, 100), "box": (205, 130, 95), "solid": (105, 135, 75)}
SUN = np.array([-0.6, 0.7, 0.35]) / np.linalg.norm([-0.6, 0.7, 0.35])


class ShadingError(ValueError):
    """A texture or shading value the colour stage cannot hold."""


def _mip(level):
    q = level.astype(np.int64)
    total = q[0::2, 0::2] + q[1::2, 0::2] + q[0::2, 1::2] + q[1::2, 1::2]
    return ((total + 2) >> 2).astype(np.uint8)


@dataclass(frozen=True, eq=False)
class Texture:
    """A texture and its mip levels as the hardware holds them.

    Parameters
    ----------
    image : ndarray (n, n, 3) uint8
        Level 0, n one of ``TEXTURE_SIZES``.
    texel_exp : int
        texel_m = 2**texel_exp, one of ``TEXEL_EXPONENTS``.
    source : str
        Where the image came from, for messages.

    Raises
    ------
    ShadingError
    """
    image: np.ndarray
    texel_exp: int
    source: str = "<built-in>"

    def __post_init__(self):
        image = np.asarray(self.image)
        if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] != image.shape[1] \
                or image.shape[0] not in TEXTURE_SIZES:
            raise ShadingError(f"{self.source}: a texture of {'x'.join(map(str, image.shape[:2]))}"
                               f" texels; it must be square, a power of two from "
                               f"{TEXTURE_SIZES[0]} to {TEXTURE_SIZES[-1]} on a side")
        if self.texel_exp not in TEXEL_EXPONENTS:
            raise ShadingError(f"texel exponent {self.texel_exp!r}: must be in "
                               f"[{TEXEL_EXPONENTS[0]}, {TEXEL_EXPONENTS[-1]}]")
        levels = [image.astype(np.uint8)]
        while levels[-1].shape[0] > 2:
            levels.append(_mip(levels[-1]))
        object.__setattr__(self, "levels", tuple(levels))

    @property
    def size(self):
        return self.levels[0].shape[0]

    @property
    def size_bits(self):
        return self.size.bit_length() - 1

    @property
    def texel_m(self):
        return 2.0 ** self.texel_exp

    def key(self):
        """Equal for textures the hardware holds alike."""
        return (self.texel_exp, self.levels[0].tobytes())

    def __eq__(self, other):
        return isinstance(other, Texture) and self.key() == other.key()

    def __hash__(self):
        return hash(self.key())


def default_texture_image(size=256):
    """The built-in texture: fields in stripes of crops between roads, and a runway along X
    through the origin with its centreline, edge lines and threshold bars (texel (0, 0) is the
    origin's; with 4 m texels, 44 m wide and 800 m long, repeated every 1024 m as the texture
    tiles)."""
    i = np.arange(size)
    col, row = np.meshgrid(i, i)
    # Fields: a 4 x 4 grid of blocks, each with its own crop and furrow direction.
    block = size // 4
    field = (row // block) * 4 + (col // block)
    crops = np.array([[96, 140, 60], [150, 140, 80], [70, 110, 50], [130, 160, 70],
                      [160, 120, 80], [90, 130, 70], [120, 150, 60], [110, 100, 60]])
    rgb = crops[(field * 5) % len(crops)].astype(np.int64)
    furrows = np.where(field % 2 == 0, col, row)
    furrow = (furrows // max(1, size // 128)) % 2
    rgb = rgb - 25 * furrow[..., None]
    # Roads on the blocks' edges, 2 texels wide.
    road = ((row % block) < 2) | ((col % block) < 2)
    rgb[road] = (120, 118, 112)
    # The runway: 11 texels wide centred on row 0 (wrapping), columns -100..99.
    half_w, half_l = size * 11 // 512, size * 100 // 256
    across = (row + size // 2) % size - size // 2
    along = (col + size // 2) % size - size // 2
    runway = (np.abs(across) <= half_w) & (along >= -half_l) & (along < half_l)
    rgb[runway] = (70, 70, 74)
    white = (255, 255, 250)
    rgb[runway & (np.abs(across) == half_w)] = white
    rgb[runway & (across == 0) & ((along // 6) % 2 == 0) & (np.abs(along) < half_l - 12)] = white
    bars = runway & (np.abs(across) < half_w - 1) & (across % 2 == 0) & \
        ((along < -half_l + 6) | (along >= half_l - 6))
    rgb[bars] = white
    return np.clip(rgb, 0, 255).astype(np.uint8)


def _colour(value, field):
    if not isinstance(value, list) or len(value) != 3 or any(
            isinstance(c, bool) or not isinstance(c, int) or not 0 <= c <= 255 for c in value):
        raise ShadingError(f"{field} = {value!r}: must be 3 integers, red, green and blue, each "
                           f"0 to 255")
    return tuple(value)


@dataclass(frozen=True)
class Shading:
    """How the scene is coloured: the ``[shading]`` table (``docs/scene.md``)."""
    texture: Texture
    haze_m: float = 12000.0
    sky_horizon: tuple = (175, 200, 230)
    sky_zenith: tuple = (60, 100, 180)
    haze: tuple = (195, 205, 215)

    @classmethod
    def default(cls):
        return cls(Texture(default_texture_image(), 2))

    @classmethod
    def parse(cls, fields, base):
        """From a scene's ``[shading]`` table (``golden.scene._Fields``); ``base`` the directory
        that a relative texture path is taken from."""
        texel = fields.number("texel_m", f"must be a power of two from "
                                         f"{2.0 ** TEXEL_EXPONENTS[0]:g} to "
                                         f"{2.0 ** TEXEL_EXPONENTS[-1]:g} metres",
                              2.0 ** TEXEL_EXPONENTS[0], 2.0 ** TEXEL_EXPONENTS[-1]) \
            if fields.has("texel_m") else 4.0
        exp = math.frexp(texel)[1] - 1
        if texel != 2.0 ** exp:
            raise ShadingError(f"{fields.name('texel_m')} = {texel!r}: must be a power of two "
                               f"from {2.0 ** TEXEL_EXPONENTS[0]:g} to "
                               f"{2.0 ** TEXEL_EXPONENTS[-1]:g} metres (the hardware shifts "
                               f"X and Z by it)")
        if fields.has("texture"):
            path = fields.raw("texture", "must be the path of a PNG image")
            if not isinstance(path, str) or not path:
                raise ShadingError(f"{fields.name('texture')} = {path!r}: must be the path of a "
                                   f"PNG image")
            texture = Texture(_read_png(Path(base) / path, fields.name("texture")), exp,
                              str(path))
        else:
            texture = Texture(default_texture_image(), exp)
        haze_m = fields.number("haze_m", "must be 0 (no haze) or a finite number of metres "
                                         "from 1 to 1e6", 0.0, 1e6) \
            if fields.has("haze_m") else cls.haze_m
        if 0 < haze_m < 1:
            raise ShadingError(f"{fields.name('haze_m')} = {haze_m!r}: must be 0 (no haze) or a "
                               f"finite number of metres from 1 to 1e6")
        colours = {name: _colour(fields.raw(name, ""), fields.name(name)) if fields.has(name)
                   else getattr(cls, name) for name in ("sky_horizon", "sky_zenith", "haze")}
        return cls(texture, haze_m, **colours)


def _read_png(path, field):
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(path) as image:
            if image.format != "PNG":
                raise ShadingError(f"{field} = {str(path)!r}: a {image.format} image; it must "
                                   f"be a PNG")
            return np.asarray(image.convert("RGB"))
    except FileNotFoundError:
        raise ShadingError(f"{field} = {str(path)!r}: no such file") from None
    except UnidentifiedImageError:
        raise ShadingError(f"{field} = {str(path)!r}: not an image; it must be a PNG") from None
    except OSError as e:
        raise ShadingError(f"{field} = {str(path)!r}: cannot read it: {e.strerror or e}") \
            from None


def face_colours(obj):
    """(index, (r, g, b)) of each face of a ``golden.objects.Solid``: its kind's colour lit
    by the sun, in float."""
    base = np.asarray(OBJECT_COLOURS[obj.kind], dtype=np.float64)
    return [(index, base * (0.55 + 0.45 * max(0.0, float(normal @ SUN))))
            for index, normal, _ in obj.faces()]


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


def sky_pre(formats):
    """V_y's shift before the sky's gradient multiplies it."""
    return max(0, formats.vg.width - SKY_VY_BITS)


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


def log2_fixed(x):
    """L(x) of step 1, element-wise on non-negative int64 below 2**53."""
    x = np.asarray(x, dtype=np.int64)
    e = np.frexp(np.maximum(x, 1).astype(np.float64))[1].astype(np.int64) - 1
    shift = e - LOG_MANTISSA_BITS
    mantissa = np.where(shift >= 0, x >> np.maximum(shift, 0), x << np.maximum(-shift, 0)) & \
        ((1 << LOG_MANTISSA_BITS) - 1)
    return np.where(x > 0, (e << LOG_FRAC) + np.asarray(LOG_TABLE)[mantissa], 0)


def sharpen(f, magnify):
    """Step 3's weight at a magnification of 2**magnify: clamp(((f - 2**(WEIGHT_BITS - 1))
    << magnify) + 2**(WEIGHT_BITS - 1), 0, 2**WEIGHT_BITS)."""
    half = 1 << (WEIGHT_BITS - 1)
    return np.clip(((np.asarray(f, dtype=np.int64) - half) << magnify) + half, 0,
                   1 << WEIGHT_BITS)


def lerp(a, b, w, bits=WEIGHT_BITS):
    """a + (((b - a)·w + 2**(bits - 1)) >> bits), element-wise on int64."""
    a = np.asarray(a, dtype=np.int64)
    return a + (((np.asarray(b, dtype=np.int64) - a) * w + (1 << (bits - 1))) >> bits)


def _bilinear(texture, formats, x, z, d, magnify):
    """Step 3 at level ``d`` (per pixel), the weights sharpened by ``magnify``: (..., 3)
    int64."""
    shift = formats.pos.frac_bits + texture.texel_exp - WEIGHT_BITS + d
    n = np.int64(texture.size) >> d
    flat = np.concatenate([level.reshape(-1, 3) for level in texture.levels]).astype(np.int64)
    starts = np.cumsum([0] + [level.shape[0] ** 2 for level in texture.levels])[:-1]
    base = starts[d]
    half = 1 << (WEIGHT_BITS - 1)
    sx, sz = (np.asarray(x, dtype=np.int64) >> shift) - half, \
        (np.asarray(z, dtype=np.int64) >> shift) - half
    mask = (1 << WEIGHT_BITS) - 1
    i0, j0 = (sx >> WEIGHT_BITS) & (n - 1), (sz >> WEIGHT_BITS) & (n - 1)
    i1, j1 = (i0 + 1) & (n - 1), (j0 + 1) & (n - 1)
    fx, fz = sharpen(sx & mask, magnify)[..., None], sharpen(sz & mask, magnify)[..., None]

    def texel(i, j):
        return flat[base + j * n + i]
    top = lerp(texel(i0, j0), texel(i1, j0), fx)
    bottom = lerp(texel(i0, j1), texel(i1, j1), fx)
    return lerp(top, bottom, fz)


def shade(raw, colour, texture, formats, vy):
    """The colour of every pixel, {"r", "g", "b"} of int64 arrays, from the geometry's
    ``raw`` fields (``golden.fixed.trace_fixed_raw``), the frame's :class:`ColourRegisters`,
    the hardware's texture and V_y (``Formats.vg``) of every pixel."""
    hit, oor = np.asarray(raw["hit"], dtype=bool), np.asarray(raw["oor"], dtype=bool)
    lam = np.asarray(raw["lam"], dtype=np.int64)
    vy = np.asarray(vy, dtype=np.int64)
    levels = len(texture.levels)
    log_lam = log2_fixed(lam)
    log_vy = log2_fixed(np.abs(vy))
    lod = log_lam - (log_vy - (log_vy >> 2)) + colour.lod_offset
    magnify = np.clip(-lod >> LOG_FRAC, 0, MAGNIFY_LIMIT)
    lod = np.clip(lod, 0, (levels - 1) << LOG_FRAC)
    d, t = lod >> LOG_FRAC, (lod & ((1 << LOG_FRAC) - 1))[..., None]
    near = _bilinear(texture, formats, raw["x"], raw["z"], d, magnify)
    far = _bilinear(texture, formats, raw["x"], raw["z"], np.minimum(d + 1, levels - 1),
                    magnify)
    ground = lerp(near, far, t, LOG_FRAC)
    obj = np.asarray(raw["object"])
    for j, faces in enumerate(colour.faces):
        for f, rgb in enumerate(faces):
            ground = np.where(((obj == j + 1) & (np.asarray(raw["face"]) == f))[..., None],
                              np.asarray(rgb, dtype=np.int64), ground)
    if colour.haze_on:
        index = np.clip(log_lam + colour.haze_offset, 0, HAZE_ENTRIES - 1)
        h = np.asarray(HAZE_TABLE, dtype=np.int64)[index][..., None]
    else:
        h = np.zeros(lam.shape + (1,), dtype=np.int64)
    haze = np.asarray(colour.haze, dtype=np.int64)
    lit = lerp(ground, haze, h)
    w = np.clip(((vy >> sky_pre(formats)) * colour.sky_scale) >> SKY_SHIFT, 0,
                1 << WEIGHT_BITS)[..., None]
    sky = lerp(np.asarray(colour.sky_horizon), np.asarray(colour.sky_zenith), w)
    rgb = np.where(hit[..., None], lit, np.where(oor[..., None], haze, sky))
    return {name: rgb[..., i] for i, name in enumerate(COLOUR_FIELDS)}


def render_float(scene, samples=1, band_rays=1 << 18):
    """The float reference's picture of ``scene``: samples x samples rays through each pixel,
    each ray's colour the nearest texel of level 0 (an object's face its colour, in float),
    hazed by exactly 1 - exp(-distance / haze_m), the sky by sin(elevation); their mean,
    (height, width, 3) float64 in [0, 255]. One sample is point sampling; 8 x 8 is the
    measure of the filtered frames."""
    from .reference import trace_rays
    shading, texture = scene.shading, scene.shading.texture
    level0 = texture.levels[0].astype(np.float64)
    n = texture.size
    offsets = ((np.arange(samples) + 0.5) / samples - 0.5) * scene.pixel_pitch_m
    attitude = scene.attitude()
    image = np.empty((scene.height_px, scene.width_px, 3))
    band = max(1, band_rays // (scene.width_px * samples * samples))
    for first in range(0, scene.height_px, band):
        rows = np.arange(first, min(scene.height_px, first + band))
        vv = scene.view_vectors(rows)[:, :, None, None, :] + np.stack(np.broadcast_arrays(
            0.0, -offsets[:, None], offsets[None, :]), axis=-1)
        view = vv @ attitude.T
        frame = trace_rays(scene, view)
        colour = np.zeros(view.shape)
        on = frame.hit & (frame.surface < len(scene.surfaces))
        i = np.floor(frame.x[on] / texture.texel_m).astype(np.int64) % n
        j = np.floor(frame.z[on] / texture.texel_m).astype(np.int64) % n
        colour[on] = level0[j, i]
        for k, obj in enumerate(scene.objects):
            for face, rgb in face_colours(obj):
                colour[frame.hit & (frame.surface == len(scene.surfaces) + k) &
                       (frame.face == face)] = rgb
        norm = np.linalg.norm(view, axis=-1)
        if shading.haze_m > 0:
            distance = np.where(frame.hit, frame.lam, 0.0) * norm
            h = (1 - np.exp(-distance / shading.haze_m))[..., None]
            colour = colour + (np.asarray(shading.haze) - colour) * h
        w = np.clip(view[..., 1] / norm, 0.0, 1.0)[..., None]
        sky = np.asarray(shading.sky_horizon) + \
            (np.asarray(shading.sky_zenith) - np.asarray(shading.sky_horizon)) * w
        colour = np.where(frame.hit[..., None], colour, sky)
        image[rows] = colour.mean(axis=(2, 3))
    return image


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

"""The colour stage: what colour the hardware gives every pixel, bit for bit.

The texture is one square RGB image, a power of two on a side, tiled over the ground: texel
(i, j) covers X in [i, i + 1)·texel_m and Z in [j, j + 1)·texel_m, modulo the size (the
image's column is i, its row j). ``texel_m`` is 2**texel_exp metres. Its mip levels halve the
side down to 2 x 2, each texel the rounded mean of four: (a + b + c + d + 2) >> 2 per channel.
Every surface is textured by its hit point's (X, Z); an object's face has a colour of its own.

Per pixel, in integers (``LOG_FRAC`` fraction bits on every logarithm, ``WEIGHT_BITS`` on the
bilinear weights and blends):

1. log2 by a table: L(x) of ``golden.logarithm``, within 1/32 of log2 x.
2. The level of detail: lod = L(lambda) - (L(|V_y|) - (L(|V_y|) >> 2)) + ``lod_offset``, log2
   of the footprint lambda·pitch in texels, stretched by the grazing angle's stretch over level
   ground, |V|/|V_y| (|V| taken as the centre ray's), to the power 3/4: between the footprint's
   area (1/2), which aliases along the ray, and its long axis (1), which blurs across it. Clamped to
   [0, (levels - 1)·2**LOG_FRAC]: the level d is its integer part, the trilinear weight t its
   fraction. Below level 0 the texture is magnified by 2**m, m = min(-lod >> LOG_FRAC,
   ``MAGNIFY_LIMIT``).
3. At level d (n = size >> d texels a side): s = (x >> (pos_frac + texel_exp - WEIGHT_BITS + d))
   - 2**(WEIGHT_BITS - 1), the texel coordinate less half a texel; i0 = (s >> WEIGHT_BITS) mod n,
   i1 = (i0 + 1) mod n, the weight f = :func:`sharpen`(s mod 2**WEIGHT_BITS, m·2**LOG_FRAC), the
   plain bilinear weight unless magnified, and there the texels' edges as a pixel's box
   filter sees them; the same for z. Bilinear:
   lerp(lerp(T[j0][i0], T[j0][i1], fx), lerp(T[j1][i0], T[j1][i1], fx), fz), where
   lerp(a, b, w) = a + (((b - a)·w + 2**(bits - 1)) >> bits) per channel, bits = WEIGHT_BITS.
4. Trilinear: lerp of levels d and d + 1 by t, bits = LOG_FRAC (t = 0 at the last level).
   With M = ``taps`` anisotropic taps a pixel (a power of two), steps 2 to 4 are instead:
2a. The footprint of ``golden.footprint``: the level lod (clamped as in step 2), log2 n, the
   major step u, the spacing's log G and level 0's boxes' logs E_x, E_z.
3a. The spacing s = exp2_scale(u, G + WEIGHT_BITS·2**LOG_FRAC), for X and Z; tap i of M is
   step 3 at the coordinate (x >> (pos_frac + texel_exp - WEIGHT_BITS)) + ((s·(2(i mod n)
   + 1 - n)) >> 1), the same for z, its weights at level 0 sharpened by m = clamp(-E, 0,
   MAGNIFY_LIMIT·2**LOG_FRAC) for each axis (:func:`sharpen`), none at level 1.
4a. Each tap trilinear as in step 4; the pixel's texture colour (sum + M/2) >> log2 M.
5. Haze: h = HAZE_TABLE[clamp(L(lambda) + haze_offset, 0, HAZE_ENTRIES - 1)] (0 when haze is
   off), the table of 256·(1 - exp(-distance/haze_m)) over log2(distance/haze_m) in
   ``HAZE_LOG_RANGE``; the colour becomes lerp(colour, haze, h).
6. The sky: w = clamp(((V_y >> sky_pre)·sky_scale) >> SKY_SHIFT, 0, 256), about
   256·sin(elevation), and the colour lerp(horizon, zenith, w); sky_pre = vg's width less
   ``SKY_VY_BITS``, so that the product is one 18 x 18 multiplier's.

A hit shows its hazed colour (the texture on a surface, the face's colour on an object), a pixel
out of range the haze colour, and the sky its gradient.

Colours are 8-bit channels; a register or texture word packs them as (r << 16) | (g << 8) | b,
:func:`pack_rgb`.

The scene's ``[shading]`` table is read by ``golden.shading_table``, the built-in texture drawn by
``golden.artwork``, the frame's registers quantized by ``golden.colour_registers``; the float
picture that the filtering is measured against is ``golden.render``'s, measured by
``golden.psnr``.
"""

import math
from dataclasses import dataclass

import numpy as np

from .footprint import footprint_fixed
from .logarithm import LOG_FRAC, exp2_scale, log2_fixed


__all__ = ["WEIGHT_BITS", "MAGNIFY_LIMIT",
           "HAZE_LOG_RANGE", "HAZE_ENTRIES", "HAZE_TABLE", "SKY_SHIFT", "SKY_SCALE_BITS",
           "OFFSET_BITS", "SKY_VY_BITS", "TEXTURE_SIZES", "TEXEL_EXPONENTS", "COLOUR_FIELDS",
           "ShadingError", "Texture", "sky_pre", "pack_rgb", "sharpen", "lerp",
           "shade"]


WEIGHT_BITS = 8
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

    def reduced(self, size):
        """The texture from its level of ``size`` texels a side: the same mip levels from there
        on, each texel as wide as there, for a colour stage with fewer block RAMs; None where
        those texels are wider than a texel may be."""
        drop = self.size_bits - (size.bit_length() - 1)
        if size not in TEXTURE_SIZES or not 0 <= drop or \
                self.texel_exp + drop not in TEXEL_EXPONENTS:
            return None
        return Texture(self.levels[drop], self.texel_exp + drop, self.source)

    def key(self):
        """Equal for textures the hardware holds alike."""
        return (self.texel_exp, self.levels[0].tobytes())

    def __eq__(self, other):
        return isinstance(other, Texture) and self.key() == other.key()

    def __hash__(self):
        return hash(self.key())


def sky_pre(formats):
    """V_y's shift before the sky's gradient multiplies it."""
    return max(0, formats.vg.width - SKY_VY_BITS)


def pack_rgb(rgb):
    """(r << 16) | (g << 8) | b: a colour as its registers and texture words hold it.

    Parameters
    ----------
    rgb : sequence of 3 int
        Red, green and blue, each 0 to 255.

    Raises
    ------
    ValueError
        If a channel is out of range.
    """
    r, g, b = (int(c) for c in rgb)
    if not all(0 <= c <= 255 for c in (r, g, b)):
        raise ValueError(f"a colour's channels must be 0 to 255, not {(r, g, b)!r}")
    return (r << 16) | (g << 8) | b


def sharpen(f, magnify):
    """A bilinear weight at a magnification of 2**(magnify/2**LOG_FRAC): clamp((f -
    2**(WEIGHT_BITS - 1))·2**(magnify/2**LOG_FRAC) + 2**(WEIGHT_BITS - 1), 0, 2**WEIGHT_BITS),
    the product by ``golden.logarithm.exp2_scale``; exact where magnify is whole octaves."""
    half = 1 << (WEIGHT_BITS - 1)
    return np.clip(exp2_scale(np.asarray(f, dtype=np.int64) - half, magnify) + half, 0,
                   1 << WEIGHT_BITS)


def lerp(a, b, w, bits=WEIGHT_BITS):
    """a + (((b - a)·w + 2**(bits - 1)) >> bits), element-wise on integers: int32 where a, b
    and w all are (colours and weights of at most 16 bits, whose products fit), else int64."""
    a, b, w = (np.asarray(x) for x in (a, b, w))
    kind = np.int32 if all(x.dtype == np.int32 for x in (a, b, w)) else np.int64
    return _weighted(*(x.astype(kind, copy=False) for x in (a, b, w)), bits,
                     kind(1 << (bits - 1)))


def _weighted(a, b, w, bits, half):
    """(a·(2**bits - w) + b·w + half) >> bits: :func:`lerp` when ``half`` is 2**(bits - 1), the
    same integer, a·2**bits being a multiple of 2**bits. For 0 <= w <= 2**bits and channels of
    8 bits every term is non-negative and their sum below 2**16, so that words of
    :func:`_lanes` blend lane by lane (:func:`_blend`), ``half`` in each lane: no lane borrows
    from or carries into the next, and only the next lane's low bits stand above each lane's 8."""
    return (a * ((1 << bits) - w) + b * w + half) >> bits


#: The channels of a colour in one int64, in lanes of ``_LANE_BITS``, red lowest
#: (:func:`_lanes`), so that a blend (:func:`_blend`) is one multiply-add for the three.
_LANE_BITS = 16
_ONES = sum(1 << (_LANE_BITS * i) for i in range(3))


def _lanes(rgb):
    """Colours, (..., 3) channels, as int64 words of lanes."""
    rgb = np.asarray(rgb, dtype=np.int64)
    return rgb[..., 0] | (rgb[..., 1] << _LANE_BITS) | (rgb[..., 2] << 2 * _LANE_BITS)


def _blend(a, b, w, bits=WEIGHT_BITS):
    """:func:`lerp` of words of lanes, lane by lane: int64 words of lanes."""
    return _weighted(np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64),
                     np.asarray(w, dtype=np.int64), bits, (1 << (bits - 1)) * _ONES) & \
        (0xFF * _ONES)


def _bilinear(texture, flat, sx, sz, d, mx, mz):
    """Step 3 at level ``d`` (per pixel) of the coordinates (sx, sz) in level 0's texels with
    WEIGHT_BITS of fraction, each axis's weights sharpened by its magnification: words of
    lanes. ``flat`` is every level's texels in order, words of lanes."""
    n = np.int64(texture.size) >> d
    starts = np.cumsum([0] + [level.shape[0] ** 2 for level in texture.levels])[:-1]
    base = starts[d]
    half = 1 << (WEIGHT_BITS - 1)
    sx, sz = (np.asarray(sx, dtype=np.int64) >> d) - half, (np.asarray(sz, dtype=np.int64) >> d) - half
    mask = (1 << WEIGHT_BITS) - 1
    i0, j0 = (sx >> WEIGHT_BITS) & (n - 1), (sz >> WEIGHT_BITS) & (n - 1)
    i1, j1 = (i0 + 1) & (n - 1), (j0 + 1) & (n - 1)
    fx, fz = sharpen(sx & mask, mx), sharpen(sz & mask, mz)
    row0, row1 = base + j0 * n, base + j1 * n
    top = _blend(flat[row0 + i0], flat[row0 + i1], fx)
    bottom = _blend(flat[row1 + i0], flat[row1 + i1], fx)
    return _blend(top, bottom, fz)


def _trilinear(texture, flat, sx, sz, lod, mx, mz):
    """Steps 3 and 4 at the clamped ``lod``: level d's sample (sharpened where it is level 0)
    blended with level d + 1's."""
    top = len(texture.levels) - 1
    d, t = lod >> LOG_FRAC, lod & ((1 << LOG_FRAC) - 1)
    near = _bilinear(texture, flat, sx, sz, d, np.where(d == 0, mx, 0), np.where(d == 0, mz, 0))
    far = _bilinear(texture, flat, sx, sz, np.minimum(d + 1, top), 0, 0)
    return _blend(near, far, t, LOG_FRAC)


def _anisotropic(texture, flat, sx, sz, lam, vg, steps, a, lod_offset, formats, taps):
    """Steps 2a to 4a: the mean of ``taps`` trilinear taps along the footprint
    (``golden.footprint``), words of lanes."""
    fp = footprint_fixed(formats, lam, vg[..., 0], vg[..., 2], steps, a, lod_offset, taps)
    lod = np.clip(fp["lod"], 0, (len(texture.levels) - 1) << LOG_FRAC)
    m = {axis: np.clip(-fp["e" + axis], 0, MAGNIFY_LIMIT << LOG_FRAC) for axis in "xz"}
    spacing = {axis: exp2_scale(fp["u" + axis], fp["spacing"] + (WEIGHT_BITS << LOG_FRAC))
               for axis in "xz"}
    n = np.int64(1) << fp["k"]
    total = 0
    for i in range(taps):
        odd = 2 * (i & (n - 1)) + 1 - n
        total = total + _trilinear(texture, flat, sx + ((spacing["x"] * odd) >> 1),
                                   sz + ((spacing["z"] * odd) >> 1), lod, m["x"], m["z"])
    log_taps = taps.bit_length() - 1
    return ((total + (taps >> 1) * _ONES) >> log_taps) & (0xFF * _ONES)


def shade(raw, colour, texture, formats, vg, a=None, taps=0):
    """The colour of every pixel, {"r", "g", "b"} of int64 arrays, from the geometry's
    ``raw`` fields (``golden.fixed.trace_fixed_raw``), the frame's registers
    (``golden.colour_registers.ColourRegisters``), the hardware's texture and V_g
    (``Formats.vg``, shape (..., 3)) of every pixel; with ``taps``, a power of two, the
    anisotropic filter of that many taps a pixel, which takes A's registers ``a``."""
    hit, oor = np.asarray(raw["hit"], dtype=bool), np.asarray(raw["oor"], dtype=bool)
    lam = np.asarray(raw["lam"], dtype=np.int64)
    vg = np.asarray(vg, dtype=np.int64)
    vy = vg[..., 1]
    levels = len(texture.levels)
    log_lam = log2_fixed(lam)
    obj = np.asarray(raw["object"])
    # The texture is fetched only where the ground is hit; elsewhere its colour is not shown.
    on = hit & (obj == 0)
    shift = formats.pos.frac_bits + texture.texel_exp - WEIGHT_BITS
    sx, sz = (np.asarray(raw[name])[on] >> shift for name in ("x", "z"))
    flat = np.concatenate([_lanes(level.reshape(-1, 3)) for level in texture.levels])
    ground = np.zeros(lam.shape, dtype=np.int64)
    if taps:
        steps = np.asarray(colour.steps, dtype=np.int64).reshape(-1, 4)
        ground[on] = _anisotropic(texture, flat, sx, sz, lam[on], vg[on],
                                  steps[np.asarray(raw["surface"])[on]], a, colour.lod_offset,
                                  formats, taps)
    else:
        log_vy = log2_fixed(np.abs(vy[on]))
        lod = log_lam[on] - (log_vy - (log_vy >> 2)) + colour.lod_offset
        magnify = np.clip(-lod >> LOG_FRAC, 0, MAGNIFY_LIMIT) << LOG_FRAC
        ground[on] = _trilinear(texture, flat, sx, sz,
                                np.clip(lod, 0, (levels - 1) << LOG_FRAC), magnify, magnify)
    if colour.faces:
        # Row 0 of the table stands for the ground; an object's row j + 1 holds its faces.
        width = max(len(faces) for faces in colour.faces)
        table = np.zeros((len(colour.faces) + 1, max(width, 1)), dtype=np.int64)
        for j, faces in enumerate(colour.faces):
            table[j + 1, :len(faces)] = _lanes(np.asarray(faces).reshape(-1, 3))
        painted = table[obj, np.minimum(np.asarray(raw["face"]), table.shape[1] - 1)]
        ground = np.where(obj > 0, painted, ground)
    if colour.haze_on:
        index = np.clip(log_lam + colour.haze_offset, 0, HAZE_ENTRIES - 1)
        h = np.asarray(HAZE_TABLE, dtype=np.int64)[index]
    else:
        h = np.zeros(lam.shape, dtype=np.int64)
    haze = _lanes(colour.haze)
    lit = _blend(ground, haze, h)
    w = np.clip(((vy >> sky_pre(formats)) * colour.sky_scale) >> SKY_SHIFT, 0,
                1 << WEIGHT_BITS)
    sky = _blend(_lanes(colour.sky_horizon), _lanes(colour.sky_zenith), w)
    rgb = np.where(hit, lit, np.where(oor, haze, sky))
    return {name: (rgb >> (_LANE_BITS * i)) & 0xFF for i, name in enumerate(COLOUR_FIELDS)}

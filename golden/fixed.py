"""The bit-exact fixed-point model: the arithmetic the hardware performs, in integers.

The host quantizes the per-frame constants once (round half up, :meth:`QFormat.quantize`) into
:class:`FrameRegisters`, as the processor's frame registers hold them. Per pixel, every step is an
integer operation on NumPy int64, exact because :class:`Formats` keeps every intermediate within 63
bits:

1. V_v = (U_3, V_0 - r·pitch, W_0 + c·pitch), exact sums.
2. V_g = (A·V_v) >> vg_shift, the exact sum of products truncated (towards minus infinity).
3. Per surface unit, lambda_k as a quotient q_k with three flags: the ray *meets* the surface in
   front of the eye, the quotient *overflows* (lambda >= 2**lam_int), and the hit is *certain*.
   - A plane: G = (n·V_g) >> g_shift; it meets when F and G are non-zero and of the same sign;
     q = floor(|F|·2**div_shift / |G|); always certain.
   - A sphere: s = (w·V_g) >> s_shift with w = -u, the local vertical at the eye pointing down;
     disc = s^2 - (k·((V_g·V_g) >> v2_shift)) >> kv2_shift; it meets when s > 0 and disc >= 0;
     G = s + isqrt(disc), q = floor(F·2**sphere_div_shift / G); certain when
     disc >= (s << e_shift) + d0 (``golden.bound``).
   - An object (``golden.objects``), per slab G = (n·V_g) >> g_shift (for a horizontal slab the
     same bits from V_y) and both faces' quotients from its two offsets F_hi = d_hi - n·r_h and
     F_lo = d_lo - n·r_h; a face is entered where G·(1, -1)[side] < 0, left where it is > 0.
     The entry is the largest key (overflow, q) over the entered faces that meet, the lowest
     face on a tie; the exit the smallest over the left faces that meet. A left face that does
     not meet, or a parallel one (G = 0) with the eye outside it, blocks the ray. The object
     meets where some entered face meets, nothing blocks, and entry <= exit; its q, overflow
     and face are the entry's; always certain.
4. The nearest of the units that meet (eq. 3), and from it the pixel's answer, a *hit*, *out of
   range* (``oor``) or sky, against lam_min (``golden.bound``): ``golden.nearest``.
5. P = r_h + (lambda·V_g) >> p_shift, in range by construction of the formats.

On sky and out of range the hardware drives lambda and P to zero. On a hit and out of range
the nearest is named by ``surface``, its index where it is a surface, and ``object``, j + 1
where it is object j, else 0; the face is the object's entry face, 0 on a surface; all three
are zero on sky.
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from .bound import frame_bounds
from .colour_registers import colour_registers
from .frame import Frame
from .nearest import nearest_hit
from .scene import check_pitch
from .shading import COLOUR_FIELDS, shade


__all__ = ["FrameRegisters", "ObjectSlab", "object_slabs", "frame_registers", "view_vectors",
           "rotate", "dot_normal", "divide", "divide_int", "isqrt", "plane_unit", "sphere_unit",
           "object_unit", "intersect", "trace_fixed_raw", "decode", "trace_fixed", "colour_fixed",
           "PIXEL_FIELDS"]


#: The integer fields of every pixel, as the hardware outputs them.
PIXEL_FIELDS = ("hit", "oor", "surface", "object", "face", "lam", "x", "y", "z")


@dataclass(frozen=True)
class FrameRegisters:
    """The per-frame constants, as integers in their formats.

    Members
    -------
    a : tuple of 9 int
        A row-major, ``Formats.coef``.
    eye : tuple of 3 int
        r_h = r0 + A·h, ``Formats.pos``.
    view : tuple of 4 int
        (U_3, V_0, W_0, pitch), ``Formats.view``.
    kinds : tuple of str
        ``"plane"`` or ``"sphere"`` per surface.
    normals : tuple of tuples of 3 int
        Per plane n_k, ``Formats.coef``; per sphere w = -u, ``Formats.u``.
    offsets : tuple of int
        Per plane F_k = d_k - n_k·r_h; per sphere F = a(2R + a)/rho; ``Formats.offset``.
    ks : tuple of int
        Per sphere k = a(2R + a)/rho^2, ``Formats.k``; 0 for a plane.
    d0s : tuple of int
        Per sphere the constant part of the discriminant's error bound, ``Formats.disc``; 0
        for a plane.
    lam_min : int
        The smallest lambda whose point keeps the accuracy rule, ``Formats.lam``, at least 1.
    objects : tuple of tuples of ObjectSlab
        Per object, its slabs in order.
    colour : golden.colour_registers.ColourRegisters or None
        The colour stage's, where the processor has one.
    """
    a: tuple
    eye: tuple
    view: tuple
    kinds: tuple
    normals: tuple
    offsets: tuple
    ks: tuple
    d0s: tuple
    lam_min: int
    objects: tuple = ()
    colour: object = None


@dataclass(frozen=True)
class ObjectSlab:
    """One slab of an object, as integers: the normal (``Formats.coef``), the offsets
    F_hi = d_hi - n·r_h and F_lo = d_lo - n·r_h (``Formats.offset``, 0 for an open face) and
    whether each face is closed; ``horizontal`` where n = (0, 1, 0) exactly."""
    normal: tuple
    f_hi: int
    f_lo: int
    hi: bool
    lo: bool
    horizontal: bool


def object_slabs(obj, eye, formats):
    """The :class:`ObjectSlab` of each slab of a ``golden.objects.Solid``."""
    slabs = []
    for slab in obj.slabs:
        n = np.asarray(slab.normal)
        at_eye = float(np.dot(n, eye))

        def offset(d):
            return 0 if d is None else formats.offset.quantize(d - at_eye)

        slabs.append(ObjectSlab(tuple(int(x) for x in formats.coef.quantize(n)),
                                offset(slab.d_hi), offset(slab.d_lo), slab.d_hi is not None,
                                slab.d_lo is not None, slab.horizontal))
    return tuple(slabs)


def frame_registers(scene, formats):
    """Quantize the scene's per-frame constants, as the host does once per frame.

    Raises
    ------
    SceneError
        If the pixel pitch is too fine for the view-vector format.
    """
    check_pitch(scene, formats)
    eye = scene.eye_position()
    bounds = frame_bounds(scene, formats)
    kinds, normals, offsets, ks, d0s = [], [], [], [], []
    for surface, bound in zip(scene.surfaces, bounds.surfaces):
        if surface.is_plane:
            kinds.append("plane")
            normals.append(tuple(int(x) for x in formats.coef.quantize(surface.normal)))
            offsets.append(formats.offset.quantize(surface.d_m -
                                                   float(np.dot(surface.normal, eye))))
            ks.append(0)
            d0s.append(0)
        else:
            g = surface.sphere_geometry(eye)
            kinds.append("sphere")
            normals.append(tuple(int(x) for x in formats.u.quantize(-g.u)))
            offsets.append(formats.offset.quantize(g.f))
            ks.append(formats.k.quantize(g.k))
            d0s.append(math.ceil(bound.d0 / formats.disc.lsb))
    return FrameRegisters(
        a=tuple(int(x) for x in formats.coef.quantize(scene.attitude()).ravel()),
        eye=tuple(int(x) for x in formats.pos.quantize(eye)),
        view=tuple(int(x) for x in formats.view.quantize(scene.view_constants())),
        kinds=tuple(kinds), normals=tuple(normals), offsets=tuple(offsets), ks=tuple(ks),
        d0s=tuple(d0s),
        lam_min=_lam_min_register(bounds.lam_min, formats),
        objects=tuple(object_slabs(obj, eye, formats) for obj in scene.objects))


def _lam_min_register(lam_min, formats):
    """lambda_min rounded up to the register, at least one LSB (a zero quotient is never a
    hit); beyond lambda's range every hit is out of range, which the largest value gives."""
    if lam_min >= formats.lam.max_value:
        return formats.lam.max_int
    return max(1, math.ceil(lam_min / formats.lam.lsb))


def view_vectors(regs, rows, cols):
    """V_v for rows x cols, shape (len(rows), len(cols), 3), ``Formats.view``."""
    u3, v0, w0, pitch = regs.view
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    vv = np.empty((len(rows), len(cols), 3), dtype=np.int64)
    vv[..., 0] = u3
    vv[..., 1] = (v0 - rows * pitch)[:, None]
    vv[..., 2] = (w0 + cols * pitch)[None, :]
    return vv


def rotate(formats, a, vv):
    """V_g = A·V_v truncated to ``Formats.vg`` (eqs. 19, 21); ``a`` is 9 ints row-major."""
    return (np.asarray(vv, dtype=np.int64) @ np.asarray(a, dtype=np.int64).reshape(3, 3).T) \
        >> formats.vg_shift


def dot_normal(formats, normal, vg):
    """G = n·V_g truncated to ``Formats.g``."""
    return (np.asarray(vg, dtype=np.int64) @ np.asarray(normal, dtype=np.int64)) \
        >> formats.g_shift


def divide(formats, f, g):
    """lambda = F/G (eq. 15) as a plane unit's divider computes it: (q, meets, overflow)."""
    return divide_int(f, g, formats.lam.width, formats.div_shift)


def divide_int(f, g, q_bits, shift):
    """floor(|f|·2**shift / |g|) as the divider computes it. Returns (q, meets, overflow):
    ``meets`` when f and g are non-zero and of the same sign (lambda > 0), ``overflow`` when
    it meets and the quotient is 2**q_bits or more; q is 0 unless it meets without overflow."""
    f = np.asarray(f, dtype=np.int64)
    g = np.asarray(g, dtype=np.int64)
    meets = np.sign(f) * g > 0
    q = (np.abs(f) << shift) // np.maximum(np.abs(g), 1)
    overflow = meets & (q >= (1 << q_bits))
    return np.where(meets & ~overflow, q, 0), meets, overflow


def isqrt(x):
    """floor(sqrt(x)) of non-negative int64 below 2**62, element-wise, exact."""
    x = np.asarray(x, dtype=np.int64)
    r = np.floor(np.sqrt(x.astype(np.float64))).astype(np.int64)
    # float64's rounding leaves r off by at most one either way.
    r = np.where(r * r > x, r - 1, r)
    return np.where((r + 1) * (r + 1) <= x, r + 1, r)


def plane_unit(formats, normal, f, vg):
    """A plane's (q, meets, overflow, certain): G = n·V_g, then the divider."""
    q, meets, overflow = divide(formats, f, dot_normal(formats, normal, vg))
    return q, meets, overflow, np.ones_like(meets)


def sphere_unit(formats, w, k, f, d0, vg):
    """A sphere's (q, meets, overflow, certain), lambda = F / (s + sqrt(s^2 - k|V_g|^2))."""
    vg = np.asarray(vg, dtype=np.int64)
    s = (vg @ np.asarray(w, dtype=np.int64)) >> formats.s_shift
    v2 = np.einsum("...i,...i", vg, vg) >> formats.v2_shift
    disc = s * s - ((k * v2) >> formats.kv2_shift)
    toward = (s > 0) & (disc >= 0)
    g = np.where(toward, s + isqrt(np.where(toward, disc, 0)), 0)
    q, meets, overflow = divide_int(f, g, formats.lam.width, formats.sphere_div_shift)
    certain = disc >= (s << formats.e_shift) + d0
    return q, meets, overflow, certain


def object_unit(formats, slabs, vg):
    """An object's (q, meets, overflow, certain, face) by the slab method; ``slabs`` are its
    :class:`ObjectSlab`. The keys (overflow, q) order the faces, an overflow beyond every
    quotient."""
    vg = np.asarray(vg, dtype=np.int64)
    shape = vg.shape[:-1]
    top = 1 << formats.lam.width
    entry, entry_q = np.full(shape, -1, dtype=np.int64), np.zeros(shape, dtype=np.int64)
    face = np.zeros(shape, dtype=np.int64)
    exit_ = np.full(shape, top + 1, dtype=np.int64)
    blocked = np.zeros(shape, dtype=bool)
    for j, slab in enumerate(slabs):
        g = dot_normal(formats, slab.normal, vg)
        falls, rises = g < 0, g > 0
        for side, f, closed in ((0, slab.f_hi, slab.hi), (1, slab.f_lo, slab.lo)):
            if not closed:
                continue
            q, meets, overflow = divide(formats, f, g)
            key = np.where(overflow, top, q)
            enters, leaves = (falls, rises) if side == 0 else (rises, falls)
            take = enters & meets & (key > entry)
            np.copyto(entry, key, where=take)
            np.copyto(entry_q, q, where=take)
            np.copyto(face, 2 * j + side, where=take)
            np.minimum(exit_, key, out=exit_, where=leaves & meets)
            outside = f < 0 if side == 0 else f > 0
            blocked |= (leaves & ~meets) | ((g == 0) & outside)
    met = (entry >= 0) & ~blocked & (entry <= exit_)
    return (np.where(met, entry_q, 0), met, met & (entry == top), np.ones(shape, dtype=bool),
            np.where(met, face, 0))


def intersect(formats, eye, lam, vg):
    """P = r_h + lambda·V_g (eq. 20), products truncated to ``Formats.point``."""
    return np.asarray(eye, dtype=np.int64) + \
        ((np.asarray(lam, dtype=np.int64)[..., None] * vg) >> formats.p_shift)


def trace_fixed_raw(regs, formats, rows, cols, texture=None, taps=0):
    """Every pixel field of the pixels rows x cols, as the hardware drives them (integers);
    with the colour stage's ``texture`` (``regs.colour`` then holds its registers), its
    ``golden.shading.COLOUR_FIELDS`` too, filtered by ``taps`` anisotropic taps a pixel (0,
    the isotropic filter)."""
    vg = rotate(formats, regs.a, view_vectors(regs, rows, cols))
    zero = np.zeros(vg.shape[:-1], dtype=np.int64)
    units = [(*plane_unit(formats, n, f, vg), zero) if kind == "plane"
             else (*sphere_unit(formats, n, k, f, d0, vg), zero)
             for kind, n, f, k, d0 in zip(regs.kinds, regs.normals, regs.offsets, regs.ks,
                                          regs.d0s)]
    units += [object_unit(formats, slabs, vg) for slabs in regs.objects]
    qs, meets, overflows, certains, faces = (np.stack(x) for x in zip(*units))
    near = nearest_hit(qs, meets, overflows, certains, faces, regs.lam_min,
                       surfaces=len(regs.kinds))
    hit = near["hit"]
    point = np.where(hit[..., None], intersect(formats, regs.eye, near["best_q"], vg), 0)
    raw = {"hit": hit, "oor": near["oor"], "surface": near["index"], "object": near["object"],
           "face": near["best_face"], "lam": near["best_q"],
           "x": point[..., 0], "y": point[..., 1], "z": point[..., 2]}
    if texture is not None:
        raw.update(shade(raw, regs.colour, texture, formats, vg, regs.a, taps))
    return raw


def decode(raw, formats, surfaces):
    """The hardware's integer outputs as a :class:`Frame` in metres; object j becomes surface
    ``surfaces + j``, after the scene's ``surfaces`` surfaces."""
    hit = np.asarray(raw["hit"], dtype=bool)
    oor = np.asarray(raw["oor"], dtype=bool)
    obj = np.asarray(raw["object"])
    index = np.where(obj > 0, surfaces + obj - 1, raw["surface"])

    def metres(values, fmt):
        return np.where(hit, fmt.to_float(values), np.nan)

    return Frame(metres(raw["x"], formats.point), metres(raw["y"], formats.point),
                 metres(raw["z"], formats.point), metres(raw["lam"], formats.lam), hit,
                 np.where(hit | oor, index, -1).astype(np.int16), oor,
                 np.where(hit | oor, raw["face"], -1).astype(np.int16))


def trace_fixed(scene, formats):
    """The whole frame through the fixed-point model, decoded."""
    regs = frame_registers(scene, formats)
    return decode(trace_fixed_raw(regs, formats, np.arange(scene.height_px),
                                  np.arange(scene.width_px)), formats, len(scene.surfaces))


def colour_fixed(scene, formats, taps=0):
    """The whole frame's colours through the fixed-point model, (height, width, 3) uint8, the
    colour stage filtering with ``taps`` anisotropic taps a pixel (0, the isotropic filter)."""
    regs = replace(frame_registers(scene, formats),
                   colour=colour_registers(scene, formats, anisotropic=taps > 0))
    raw = trace_fixed_raw(regs, formats, np.arange(scene.height_px), np.arange(scene.width_px),
                          scene.shading.texture, taps)
    return np.stack([raw[name] for name in COLOUR_FIELDS], axis=-1).astype(np.uint8)

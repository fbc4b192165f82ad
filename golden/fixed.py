"""The bit-exact fixed-point model: the arithmetic the hardware performs, in integers.

The host quantizes the per-frame constants once (round half up, :meth:`QFormat.quantize`) into
:class:`FrameRegisters`, as the processor's frame registers hold them. Per pixel, every step is an
integer operation on NumPy int64, exact because :class:`Formats` keeps every intermediate within 63
bits:

1. V_v = (U_3, V_0 - r·pitch, W_0 + c·pitch), exact sums.
2. V_g = (A·V_v) >> vg_shift, the exact sum of products truncated (towards minus infinity).
3. G_k = (n_k·V_g) >> g_shift, likewise.
4. lambda_k = floor(|F_k|·2**div_shift / |G_k|), a hit only if G_k != 0, F_k and G_k have the same
   sign (lambda > 0), and 0 < lambda_k < 2**lam.width (no overflow, no zero); never a wrap.
5. the nearest hit: the smallest lambda_k, the lowest k on a tie (eq. 3).
6. P = r_h + (lambda·V_g) >> p_shift, in range by construction of the formats.

On a miss the hardware drives lambda, P and the surface index to zero.
"""

from dataclasses import dataclass

import numpy as np

from .frame import Frame
from .scene import SceneError


__all__ = ["FrameRegisters", "frame_registers", "view_vectors", "rotate", "dot_normal",
           "divide", "divide_int", "nearest", "intersect", "trace_fixed_raw", "decode", "trace_fixed"]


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
    normals : tuple of tuples of 3 int
        n_k per surface, ``Formats.coef``.
    offsets : tuple of int
        F_k = d_k - n_k·r_h per surface, ``Formats.offset``.
    """
    a: tuple
    eye: tuple
    view: tuple
    normals: tuple
    offsets: tuple


def frame_registers(scene, formats):
    """Quantize the scene's per-frame constants, as the host does once per frame.

    Raises
    ------
    SceneError
        If the scene has a surface the fixed-point datapath cannot draw, or a pixel pitch too
        fine for the view-vector format.
    """
    # The pitch's rounding, stepped across half the screen, must stay below 1/16 of a pixel.
    steps = max(scene.width_px, scene.height_px)
    finest = steps * formats.view.lsb * 4
    if scene.pixel_pitch_m < finest:
        raise SceneError(f"screen.pixel_pitch_m = {scene.pixel_pitch_m!r}: the view-vector format "
                         f"{formats.view} rounds it by up to {formats.view.lsb / 2:.3g} m, which "
                         f"across {steps} pixels must stay below 1/16 of a pixel; the pitch must "
                         f"be at least {finest:.3g} m")
    for i, surface in enumerate(scene.surfaces):
        if not surface.is_plane:
            raise SceneError(f"surface[{i}].kind = 'sphere': the fixed-point model and the "
                             f"hardware have no sphere unit; use 'horizontal' or 'plane' "
                             f"surfaces, or the float reference (--model float)")
    eye = scene.eye_position()
    return FrameRegisters(
        a=tuple(int(x) for x in formats.coef.quantize(scene.attitude()).ravel()),
        eye=tuple(int(x) for x in formats.pos.quantize(eye)),
        view=tuple(int(x) for x in formats.view.quantize(scene.view_constants())),
        normals=tuple(tuple(int(x) for x in formats.coef.quantize(s.normal))
                      for s in scene.surfaces),
        offsets=tuple(formats.offset.quantize(s.d_m - float(np.dot(s.normal, eye)))
                      for s in scene.surfaces))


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
    """lambda = F/G (eq. 15) as the divider computes it: (quotient, hit), quotient 0 on a miss."""
    return divide_int(f, g, formats.lam.width, formats.div_shift)


def divide_int(f, g, q_bits, shift):
    """floor(|f|·2**shift / |g|) where it is a hit: g != 0, f and g of the same sign, and
    0 < quotient < 2**q_bits. Returns (quotient, hit), quotient 0 on a miss."""
    f = np.asarray(f, dtype=np.int64)
    g = np.asarray(g, dtype=np.int64)
    positive = ((f > 0) & (g > 0)) | ((f < 0) & (g < 0))
    q = (np.abs(f) << shift) // np.where(g == 0, 1, np.abs(g))
    hit = positive & (q > 0) & (q < (1 << q_bits))
    return np.where(hit, q, 0), hit


def nearest(lams, hits):
    """Eq. 3 over K surfaces (first axis): (lambda, hit, index), lowest index on a tie."""
    lams = np.asarray(lams)
    hits = np.asarray(hits)
    best_lam, best_hit = lams[0], hits[0]
    best_index = np.zeros(best_lam.shape, dtype=np.int16)
    for k in range(1, len(lams)):
        take = hits[k] & (~best_hit | (lams[k] < best_lam))
        best_lam = np.where(take, lams[k], best_lam)
        best_index = np.where(take, k, best_index).astype(np.int16)
        best_hit = best_hit | hits[k]
    return best_lam, best_hit, best_index


def intersect(formats, eye, lam, vg):
    """P = r_h + lambda·V_g (eq. 20), products truncated to ``Formats.point``."""
    return np.asarray(eye, dtype=np.int64) + \
        ((np.asarray(lam, dtype=np.int64)[..., None] * vg) >> formats.p_shift)


def trace_fixed_raw(regs, formats, rows, cols):
    """Every output field of the pixels rows x cols, as the hardware drives them (integers)."""
    vg = rotate(formats, regs.a, view_vectors(regs, rows, cols))
    lams, hits = zip(*(divide(formats, f, dot_normal(formats, n, vg))
                       for n, f in zip(regs.normals, regs.offsets)))
    lam, hit, index = nearest(lams, hits)
    point = np.where(hit[..., None], intersect(formats, regs.eye, lam, vg), 0)
    return {"x": point[..., 0], "y": point[..., 1], "z": point[..., 2], "lam": lam,
            "hit": hit, "surface": np.where(hit, index, 0).astype(np.int16)}


def decode(raw, formats):
    """The hardware's integer outputs as a :class:`Frame` in metres."""
    hit = np.asarray(raw["hit"], dtype=bool)

    def metres(values, fmt):
        return np.where(hit, fmt.to_float(values), np.nan)

    return Frame(metres(raw["x"], formats.point), metres(raw["y"], formats.point),
                 metres(raw["z"], formats.point), metres(raw["lam"], formats.lam), hit,
                 np.where(hit, raw["surface"], -1).astype(np.int16))


def trace_fixed(scene, formats):
    """The whole frame through the fixed-point model, decoded."""
    regs = frame_registers(scene, formats)
    return decode(trace_fixed_raw(regs, formats, np.arange(scene.height_px),
                                  np.arange(scene.width_px)), formats)

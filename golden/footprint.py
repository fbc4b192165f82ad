"""A pixel's footprint on its surface, in integers: what the anisotropic filter of the colour
stage (``golden.shading``, ``taps`` > 0) takes its level, its taps' count and their spacing
from, bit for bit. It follows the float design of ``golden.anisotropic``.

The footprint's Jacobian on a plane of normal n, for a step a of the view vector, is
J_a = lambda·(a - V·(n·a)/(n·V)) = lambda·(a - V·c_a), with c_a = lambda·(n·a)/F, since
lambda = F/(n·V). The steps of a column and of a row are pitch times A's third column and
minus its second (``golden.scene.Scene.view_constants``); the pitch is left out of D_a =
a/pitch - V·c_a and put back, with lambda, in the logarithms. Only X and Z count: the texture
lies on them. Per frame, for each surface unit and each step, k_a = (n·a)/F is a register pair
(K, S), ``golden.colour_registers``: c_a = (Lambda·K) >> S, Lambda the integer lambda. A sphere
unit takes the plane that touches it below the eye.

Per pixel, in integers, L being ``golden.shading.log2_fixed``:

1. c_a = clamp((Lambda·K_a) >> S_a, +-C_LIMIT), ``C_FRAC`` fraction bits, for both steps.
2. D_{a,x} = (A_{x,a} >> (coef_frac - D_FRAC)) - ((c_a·(V_x >> (vg_frac - D_FRAC))) >>
   C_FRAC), and the same for z: ``D_FRAC`` fraction bits, A_{x,a} the register of A whose
   column is the step's (minus it for a row).
3. The four D shifted right by e, the fewest bits that leave each within ``MANTISSA_BITS``
   bits and a sign: d = D >> e.
4. q_a = d_{a,x}^2 + d_{a,z}^2 for both steps, and the area |d_col,x·d_row,z -
   d_col,z·d_row,x|. The major step u is the longer (the column's on a tie), w the other.
5. L_major = L(max q) >> 1, L_minor = L(area) - L_major; the taps n = 2**k, k =
   clamp(ceil((L_major - L_minor)/2**LOG_FRAC), 0, log2 taps).
6. lod = L(Lambda) + max(L_minor, L_major - k·2**LOG_FRAC) + e·2**LOG_FRAC + lod_offset,
   the register being 2**LOG_FRAC·(log2(pitch/texel_m) - lam_frac - D_FRAC).
7. The taps' spacing u/n is u·2**(G/2**LOG_FRAC) texels, G = L(Lambda) + lod_offset +
   (e - k)·2**LOG_FRAC; the colour stage scales u by it (``golden.logarithm.exp2_scale``).
8. Level 0's boxes: each axis's extent (|u_axis| >> k) + |w_axis| is 2**(E/2**LOG_FRAC) texels,
   E = L(extent) + L(Lambda) + e·2**LOG_FRAC + lod_offset.
"""

import numpy as np

from .logarithm import LOG_FRAC, log2_fixed


__all__ = ["C_FRAC", "C_LIMIT", "D_FRAC", "MANTISSA_BITS", "K_BITS", "S_LIMIT", "STEP_COLUMNS",
           "A_REGISTERS", "footprint_fixed"]


#: Fraction bits of c_a; |c_a| <= C_LIMIT, beyond which the footprint is longer than any
#: texture's last level.
C_FRAC = 16
C_LIMIT = (1 << 28) - 1
#: Fraction bits of D_a.
D_FRAC = 12
#: d's bits after its sign: the squares and the area are products of that many bits.
MANTISSA_BITS = 12
#: k_a's register pair: K signed, |K| < 2**(K_BITS - 1), and the shift S in [0, S_LIMIT].
K_BITS = 18
S_LIMIT = 63
#: A's registers (row-major, 0 to 8) of X's and Z's step, and its sign, for a column and a
#: row: a column adds pitch·A's third column, a row subtracts its second.
STEP_COLUMNS = {"col": ((2, 8), 1), "row": ((1, 7), -1)}
#: Those registers in the footprint's order: the column's X and Z, then the row's.
A_REGISTERS = tuple(c for (x, z), _ in STEP_COLUMNS.values() for c in (x, z))


def _width(v):
    """Bits of a two's-complement value after its sign: bit_length(v) for v >= 0, of ~v below."""
    v = np.where(v < 0, ~v, v)
    return np.frexp(np.maximum(v, 1).astype(np.float64))[1].astype(np.int64) * (v > 0)


def footprint_fixed(formats, lam, vx, vz, steps, a, lod_offset, taps):
    """Steps 1 to 8 for each pixel: a dict of int64 arrays, ``lod`` (before the colour stage
    clamps it), ``k`` (log2 of the taps' count n), ``ux`` and ``uz`` (the major step's d),
    ``spacing`` (G: u/n is u·2**(G/2**LOG_FRAC) texels) and ``ex`` and ``ez`` (E, the logs of
    level 0's boxes, in texels).

    Parameters
    ----------
    formats : golden.formats.Formats
    lam, vx, vz : array of int
        Lambda and V_g's X and Z of each pixel.
    steps : array (..., 4) of int
        Each pixel's surface's (K_col, S_col, K_row, S_row).
    a : sequence of 9 int
        A's registers, row-major.
    lod_offset : int
    taps : int
        The most taps a pixel, a power of two.
    """
    lam = np.asarray(lam, dtype=np.int64)
    steps = np.asarray(steps, dtype=np.int64)
    v = [np.asarray(c, dtype=np.int64) >> (formats.vg_frac - D_FRAC) for c in (vx, vz)]
    d = {}
    for n, (name, (columns, sign)) in enumerate(STEP_COLUMNS.items()):
        c = np.clip((lam * steps[..., 2 * n]) >> steps[..., 2 * n + 1], -C_LIMIT, C_LIMIT)
        for axis, column in zip("xz", columns):
            step = (sign * int(a[column])) >> (formats.coef_frac - D_FRAC)
            d[name, axis] = step - ((c * v[axis == "z"]) >> C_FRAC)
    e = np.maximum(np.max([_width(x) for x in d.values()], axis=0) - MANTISSA_BITS, 0)
    d = {key: x >> e for key, x in d.items()}
    q = {name: d[name, "x"] ** 2 + d[name, "z"] ** 2 for name in STEP_COLUMNS}
    area = np.abs(d["col", "x"] * d["row", "z"] - d["col", "z"] * d["row", "x"])
    column_major = q["col"] >= q["row"]
    u = {axis: np.where(column_major, d["col", axis], d["row", axis]) for axis in "xz"}
    w = {axis: np.where(column_major, d["row", axis], d["col", axis]) for axis in "xz"}
    l_major = log2_fixed(np.maximum(q["col"], q["row"])) >> 1
    l_minor = log2_fixed(area) - l_major
    one = 1 << LOG_FRAC
    k = np.clip((l_major - l_minor + one - 1) >> LOG_FRAC, 0, taps.bit_length() - 1)
    scale = log2_fixed(lam) + (e << LOG_FRAC) + lod_offset
    out = {"lod": scale + np.maximum(l_minor, l_major - (k << LOG_FRAC)), "k": k,
           "spacing": scale - (k << LOG_FRAC)}
    for axis in "xz":
        out["u" + axis] = u[axis]
        out["e" + axis] = log2_fixed((np.abs(u[axis]) >> k) + np.abs(w[axis])) + scale
    return out

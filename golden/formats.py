"""The fixed-point formats of the processor: one object that golden/ and hdl/ both take.

Every width, fraction size and shift of the datapath is derived here from a handful of fraction
sizes. The ranges that make the derived integer widths sufficient are enforced by the scene loader
(:mod:`golden.scene`): positions and plane offsets within ``±POSITION_LIMIT_M``, view vectors
shorter than ``VIEW_NORM_LIMIT_M``.
"""

import math
from dataclasses import dataclass

from .qformat import SQ, UQ


__all__ = ["Formats", "POSITION_LIMIT_M", "EYE_LIMIT_M", "VIEW_NORM_LIMIT_M"]


#: Aircraft positions and plane offsets (``d``, ``height_m``) must lie within ±this, in metres.
POSITION_LIMIT_M = 2.0 ** 16
#: Eye offsets from the centre of gravity must lie within ±this, in metres.
EYE_LIMIT_M = 16.0
#: Every view vector V_v (eye to pixel centre) must be shorter than this, in metres, so that
#: V_v and V_g = A·V_v fit ``Formats.view`` and ``Formats.vg`` with room for A's rounding.
VIEW_NORM_LIMIT_M = 7.99


@dataclass(frozen=True)
class Formats:
    """Fraction sizes of the datapath; all other widths follow from them.

    Parameters
    ----------
    coef_frac : int
        Fraction bits of the rotation matrix A and of the plane normals n, ``SQ(2, coef_frac)``.
    view_frac : int
        Fraction bits of the view vector V_v in the aircraft frame and of the pixel pitch.
    vg_frac : int
        Fraction bits of the view vector V_g in the earth frame.
    g_frac : int
        Fraction bits of the divisor G = n·V_g.
    pos_frac : int
        Fraction bits of every position: r_h, F = d - n·r_h, and the point P.
    lam_int, lam_frac : int
        Integer and fraction bits of the unsigned ray parameter lambda; lambda >= 2**lam_int is
        out of range.
    u_frac : int
        Fraction bits of the sphere unit's local vertical u, ``SQ(2, u_frac)``.
    s_frac : int
        Fraction bits of the sphere unit's s = -(u·V_g), of the square root and of its divisor
        G = s + sqrt(s^2 - k|V_g|^2); the discriminant has twice as many.
    k_frac : int
        Fraction bits of the sphere's k = a(2R + a)/rho^2 < 1, ``UQ(0, k_frac)``.
    v2_frac : int
        Fraction bits of |V_g|^2.

    Raises
    ------
    ValueError
        If a fraction size is negative, a truncating shift would have to go left, or an
        intermediate product would exceed 63 bits (NumPy's int64 must be exact).
    """
    coef_frac: int = 22
    view_frac: int = 27
    vg_frac: int = 22
    g_frac: int = 22
    pos_frac: int = 18
    lam_int: int = 20
    lam_frac: int = 17
    u_frac: int = 30
    s_frac: int = 26
    k_frac: int = 32
    v2_frac: int = 24

    def __post_init__(self):
        for name in ("coef_frac", "view_frac", "vg_frac", "g_frac", "pos_frac", "lam_frac",
                     "u_frac", "s_frac", "k_frac", "v2_frac"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be a non-negative integer, not {value!r}")
        if not isinstance(self.lam_int, int) or self.lam_int < 1:
            raise ValueError(f"lam_int must be a positive integer, not {self.lam_int!r}")
        for name, shift in (("vg_shift", self.vg_shift), ("g_shift", self.g_shift),
                            ("div_shift", self.div_shift), ("p_shift", self.p_shift),
                            ("s_shift", self.s_shift), ("v2_shift", self.v2_shift),
                            ("kv2_shift", self.kv2_shift),
                            ("sphere_div_shift", self.sphere_div_shift)):
            if shift < 0:
                raise ValueError(f"{name} is {shift}: a truncation cannot shift left; "
                                 f"check the fraction sizes of {self!r}")
        for name, bits in self.intermediate_widths().items():
            if bits > 63:
                raise ValueError(f"intermediate {name} needs {bits} bits, more than the 63 that "
                                 f"NumPy's int64 holds exactly, with {self!r}")

    # Formats of the quantities.
    @property
    def coef(self):
        """A's entries and the normals n: |a| <= 1."""
        return SQ(2, self.coef_frac)

    @property
    def view(self):
        """V_v, the view-vector constants and the pixel pitch: |v| < 8 m."""
        return SQ(4, self.view_frac)

    @property
    def vg(self):
        """V_g = A·V_v: |V_g| <= ||A_q||·|V_v| < 8 m."""
        return SQ(4, self.vg_frac)

    @property
    def g(self):
        """G = n·V_g: |G| <= |n_q|·|V_g| < 16."""
        return SQ(5, self.g_frac)

    @property
    def pos(self):
        """r_h = r0 + A·h: |r_h| < 2**16 + 16·sqrt(3) m."""
        return SQ(18, self.pos_frac)

    @property
    def offset(self):
        """F = d - n·r_h: |F| < 2**16 + |r_h| m."""
        return SQ(19, self.pos_frac)

    @property
    def lam(self):
        return UQ(self.lam_int, self.lam_frac)

    @property
    def point(self):
        """P = r_h + lambda·V_g: |P| < 2**17 + 2**lam_int·8 m."""
        return SQ(max(self.lam_int + 3, 17) + 2, self.pos_frac)

    @property
    def u(self):
        """The sphere's local vertical u, a unit vector."""
        return SQ(2, self.u_frac)

    @property
    def s(self):
        """s = -(u·V_g): |s| <= |u_q|·|V_g| < 8·(1 + 2**-u_frac·sqrt(3)) < 16."""
        return SQ(5, self.s_frac)

    @property
    def k(self):
        """k = a(2R + a)/rho^2 = 1 - R^2/rho^2, in [0, 1)."""
        return UQ(0, self.k_frac)

    @property
    def v2(self):
        """|V_g|^2 < 64."""
        return UQ(6, self.v2_frac)

    @property
    def disc(self):
        """s^2 - k|V_g|^2, and k|V_g|^2 itself: s^2 < 65."""
        return SQ(8, 2 * self.s_frac)

    @property
    def root(self):
        """floor(sqrt(disc)) for disc >= 0: < sqrt(65) < 16."""
        return UQ(4, self.s_frac)

    @property
    def sphere_g(self):
        """The sphere's divisor G = s + root < 32."""
        return SQ(6, self.s_frac)

    # Truncating shifts (arithmetic shift right, i.e. rounding towards minus infinity).
    @property
    def vg_shift(self):
        return self.coef_frac + self.view_frac - self.vg_frac

    @property
    def g_shift(self):
        return self.coef_frac + self.vg_frac - self.g_frac

    @property
    def div_shift(self):
        """q = floor(|F|·2**div_shift / |G|) has ``lam_frac`` fraction bits."""
        return self.lam_frac + self.g_frac - self.pos_frac

    @property
    def p_shift(self):
        return self.lam_frac + self.vg_frac - self.pos_frac

    @property
    def s_shift(self):
        return self.u_frac + self.vg_frac - self.s_frac

    @property
    def v2_shift(self):
        return 2 * self.vg_frac - self.v2_frac

    @property
    def kv2_shift(self):
        """k·|V_g|^2 in the discriminant's format."""
        return self.k_frac + self.v2_frac - 2 * self.s_frac

    @property
    def sphere_div_shift(self):
        """The sphere's lambda = floor(|F|·2**sphere_div_shift / G)."""
        return self.lam_frac + self.s_frac - self.pos_frac

    @property
    def s_error_lsb(self):
        """A bound on |s - s_exact| in LSBs of ``Formats.s``, where s_exact = -(u·V_g) with the
        exact unit vector u: the truncation (under one LSB) plus u's rounding (at most
        sqrt(3)/2 LSB of ``Formats.u``) times |V_g| < 8."""
        return 1 + 8 * math.sqrt(3) * 2.0 ** (self.s_frac - self.u_frac - 1)

    @property
    def e_shift(self):
        """The sphere unit certifies a hit only where disc >= (s << e_shift) + d0:
        2**e_shift >= 2·s_error_lsb bounds the part of the discriminant's error that grows with
        s, |s^2 - s_exact^2| <= 2·|s - s_exact|·s + |s - s_exact|^2, in the discriminant's
        LSBs (``golden.bound``)."""
        return math.ceil(math.log2(2 * self.s_error_lsb))

    @property
    def dividend_bits(self):
        """Width of |F|, unsigned."""
        return self.offset.width

    def intermediate_widths(self):
        """Bits of each full-precision intermediate, sign included."""
        return {
            "A·V_v (sum of 3 products)": self.coef.width + self.view.width + 2,
            "n·V_g (sum of 3 products)": self.coef.width + self.vg.width + 2,
            "|F|·2**div_shift": self.dividend_bits + self.div_shift,
            "lambda·V_g": self.lam.width + self.vg.width,
            "r_h + lambda·V_g": self.point.width,
            "u·V_g (sum of 3 products)": self.u.width + self.vg.width + 2,
            "s^2": 2 * self.s.width,
            "k·|V_g|^2": self.k.width + self.v2.width,
            "|F|·2**sphere_div_shift": self.dividend_bits + self.sphere_div_shift,
        }

"""The fixed-point formats of the processor: one object that golden/ and hdl/ both take.

Every width, fraction size and shift of the datapath is derived here from a handful of fraction
sizes. The ranges that make the derived integer widths sufficient are enforced by the scene loader
(:mod:`golden.scene`): positions and plane offsets within ``±POSITION_LIMIT_M``, view vectors
shorter than ``VIEW_NORM_LIMIT_M``.
"""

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
        out of range and reported as no hit.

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
    pos_frac: int = 12
    lam_int: int = 16
    lam_frac: int = 12

    def __post_init__(self):
        for name in ("coef_frac", "view_frac", "vg_frac", "g_frac", "pos_frac", "lam_frac"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be a non-negative integer, not {value!r}")
        if not isinstance(self.lam_int, int) or self.lam_int < 1:
            raise ValueError(f"lam_int must be a positive integer, not {self.lam_int!r}")
        for name, shift in (("vg_shift", self.vg_shift), ("g_shift", self.g_shift),
                            ("div_shift", self.div_shift), ("p_shift", self.p_shift)):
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
        }

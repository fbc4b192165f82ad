"""The ECP5's EHXPLLL for a DVI link: a pixel clock, its five times faster bit clock and, for a
processor of several clocks per pixel, its core clock, from the board's oscillator."""

import math
from dataclasses import dataclass
from fractions import Fraction

from amaranth.hdl import Const, Instance, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out


__all__ = ["INPUT_MHZ", "VCO_MHZ", "PFD_MHZ", "OUTPUT_MHZ", "TOLERANCE", "BIT_RATIO",
           "PLLSettings", "pll_settings", "PixelPLL"]


#: The EHXPLLL's ranges, in MHz (Lattice DS1044, "sysCLOCK PLL Timing"): its input, the
#: voltage-controlled oscillator, the phase detector's input (the input over CLKI_DIV), and
#: every output.
INPUT_MHZ = (8, 400)
VCO_MHZ = (400, 800)
PFD_MHZ = (Fraction(3125, 1000), 400)
OUTPUT_MHZ = (Fraction(3125, 1000), 400)
#: The dividers' ranges: CLKI_DIV, CLKFB_DIV (Project Trellis' ecppll stops at 80), and the
#: output dividers CLKOP_DIV, CLKOS_DIV, CLKOS2_DIV and CLKOS3_DIV.
CLKI_DIVS = range(1, 129)
CLKFB_DIVS = range(1, 81)
OUTPUT_DIVS = range(1, 129)
#: A DVI symbol is ten bits, sent two a cycle of the bit clock: the bit clock is five times the
#: pixel clock.
BIT_RATIO = 5
#: The largest error of the pixel clock accepted, as a fraction of the requested: VESA's
#: tolerance of a mode's pixel clock, +-0.5 %.
TOLERANCE = Fraction(5, 1000)


@dataclass(frozen=True)
class PLLSettings:
    """The EHXPLLL's dividers for a (pixel, bit) clock pair, and a core clock of
    ``clocks_per_pixel`` times the pixel clock, and the frequencies they give.

    The feedback runs through CLKOP (``FEEDBK_PATH = "CLKOP"``), so the oscillator runs at
    input / CLKI_DIV x CLKFB_DIV x CLKOP_DIV and CLKOP at input / CLKI_DIV x CLKFB_DIV; CLKOS
    is the bit clock, VCO / CLKOS_DIV, and CLKOS2 the pixel clock, VCO / CLKOS2_DIV, with
    CLKOS2_DIV = 5 x CLKOS_DIV: exactly one fifth of the bit clock, whatever the input. With
    N clocks per pixel, CLKOS3 is the core clock, VCO / CLKOS3_DIV with CLKOS2_DIV = N x
    CLKOS3_DIV; with one, the core clock is the pixel clock. They all leave the same
    oscillator in phase, so every fifth edge of the bit clock, and every N-th of the core
    clock, is an edge of the pixel clock.

    Parameters
    ----------
    input_mhz : fractions.Fraction
    clki_div, clkfb_div, clkop_div, clkos_div, clkos2_div : int
    clocks_per_pixel : int
        N (default 1).
    """
    input_mhz: Fraction
    clki_div: int
    clkfb_div: int
    clkop_div: int
    clkos_div: int
    clkos2_div: int
    clocks_per_pixel: int = 1

    @property
    def pfd_mhz(self):
        """The phase detector's input frequency."""
        return self.input_mhz / self.clki_div

    @property
    def feedback_mhz(self):
        """CLKOP's frequency, the feedback's."""
        return self.pfd_mhz * self.clkfb_div

    @property
    def vco_mhz(self):
        return self.feedback_mhz * self.clkop_div

    @property
    def bit_mhz(self):
        """CLKOS, the bit clock."""
        return self.vco_mhz / self.clkos_div

    @property
    def pixel_mhz(self):
        """CLKOS2, the pixel clock."""
        return self.vco_mhz / self.clkos2_div

    @property
    def clkos3_div(self):
        """CLKOS3's divider, the core clock's; None with one clock per pixel (CLKOS3 is off)."""
        return None if self.clocks_per_pixel == 1 else self.clkos2_div // self.clocks_per_pixel

    @property
    def core_mhz(self):
        """The processor's clock: CLKOS3, or the pixel clock with one clock per pixel."""
        return self.pixel_mhz * self.clocks_per_pixel


def _fraction(value, what):
    """``value`` as an exact Fraction of MHz (a float through its shortest decimal form, so
    that 25.175 is 1007/40); ValueError unless it is a positive, finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, Fraction)) or \
            not (math.isfinite(value) and value > 0):
        raise ValueError(f"{what} must be a positive number of MHz, not {value!r}")
    return Fraction(repr(value)) if isinstance(value, float) else Fraction(value)


def pll_settings(pixel_mhz, input_mhz=25, clocks_per_pixel=1):
    """The EHXPLLL settings whose pixel clock is nearest ``pixel_mhz``, with a bit clock of
    exactly five times it and a core clock of exactly ``clocks_per_pixel`` times it.

    Every divider setting within the EHXPLLL's ranges (:data:`VCO_MHZ`, :data:`PFD_MHZ`,
    :data:`OUTPUT_MHZ` for CLKOP, CLKOS, CLKOS2 and CLKOS3) is searched, in exact arithmetic,
    of those where N divides CLKOS2_DIV. Of the
    settings equally near, the one with the smallest CLKI_DIV, then the smallest CLKFB_DIV,
    then the slowest oscillator is chosen: the highest phase detector frequency and the least
    multiplication of its jitter.

    Parameters
    ----------
    pixel_mhz : int, float or fractions.Fraction
        The pixel clock requested.
    input_mhz : int, float or fractions.Fraction
        The PLL's input, within :data:`INPUT_MHZ`; the ULX3S's oscillator is 25 MHz.
    clocks_per_pixel : int
        N, a positive integer (default 1).

    Returns
    -------
    PLLSettings

    Raises
    ------
    ValueError
        If a frequency is not a positive number, the input is out of range, N is not a
        positive integer, five (or N) times the pixel clock is beyond the outputs' 400 MHz,
        or no setting comes within :data:`TOLERANCE` of it.
    """
    pixel = _fraction(pixel_mhz, "the pixel clock")
    source = _fraction(input_mhz, "the PLL's input")
    if not INPUT_MHZ[0] <= source <= INPUT_MHZ[1]:
        raise ValueError(f"the PLL's input must be {INPUT_MHZ[0]} to {INPUT_MHZ[1]} MHz, "
                         f"not {input_mhz!r}")
    if BIT_RATIO * pixel > OUTPUT_MHZ[1]:
        raise ValueError(f"a pixel clock of {pixel_mhz!r} MHz needs a bit clock of "
                         f"{float(BIT_RATIO * pixel):g} MHz, beyond the PLL's "
                         f"{OUTPUT_MHZ[1]} MHz outputs: at most "
                         f"{float(OUTPUT_MHZ[1] / BIT_RATIO):g} MHz")
    n = clocks_per_pixel
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"clocks_per_pixel must be a positive integer, not {n!r}")
    if n * pixel > OUTPUT_MHZ[1]:
        raise ValueError(f"{n} clocks per pixel of {pixel_mhz!r} MHz need a core clock of "
                         f"{float(n * pixel):g} MHz, beyond the PLL's {OUTPUT_MHZ[1]} MHz "
                         f"outputs")

    def within(value, limits):
        return limits[0] <= value <= limits[1]

    best, best_key = None, None
    for clki_div in CLKI_DIVS:
        pfd = source / clki_div
        if not within(pfd, PFD_MHZ):
            continue
        for clkfb_div in CLKFB_DIVS:
            feedback = pfd * clkfb_div
            if not within(feedback, OUTPUT_MHZ):
                continue
            for clkop_div in OUTPUT_DIVS:
                vco = feedback * clkop_div
                if not within(vco, VCO_MHZ):
                    continue
                # The two bit clock dividers around the ideal one, VCO / (5 x pixel).
                ideal = math.floor(vco / (BIT_RATIO * pixel))
                for clkos_div in (ideal, ideal + 1):
                    if not (clkos_div in OUTPUT_DIVS and BIT_RATIO * clkos_div in OUTPUT_DIVS
                            and within(vco / clkos_div, OUTPUT_MHZ)
                            and within(vco / (BIT_RATIO * clkos_div), OUTPUT_MHZ)
                            and BIT_RATIO * clkos_div % n == 0):
                        continue
                    key = (abs(vco / (BIT_RATIO * clkos_div) - pixel), clki_div, clkfb_div)
                    if best_key is None or key < best_key:
                        best_key = key
                        best = PLLSettings(source, clki_div, clkfb_div, clkop_div, clkos_div,
                                           BIT_RATIO * clkos_div, n)
    if best is None or best_key[0] > TOLERANCE * pixel:
        nearest = "" if best is None else \
            f"; the nearest is {float(best.pixel_mhz):.6g} MHz"
        core = "" if n == 1 else f" and a core clock of {n} times it"
        raise ValueError(f"no PLL setting gives a pixel clock within "
                         f"{float(TOLERANCE * 100):g} % of {pixel_mhz!r} MHz{core}{nearest}")
    return best


class PixelPLL(wiring.Component):
    """An EHXPLLL making the pixel, bit and core clocks of :class:`PLLSettings`.

    Every output has the phase Lattice's tools give an output of 0 degrees, a coarse phase of
    its divider less one oscillator cycle, so the pixel clock's edges fall on the bit clock's
    and the core clock's.
    The PLL has no simulation model: the design is for ECP5 only.

    Parameters
    ----------
    settings : PLLSettings

    Members
    -------
    clk_in : In(1)
        The reference clock, ``settings.input_mhz``.
    pixel, bit, core : Out(1)
        The clocks, CLKOS2, CLKOS and CLKOS3 (the pixel clock with one clock per pixel).
    locked : Out(1)
        The PLL's LOCK: the clocks are stable.
    """

    clk_in: In(1)
    pixel: Out(1)
    bit: Out(1)
    core: Out(1)
    locked: Out(1)

    def __init__(self, settings):
        if not isinstance(settings, PLLSettings):
            raise TypeError(f"settings must be a PLLSettings, not {settings!r}")
        self._settings = settings
        super().__init__()

    @property
    def settings(self):
        return self._settings

    def elaborate(self, platform):
        m = Module()
        s = self._settings
        feedback = Signal(name="clkop")
        if s.clkos3_div is None:
            core = {}
            m.d.comb += self.core.eq(self.pixel)
        else:
            core = dict(p_OUTDIVIDER_MUXD="DIVD", p_CLKOS3_ENABLE="ENABLED",
                        p_CLKOS3_DIV=s.clkos3_div, p_CLKOS3_CPHASE=s.clkos3_div - 1,
                        p_CLKOS3_FPHASE=0, i_ENCLKOS3=Const(0), o_CLKOS3=self.core)
        m.submodules.pll = Instance(
            "EHXPLLL",
            # The loop filter of Project Trellis' ecppll, as nextpnr expects it.
            a_ICP_CURRENT="12", a_LPF_RESISTOR="8", a_MFG_ENABLE_FILTEROPAMP="1",
            a_MFG_GMCREF_SEL="2",
            p_PLLRST_ENA="DISABLED", p_INTFB_WAKE="DISABLED", p_STDBY_ENABLE="DISABLED",
            p_DPHASE_SOURCE="DISABLED", p_PLL_LOCK_MODE=0,
            p_FEEDBK_PATH="CLKOP", p_CLKI_DIV=s.clki_div, p_CLKFB_DIV=s.clkfb_div,
            p_OUTDIVIDER_MUXA="DIVA", p_CLKOP_ENABLE="ENABLED", p_CLKOP_DIV=s.clkop_div,
            p_CLKOP_CPHASE=s.clkop_div - 1, p_CLKOP_FPHASE=0,
            p_OUTDIVIDER_MUXB="DIVB", p_CLKOS_ENABLE="ENABLED", p_CLKOS_DIV=s.clkos_div,
            p_CLKOS_CPHASE=s.clkos_div - 1, p_CLKOS_FPHASE=0,
            p_OUTDIVIDER_MUXC="DIVC", p_CLKOS2_ENABLE="ENABLED", p_CLKOS2_DIV=s.clkos2_div,
            p_CLKOS2_CPHASE=s.clkos2_div - 1, p_CLKOS2_FPHASE=0,
            i_CLKI=self.clk_in, i_CLKFB=feedback, i_RST=Const(0), i_STDBY=Const(0),
            i_PHASESEL0=Const(0), i_PHASESEL1=Const(0), i_PHASEDIR=Const(0),
            i_PHASESTEP=Const(0), i_PHASELOADREG=Const(0), i_PLLWAKESYNC=Const(0),
            i_ENCLKOP=Const(0), i_ENCLKOS=Const(0), i_ENCLKOS2=Const(0),
            o_CLKOP=feedback, o_CLKOS=self.bit, o_CLKOS2=self.pixel, o_LOCK=self.locked,
            **core,
        )
        return m

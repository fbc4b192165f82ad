from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out


__all__ = ["DivideStep", "Divider"]


class DivideStep(wiring.Component):
    """One stage of the restoring divider, combinational: the next bit of the dividend joins
    the partial remainder, and the divisor is subtracted where it fits.

    With ``trial = 2·rem + bit``: ``fits = trial >= divisor`` and
    ``rem_out = trial - fits·divisor``. Where ``rem < divisor`` (the invariant the divider's
    overflow stage establishes), ``rem_out < divisor`` again, so ``d_bits`` hold every
    remainder; ``tests/test_formal.py`` proves both at the divider's full width.

    Members
    -------
    rem, divisor : In(unsigned(d_bits))
    bit : In(1)
    rem_out : Out(unsigned(d_bits))
    fits : Out(1)
    """

    def __init__(self, *, d_bits):
        super().__init__({
            "rem": In(unsigned(d_bits)),
            "bit": In(1),
            "divisor": In(unsigned(d_bits)),
            "rem_out": Out(unsigned(d_bits)),
            "fits": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        trial = Signal(unsigned(len(self.rem) + 1))
        m.d.comb += [
            trial.eq(Cat(self.bit, self.rem)),
            self.fits.eq(trial >= self.divisor),
            self.rem_out.eq(Mux(self.fits, trial - self.divisor, trial)),
        ]
        return m


class Divider(wiring.Component):
    """The pipelined divider of eq. 15: lambda = F / G, one quotient per clock.

    A restoring divider, one quotient bit per stage, exactly ``golden.fixed.divide_int``: for a
    dividend N = |F|·2**shift and divisor D = |G| it gives q = floor(N / D) with ``q_bits``
    bits; ``meets`` when F and G are non-zero and of the same sign (lambda > 0), ``overflow``
    when it meets and q >= 2**q_bits. A first stage takes the magnitudes and the signs (its
    negations and the next stage's comparison were, in one cycle, the critical path on
    ECP5-85k). Stage 0 checks for overflow: q fits exactly when the top part of N,
    N >> lam.width, is below D, which also keeps every later partial
    remainder below D, so each stage needs only a (D + 1)-bit subtractor. Stages 1 .. lam.width
    each shift one more bit of N into the remainder and subtract D where it fits
    (``DivideStep``): after stage i, N's top bits down to the i-th quotient bit equal
    quot·D + rem with rem < D, so after the last, quot = floor(N / D). Each stage
    carries only the bits that can still matter: the dividend bits not yet brought down, and
    the quotient bits found so far.

    Latency ``2 + q_bits`` cycles; throughput one division per clock. ``q`` is 0 unless it
    meets without overflow.

    Parameters
    ----------
    f_bits, g_bits : int
        Widths of the signed dividend F and divisor G.
    q_bits : int
        Width of the unsigned quotient.
    shift : int
        The dividend is |F|·2**shift.

    Members
    -------
    f : In(signed(f_bits))
    g : In(signed(g_bits))
    q : Out(q_bits)
    meets, overflow : Out(1)
    """

    def __init__(self, *, f_bits, g_bits, q_bits, shift):
        self._latency = self.latency_for(f_bits=f_bits, g_bits=g_bits, q_bits=q_bits,
                                         shift=shift)
        self._f_bits, self._g_bits, self._q_bits, self._shift = f_bits, g_bits, q_bits, shift
        super().__init__({
            "f": In(signed(f_bits)),
            "g": In(signed(g_bits)),
            "q": Out(q_bits),
            "meets": Out(1),
            "overflow": Out(1),
        })

    @staticmethod
    def latency_for(*, f_bits, g_bits, q_bits, shift):
        """The latency of a ``Divider`` of these parameters.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        for name, value in (("f_bits", f_bits), ("g_bits", g_bits), ("q_bits", q_bits)):
            if not isinstance(value, int) or value < 2:
                raise ValueError(f"divider {name} must be an integer of at least 2, "
                                 f"not {value!r}")
        if not isinstance(shift, int) or shift < 0:
            raise ValueError(f"divider shift must be a non-negative integer, not {shift!r}")
        return 2 + q_bits

    @staticmethod
    def parameters_for(formats, kind="plane"):
        """The constructor's arguments for the divider of eq. 15: F in ``Formats.offset``,
        lambda in ``Formats.lam``, and G in ``Formats.g`` for a plane or ``Formats.sphere_g``
        for a sphere."""
        if kind == "sphere":
            return dict(f_bits=formats.offset.width, g_bits=formats.sphere_g.width,
                        q_bits=formats.lam.width, shift=formats.sphere_div_shift)
        return dict(f_bits=formats.offset.width, g_bits=formats.g.width,
                    q_bits=formats.lam.width, shift=formats.div_shift)

    @classmethod
    def for_formats(cls, formats, kind="plane"):
        """The divider of eq. 15 (``parameters_for``)."""
        return cls(**cls.parameters_for(formats, kind))

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        bits = self._q_bits
        # |G| and |F| need all their bits: the magnitude of the most negative value included.
        d_bits = self._g_bits
        n_bits = self._f_bits + self._shift
        # The magnitude stage: |F|, |G| and the signs, registered, so that the negations' carry
        # chains and the overflow comparison's do not share a cycle.
        f_mag = Signal(unsigned(self._f_bits), name="m_f")
        g_mag = Signal(unsigned(d_bits), name="m_g")
        m_ok = Signal(name="m_ok")
        m.d.sync += [
            f_mag.eq(Mux(self.f[-1], -self.f, self.f)),
            g_mag.eq(Mux(self.g[-1], -self.g, self.g)),
            m_ok.eq((self.g != 0) & (self.f != 0) & (self.f[-1] == self.g[-1])),
        ]
        dividend = Signal(unsigned(n_bits))
        m.d.comb += dividend.eq(f_mag.shift_left(self._shift))
        top = dividend[bits:]

        # Stage 0: overflow.
        rem = Signal(unsigned(d_bits), name="s0_rem")
        low = Signal(unsigned(bits), name="s0_low")
        div = Signal(unsigned(d_bits), name="s0_div")
        ok = Signal(name="s0_ok")
        fits_all = Signal(name="s0_fits")
        m.d.sync += [
            rem.eq(top),
            low.eq(dividend[:bits]),
            div.eq(g_mag),
            ok.eq(m_ok),
            fits_all.eq(top < g_mag),
        ]
        quot = Const(0, 0)

        # Stages 1 .. bits: one quotient bit each, most significant first.
        for i in range(1, bits + 1):
            m.submodules[f"step{i}"] = step = DivideStep(d_bits=d_bits)
            m.d.comb += [step.rem.eq(rem), step.bit.eq(low[-1]), step.divisor.eq(div)]
            fits = step.fits
            n_rem = Signal(unsigned(d_bits), name=f"s{i}_rem")
            n_div = Signal(unsigned(d_bits), name=f"s{i}_div")
            n_ok = Signal(name=f"s{i}_ok")
            n_fits_all = Signal(name=f"s{i}_fits_all")
            n_quot = Signal(unsigned(i), name=f"s{i}_q")
            m.d.sync += [
                n_rem.eq(step.rem_out),
                n_div.eq(div),
                n_ok.eq(ok),
                n_fits_all.eq(fits_all),
                n_quot.eq(Cat(fits, quot)),
            ]
            if i < bits:
                # Only the dividend bits not yet brought down travel on.
                n_low = Signal(unsigned(bits - i), name=f"s{i}_low")
                m.d.sync += n_low.eq(low[:-1])
                low = n_low
            rem, div, ok, fits_all, quot = n_rem, n_div, n_ok, n_fits_all, n_quot

        m.d.comb += [
            self.meets.eq(ok),
            self.overflow.eq(ok & ~fits_all),
            self.q.eq(Mux(ok & fits_all, quot, 0)),
        ]
        return m

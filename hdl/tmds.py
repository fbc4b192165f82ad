from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.tmds import CONTROL_SYMBOLS, COUNTS, DATA_BITS, LANE_CHANNELS, LANES, SYMBOL_BITS


__all__ = ["TMDSEncoder", "DVIEncoder"]


class TMDSEncoder(wiring.Component):
    """One lane's TMDS encoder of DVI 1.0 (section 3.2.2), exactly ``golden.tmds.encode_lane``.

    Three stages. The first finds the transition-minimised word q_m: XNOR or XOR chaining,
    decided by the byte's ones count, is the byte's prefix parity with every odd bit flipped
    for XNOR. The second counts q_m's ones and prepares, from them and q_m[8] alone, what the
    third needs: whether d = N1 - N0 is 0 or negative, and the count's two possible steps,
    2·q_m[8] - d where the symbol is inverted and d - 2·(NOT q_m[8]) where it is not. The
    third is the loop through the count: it picks the inversion from the count's sign and the
    prepared flags, adds one step, and registers the symbol, so that only the count's zero
    test, a multiplexer and an adder of the count's width lie between the count and itself.
    Where ``de`` is low the symbol is the control symbol of (``c1``, ``c0``) and the count
    returns to 0.

    Latency ``latency``, one cycle per stage, from the inputs to ``symbol``; throughput one symbol
    per clock.

    Parameters
    ----------
    held : bool
        For a processor of several clocks per pixel, whose inputs hold each pixel for its
        clocks: the count steps only on a pixel's last clock, where ``last`` is high, so that
        the symbol is the same on all of them (default False: a pixel a clock).

    Members
    -------
    data : In(8)
        The byte, sent where ``de`` is high.
    c0, c1 : In(1)
        The control bits, sent where ``de`` is low.
    de : In(1)
    last : In(1), ``held`` only
        The pixel at the count's stage, ``COUNT_STAGE`` cycles after the inputs, is on its last
        clock.
    symbol : Out(10)
        Bit 0 first on the wire.
    """

    #: The stage of the count's loop, counted from the inputs.
    COUNT_STAGE = 2

    def __init__(self, held=False):
        super().__init__({
            "data": In(DATA_BITS),
            "c0": In(1),
            "c1": In(1),
            "de": In(1),
            **({"last": In(1)} if held else {}),
            "symbol": Out(SYMBOL_BITS),
        })

    @staticmethod
    def latency_for():
        """The latency of a ``TMDSEncoder``: a cycle per stage."""
        return 3

    @property
    def latency(self):
        return self.latency_for()

    def elaborate(self, platform):
        m = Module()
        half = DATA_BITS // 2

        # Stage 1: q_m. q_m[i] = D[0] XOR .. XOR D[i] for XOR chaining; each XNOR flips one
        # more bit, so under XNOR chaining the odd bits are flipped.
        ones = Signal(range(DATA_BITS + 1), name="s0_ones")
        xnor = Signal(name="s0_xnor")
        m.d.comb += [
            ones.eq(sum(self.data[i] for i in range(DATA_BITS))),
            xnor.eq((ones > half) | ((ones == half) & ~self.data[0])),
        ]
        parity = [self.data[0]]
        for i in range(1, DATA_BITS):
            parity.append(parity[-1] ^ self.data[i])
        s1_qm = Signal(DATA_BITS + 1, name="s1_qm")
        s1_de = Signal(name="s1_de")
        s1_ctl = Signal(2, name="s1_ctl")
        m.d.sync += [
            s1_qm.eq(Cat(*(bit ^ (xnor & (i % 2)) for i, bit in enumerate(parity)), ~xnor)),
            s1_de.eq(self.de),
            s1_ctl.eq(Cat(self.c0, self.c1)),
        ]

        # Stage 2: everything of the balance that does not depend on the count. d and both
        # steps are even, within [-DATA_BITS - 2, DATA_BITS + 2].
        q8 = s1_qm[DATA_BITS]
        q_ones = Signal(range(DATA_BITS + 1), name="s1_ones")
        d = Signal(range(-DATA_BITS, DATA_BITS + 1), name="s1_d")
        step = range(-DATA_BITS - 2, DATA_BITS + 3)
        s2_qm = Signal(DATA_BITS + 1, name="s2_qm")
        s2_zero = Signal(name="s2_zero")
        s2_neg = Signal(name="s2_neg")
        s2_flip = Signal(step, name="s2_flip")
        s2_keep = Signal(step, name="s2_keep")
        s2_de = Signal(name="s2_de")
        s2_ctl = Signal(2, name="s2_ctl")
        m.d.comb += [
            q_ones.eq(sum(s1_qm[i] for i in range(DATA_BITS))),
            d.eq((q_ones << 1) - DATA_BITS),
        ]
        m.d.sync += [
            s2_qm.eq(s1_qm),
            s2_zero.eq(q_ones == half),
            s2_neg.eq(q_ones < half),
            s2_flip.eq((q8 << 1) - d),
            s2_keep.eq(d - ((~q8) << 1)),
            s2_de.eq(s1_de),
            s2_ctl.eq(s1_ctl),
        ]

        # Stage 3: the count's loop. Where neither the count nor d is 0, the symbol is
        # inverted when their signs agree; otherwise exactly when q_m[8] is 0, which makes
        # the two steps the specification's +d and -d.
        bound = max(-min(COUNTS), max(COUNTS))
        cnt = Signal(signed(bound.bit_length() + 1), name="cnt")
        invert = Signal(name="s2_invert")
        q8 = s2_qm[DATA_BITS]
        m.d.comb += invert.eq(Mux((cnt == 0) | s2_zero, ~q8, cnt[-1] == s2_neg))
        control = Array(Const(symbol, SYMBOL_BITS) for symbol in CONTROL_SYMBOLS)[s2_ctl]
        word = Cat(s2_qm[:DATA_BITS] ^ invert.replicate(DATA_BITS), q8, invert)
        m.d.sync += self.symbol.eq(Mux(s2_de, word, control))
        count = cnt.eq(Mux(s2_de, cnt + Mux(invert, s2_flip, s2_keep), 0))
        if "last" in self.signature.members:
            with m.If(self.last | ~s2_de):
                m.d.sync += count
        else:
            m.d.sync += count
        return m


class DVIEncoder(wiring.Component):
    """The three TMDS lanes of a DVI link, exactly ``golden.tmds.encode``: lane 0 blue with the
    control bits (C0, C1) = (``hsync``, ``vsync``), lane 1 green and lane 2 red with (0, 0).

    Latency ``latency`` cycles, a :class:`TMDSEncoder`'s; one pixel per clock, or with ``held``
    one pixel held for several (:class:`TMDSEncoder`).

    Parameters
    ----------
    held : bool
        :class:`TMDSEncoder`'s (default False).

    Members
    -------
    rgb : In(ArrayLayout(8, 3))
        The pixel, R, G, B.
    de, hsync, vsync : In(1)
        Data enable and the sync pins' levels.
    last : In(1), ``held`` only
        :class:`TMDSEncoder`'s.
    lanes : Out(ArrayLayout(10, 3))
        The symbols in lane order (``golden.tmds.LANE_CHANNELS``).
    """

    def __init__(self, held=False):
        self._held = held
        super().__init__({
            "rgb": In(data.ArrayLayout(DATA_BITS, LANES)),
            "de": In(1),
            "hsync": In(1),
            "vsync": In(1),
            **({"last": In(1)} if held else {}),
            "lanes": Out(data.ArrayLayout(SYMBOL_BITS, LANES)),
        })

    @staticmethod
    def latency_for():
        """The latency of a ``DVIEncoder``: a ``TMDSEncoder``'s."""
        return TMDSEncoder.latency_for()

    @property
    def latency(self):
        return self.latency_for()

    def elaborate(self, platform):
        m = Module()
        controls = [(self.hsync, self.vsync)] + [(Const(0, 1), Const(0, 1))] * (LANES - 1)
        for lane, (channel, (c0, c1)) in enumerate(zip(LANE_CHANNELS, controls)):
            m.submodules[f"lane{lane}"] = encoder = TMDSEncoder(self._held)
            if self._held:
                m.d.comb += encoder.last.eq(self.last)
            m.d.comb += [
                encoder.data.eq(self.rgb[channel]),
                encoder.de.eq(self.de),
                encoder.c0.eq(c0),
                encoder.c1.eq(c1),
                self.lanes[lane].eq(encoder.symbol),
            ]
        return m

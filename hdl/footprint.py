"""The anisotropic filter's footprint, bit for bit as ``golden.footprint`` specifies it, and
the taps' spacing and level 0's magnifications that ``golden.shading`` (steps 2a and 3a) takes
from it: :class:`Footprint`. :class:`TapPoint` places each tap."""

from amaranth.hdl import Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.footprint import C_FRAC, C_LIMIT, D_FRAC, K_BITS, MANTISSA_BITS, S_LIMIT, STEP_COLUMNS
from golden.logarithm import EXP2_BITS, EXP2_TABLE, LOG_FRAC
from golden.shading import MAGNIFY_LIMIT, OFFSET_BITS, WEIGHT_BITS

from .delay import Delay
from .logarithm import Log2
from .shapes import shape_of


__all__ = ["STEP_LAYOUT", "magnify_shape", "Footprint", "TapPoint"]


#: A surface unit's per-frame registers of the footprint: k_a = (n·a)/F as (K, S), a column's
#: and a row's.
STEP_LAYOUT = data.StructLayout({"k_col": signed(K_BITS), "s_col": range(S_LIMIT + 1),
                                 "k_row": signed(K_BITS), "s_row": range(S_LIMIT + 1)})

#: The four D_a, in this order: the column's X and Z, the row's X and Z.
_STEPS = tuple((name, axis) for name in STEP_COLUMNS for axis in "xz")


def magnify_shape():
    """A magnification of level 0's weights, LOG_FRAC fraction bits."""
    return unsigned((MAGNIFY_LIMIT << LOG_FRAC).bit_length())


class Footprint(wiring.Component):
    """``golden.footprint``'s steps 1 to 8, then the level clamped to the texture's levels
    (``golden.shading``'s step 2), the spacing of the taps (step 3a, modulo
    2**(span + 1), span = WEIGHT_BITS + the texture's size bits) and each axis's
    magnification.

    Stages, one a clock, registered after each:
    1. the pixel's surface's (K, S), both steps; V_x and V_z shifted to D_FRAC;
    2 and 3. Lambda·K, both steps (37 x 18 bits): the products of its low 17 bits and of the
    rest, then their sum;
    4. shifted right by S; 5. clamped to C_LIMIT: c_a;
    6 and 7. c_a·V, four products, in halves as Lambda·K;
    8. D = the step's A register - (c_a·V >> C_FRAC);
    9. e, the four D's common shift; 10. d = D >> e;
    11. the six 13 x 13 products; 12. the squared lengths and the area; 13. the major step;
    14 to 17. L of the longer squared length and of the area (:class:`hdl.logarithm.Log2`);
    18. L_major and L_minor; 19. k; 20. the level, the spacing's log G and the extents;
    21. the products u·EXP2_TABLE[G mod 32], the extents' logarithms begun (four stages);
    22. the products shifted; 25. the boxes' logs and the level registered; 26. the level
    clamped, the magnifications.

    Latency ``latency`` (26); one pixel per clock.

    Parameters
    ----------
    formats : golden.formats.Formats
    levels, size_bits : int
        The texture's levels, and its side's bits.
    surfaces : int
        The surface units.
    taps : int
        M, a power of two from 2.

    Members
    -------
    lam : In(lambda's shape)
    lam_log : In(Log2.log_shape of lambda's width)
        L(lambda) of the same pixel.
    vx, vz : In(V_g's shape)
    surface : In(range(surfaces))
    steps : In(ArrayLayout(STEP_LAYOUT, surfaces))
    a : In(ArrayLayout(A's shape, 4))
        A's registers ``golden.footprint.A_REGISTERS``: the column's X and Z, the row's.
    lod_offset : In(signed(OFFSET_BITS))
    level : Out(range(levels))
    t : Out(LOG_FRAC)
    k : Out(range(log2 taps + 1))
    sx, sz : Out(span + 1)
        The spacing s, level 0's texels with WEIGHT_BITS of fraction, modulo 2**(span + 1).
    mx, mz : Out(magnify_shape())
    """

    LATENCY = 26

    def __init__(self, formats, levels, size_bits, surfaces, taps):
        if taps < 2 or taps & (taps - 1):
            raise ValueError(f"taps must be a power of two from 2, not {taps!r}")
        self._formats = formats
        self._levels = levels
        self._size_bits = size_bits
        self._surfaces = surfaces
        self._taps = taps
        span = WEIGHT_BITS + size_bits
        super().__init__({
            "lam": In(shape_of(formats.lam)),
            "lam_log": In(Log2.log_shape(formats.lam.width)),
            "vx": In(shape_of(formats.vg)), "vz": In(shape_of(formats.vg)),
            "surface": In(range(max(surfaces, 2))),
            "steps": In(data.ArrayLayout(STEP_LAYOUT, max(surfaces, 1))),
            "a": In(data.ArrayLayout(shape_of(formats.coef), 4)),
            "lod_offset": In(signed(OFFSET_BITS)),
            "level": Out(range(levels)), "t": Out(LOG_FRAC),
            "k": Out(range(taps.bit_length())),
            "sx": Out(span + 1), "sz": Out(span + 1),
            "mx": Out(magnify_shape()), "mz": Out(magnify_shape()),
        })

    @property
    def latency(self):
        return self.LATENCY

    def elaborate(self, platform):
        m = Module()
        fm = self._formats

        def reg(value, name, shape=None):
            held = Signal(shape if shape is not None else value.shape(), name=name)
            m.d.sync += held.eq(value)
            return held

        def split_product(a, b, name):
            """a·b as (a's high bits·b << 17) + a's low 17 bits·b, each half's product
            registered, then their sum."""
            low = reg(a[:17].as_unsigned() * b, f"{name}_low")
            high = reg((a[17:].as_signed() if a.shape().signed else a[17:]) * b,
                       f"{name}_high")
            return reg((high << 17) + low, name, signed(len(a) + len(b) + 1))

        def wait(value, depth, name):
            m.submodules[f"{name}_wait"] = delay = Delay(value.shape(), depth)
            m.d.comb += delay.i.eq(value)
            return delay.o

        # 1. The surface's registers; V shifted to D_FRAC.
        chosen = self.steps[self.surface] if self._surfaces > 1 else self.steps[0]
        k = {name: reg(chosen[f"k_{name}"], f"k_{name}") for name in STEP_COLUMNS}
        s = {name: reg(chosen[f"s_{name}"], f"s_{name}") for name in STEP_COLUMNS}
        shift = fm.vg_frac - D_FRAC
        v = {"x": reg(self.vx >> shift, "vx_d", signed(len(self.vx) - shift)),
             "z": reg(self.vz >> shift, "vz_d", signed(len(self.vz) - shift))}
        lam = reg(self.lam, "lam_1")
        lam_log = self.lam_log
        # 2 and 3. Lambda·K, each product in two halves registered before their sum, for
        # the multipliers' adders.
        product = {name: split_product(lam, k[name], f"lam_k_{name}") for name in STEP_COLUMNS}
        s = {name: reg(reg(s[name], f"s_{name}_2"), f"s_{name}_3") for name in STEP_COLUMNS}
        v = {axis: reg(reg(v[axis], f"v{axis}_2"), f"v{axis}_3") for axis in "xz"}
        # 4. Shifted by S; 5. clamped.
        shifted = {name: reg(product[name] >> s[name], f"shifted_{name}") for name in STEP_COLUMNS}
        v = {axis: reg(v[axis], f"v{axis}_4") for axis in "xz"}
        c_shape = signed(C_LIMIT.bit_length() + 1)
        c = {name: reg(Mux(shifted[name] > C_LIMIT, C_LIMIT,
                           Mux(shifted[name] < -C_LIMIT, -C_LIMIT, shifted[name])),
                       f"c_{name}", c_shape) for name in STEP_COLUMNS}
        v = {axis: reg(v[axis], f"v{axis}_5") for axis in "xz"}
        # 6 and 7. c·V, in halves as Lambda·K; 8. D.
        cv = {(name, axis): split_product(c[name], v[axis], f"cv_{name}{axis}")
              for name, axis in _STEPS}
        d = {}
        for i, (name, axis) in enumerate(_STEPS):
            _, sign = STEP_COLUMNS[name]
            register = self.a[i]
            a_step = (register if sign > 0 else -register) >> (fm.coef_frac - D_FRAC)
            d[name, axis] = reg(a_step - (cv[name, axis] >> C_FRAC), f"d_{name}{axis}")
        # 9. e; 10. d = D >> e.
        # The widest D's bits after its sign: the leading one of the four, each XORed with its
        # sign, ORed together.
        bits = max(len(value) for value in d.values())
        merged = 0
        for value in d.values():
            merged = merged | (value ^ value[-1].replicate(len(value))).as_unsigned()
        width = Signal(range(bits + 1))
        for i in range(bits):
            with m.If(merged[i]):
                m.d.comb += width.eq(i + 1)
        e = reg(Mux(width > MANTISSA_BITS, width - MANTISSA_BITS, 0), "e",
                range(max(bits - MANTISSA_BITS, 0) + 1))
        d = {key: reg(value, f"d7_{key[0]}{key[1]}") for key, value in d.items()}
        mantissa = signed(MANTISSA_BITS + 1)
        d = {key: reg(value >> e, f"m_{key[0]}{key[1]}", mantissa) for key, value in d.items()}
        e = reg(e, "e_8")
        # 11. The products; 12. the lengths and the area; 13. the major step.
        squares = {key: reg(value * value, f"sq_{key[0]}{key[1]}") for key, value in d.items()}
        cross = [reg(d["col", "x"] * d["row", "z"], "cross0"),
                 reg(d["col", "z"] * d["row", "x"], "cross1")]
        d = {key: reg(value, f"d9_{key[0]}{key[1]}") for key, value in d.items()}
        q_shape = unsigned(2 * MANTISSA_BITS + 2)
        q = {name: reg(squares[name, "x"] + squares[name, "z"], f"q_{name}", q_shape)
             for name in STEP_COLUMNS}
        difference = cross[0] - cross[1]
        area = reg(Mux(difference < 0, -difference, difference), "area", q_shape)
        d = {key: reg(value, f"d10_{key[0]}{key[1]}") for key, value in d.items()}
        column_major = q["col"] >= q["row"]
        longer = reg(Mux(column_major, q["col"], q["row"]), "longer")
        area = reg(area, "area_11")
        u = {axis: reg(Mux(column_major, d["col", axis], d["row", axis]), f"u{axis}")
             for axis in "xz"}
        w = {axis: reg(Mux(column_major, d["row", axis], d["col", axis]), f"w{axis}")
             for axis in "xz"}
        # 14 to 17. The logarithms.
        m.submodules.major_log = major_log = Log2(width=q_shape.width)
        m.submodules.area_log = area_log = Log2(width=q_shape.width)
        m.d.comb += [major_log.x.eq(longer), area_log.x.eq(area)]
        u = {axis: wait(u[axis], major_log.latency, f"u{axis}") for axis in "xz"}
        w = {axis: wait(w[axis], major_log.latency, f"w{axis}") for axis in "xz"}
        # L(lambda) and e wait for them: e from stage 10, L(lambda) from the input.
        logs_at = 13 + major_log.latency
        e = wait(e, logs_at - 10, "e")
        lam_log = wait(lam_log, logs_at, "lam_log")
        # 18. L_major, L_minor; the scale.
        log_shape = signed(len(major_log.log) + 2)
        l_major = reg(major_log.log >> 1, "l_major", log_shape)
        l_minor = reg(area_log.log - (major_log.log >> 1), "l_minor", log_shape)
        scale_shape = signed(OFFSET_BITS + 3)
        scale = reg(lam_log + (e << LOG_FRAC) + self.lod_offset, "scale", scale_shape)
        u = {axis: reg(u[axis], f"u{axis}_16") for axis in "xz"}
        w = {axis: reg(w[axis], f"w{axis}_16") for axis in "xz"}
        # 19. k.
        top_k = self._taps.bit_length() - 1
        ratio = (l_major - l_minor + (1 << LOG_FRAC) - 1) >> LOG_FRAC
        taps_log = reg(Mux(ratio < 0, 0, Mux(ratio > top_k, top_k, ratio)), "taps_log",
                       range(top_k + 1))
        l_major, l_minor, scale = (reg(x, f"{n}_17") for x, n in
                                   ((l_major, "l_major"), (l_minor, "l_minor"), (scale, "scale")))
        u = {axis: reg(u[axis], f"u{axis}_17") for axis in "xz"}
        w = {axis: reg(w[axis], f"w{axis}_17") for axis in "xz"}
        # 20. The level, the spacing's log and the extents.
        longest = l_major - (taps_log << LOG_FRAC)
        lod = reg(scale + Mux(l_minor > longest, l_minor, longest), "lod",
                  signed(scale_shape.width + 2))
        spacing = reg(scale - (taps_log << LOG_FRAC), "spacing", scale_shape)
        extent_shape = unsigned(MANTISSA_BITS + 2)
        extent = {axis: reg((Mux(u[axis] < 0, -u[axis], u[axis]) >> taps_log) +
                            Mux(w[axis] < 0, -w[axis], w[axis]), f"extent_{axis}", extent_shape)
                  for axis in "xz"}
        u = {axis: reg(u[axis], f"u{axis}_18") for axis in "xz"}
        taps_log = reg(taps_log, "taps_log_18")
        scale = reg(scale, "scale_18")
        # 21 and 22. The spacing: u·EXP2_TABLE[G mod 32], shifted by G >> 5.
        fraction = Signal(range(1 << (EXP2_BITS + 1)))
        with m.Switch(spacing[:LOG_FRAC]):
            for f, entry in enumerate(EXP2_TABLE):
                with m.Case(f):
                    m.d.comb += fraction.eq(entry)
        scaled = {axis: reg(u[axis] * fraction, f"scaled_{axis}") for axis in "xz"}
        # The shift, G >> 5: left where it is positive (by EXP2_BITS less than exp2_scale's
        # shift of G + WEIGHT_BITS·2**LOG_FRAC, as EXP2_BITS = WEIGHT_BITS), else right. Each
        # is clamped where the result no longer changes: left at span + 1, beyond which no
        # bit is left modulo 2**(span + 1), and right at the product's width, which leaves
        # its sign.
        span = WEIGHT_BITS + self._size_bits
        octaves = spacing >> LOG_FRAC
        deepest = len(scaled["x"])
        left = reg(Mux(octaves < 0, 0, Mux(octaves > span + 1, span + 1, octaves)), "left",
                   range(span + 2))
        right = reg(Mux(octaves >= 0, 0, Mux(-octaves > deepest, deepest, -octaves)), "right",
                    range(deepest + 1))
        spaced = {axis: reg(Mux(right != 0, (scaled[axis] >> right)[:span + 1],
                                (scaled[axis] << left)[:span + 1]), f"spaced_{axis}",
                            unsigned(span + 1)) for axis in "xz"}
        assert EXP2_BITS == WEIGHT_BITS
        # 21 to 24. The extents' logarithms.
        logs = {}
        for axis in "xz":
            m.submodules[f"extent_log_{axis}"] = log = Log2(width=extent_shape.width)
            m.d.comb += log.x.eq(extent[axis])
            logs[axis] = log.log
        scale = wait(scale, log.latency, "scale")
        lod = wait(lod, log.latency, "lod")
        # 25. Each box's log E and the level registered; 26. the clamps.
        limit = MAGNIFY_LIMIT << LOG_FRAC
        lod = reg(lod, "lod_23")
        for axis in "xz":
            minus = reg(-(logs[axis] + scale), f"minus_{axis}", signed(scale_shape.width + 1))
            m.d.sync += getattr(self, "m" + axis).eq(
                Mux(minus < 0, 0, Mux(minus > limit, limit, minus)))
        top = (self._levels - 1) << LOG_FRAC
        clamped = Signal(range(top + 1))
        m.d.sync += clamped.eq(Mux(lod < 0, 0, Mux(lod > top, top, lod)))
        m.d.comb += [self.level.eq(clamped[LOG_FRAC:]), self.t.eq(clamped[:LOG_FRAC])]
        # The extents' logarithms began at stage 20; two stages follow them.
        assert 20 + log.latency + 2 == self.LATENCY
        for axis in "xz":
            m.d.comb += getattr(self, "s" + axis).eq(wait(spaced[axis], self.LATENCY - 22,
                                                          "s" + axis))
        m.d.comb += self.k.eq(wait(taps_log, self.LATENCY - 20, "k"))
        return m


class TapPoint(wiring.Component):
    """Tap i's coordinate (``golden.shading``'s step 3a), one axis: the point plus
    (s·(2(i mod n) + 1 - n)) >> 1, n = 2**k, modulo 2**span. Three stages: the odd factor;
    the product; the sum. One tap per clock.

    Parameters
    ----------
    span : int
    taps : int

    Members
    -------
    x : In(span)
    s : In(span + 1)
    k : In(range(log2 taps + 1))
    tap : In(range(taps))
    o : Out(span)
    """

    def __init__(self, span, taps):
        self._span = span
        self._taps = taps
        super().__init__({"x": In(span), "s": In(span + 1), "k": In(range(taps.bit_length())),
                          "tap": In(range(taps)), "o": Out(span)})

    latency = 3

    def elaborate(self, platform):
        m = Module()
        n = Signal(range(self._taps + 1))
        m.d.comb += n.eq(1 << self.k)
        odd = Signal(signed(self._taps.bit_length() + 2))
        s, x = Signal.like(self.s, name="s_held"), Signal.like(self.x, name="x_held")
        m.d.sync += [odd.eq(2 * (self.tap & (n - 1)) + 1 - n), s.eq(self.s), x.eq(self.x)]
        offset = Signal(signed(len(s) + len(odd)))
        kept = Signal.like(x, name="x_kept")
        m.d.sync += [offset.eq(s.as_signed() * odd), kept.eq(x)]
        m.d.sync += self.o.eq((kept + (offset >> 1))[:self._span])
        return m

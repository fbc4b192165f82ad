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
    2. Lambda·K, both steps (37 x 18 bits);
    3. shifted right by S;
    4. clamped to C_LIMIT: c_a;
    5. c_a·V, four products;
    6. D = the step's A register - (c_a·V >> C_FRAC);
    7. e, the four D's common shift;
    8. d = D >> e;
    9. the six 13 x 13 products;
    10. the squared lengths and the area; 11. the major step chosen;
    12 to 15. L of the longer squared length and of the area (:class:`hdl.logarithm.Log2`);
    16. L_major and L_minor; 17. k; 18. the level, the spacing's log G and the extents;
    19. the products u·EXP2_TABLE[G mod 32], the extents' logarithms begun (four stages);
    20. the products shifted; 23. the level clamped, the magnifications.

    Latency ``latency`` (23); one pixel per clock.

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
        A's registers of ``golden.footprint.STEP_COLUMNS``: the column's X and Z, the row's.
    lod_offset : In(signed(OFFSET_BITS))
    level : Out(range(levels))
    t : Out(LOG_FRAC)
    k : Out(range(log2 taps + 1))
    sx, sz : Out(span + 1)
        The spacing s, level 0's texels with WEIGHT_BITS of fraction, modulo 2**(span + 1).
    mx, mz : Out(magnify_shape())
    """

    LATENCY = 23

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

    @staticmethod
    def latency_for(*args, **kwargs):
        return Footprint.LATENCY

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
        # 2. Lambda·K.
        product = {name: reg(lam * k[name], f"lam_k_{name}") for name in STEP_COLUMNS}
        s = {name: reg(s[name], f"s_{name}_2") for name in STEP_COLUMNS}
        v = {axis: reg(v[axis], f"v{axis}_2") for axis in "xz"}
        # 3. Shifted by S; 4. clamped.
        shifted = {name: reg(product[name] >> s[name], f"shifted_{name}") for name in STEP_COLUMNS}
        v = {axis: reg(v[axis], f"v{axis}_3") for axis in "xz"}
        c_shape = signed(C_LIMIT.bit_length() + 1)
        c = {name: reg(Mux(shifted[name] > C_LIMIT, C_LIMIT,
                           Mux(shifted[name] < -C_LIMIT, -C_LIMIT, shifted[name])),
                       f"c_{name}", c_shape) for name in STEP_COLUMNS}
        v = {axis: reg(v[axis], f"v{axis}_4") for axis in "xz"}
        # 5. c·V; 6. D.
        cv = {(name, axis): reg(c[name] * v[axis], f"cv_{name}{axis}") for name, axis in _STEPS}
        d = {}
        for i, (name, axis) in enumerate(_STEPS):
            _, sign = STEP_COLUMNS[name]
            register = self.a[i]
            a_step = (register if sign > 0 else -register) >> (fm.coef_frac - D_FRAC)
            d[name, axis] = reg(a_step - (cv[name, axis] >> C_FRAC), f"d_{name}{axis}")
        # 7. e; 8. d = D >> e.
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
        # 9. The products; 10. the lengths and the area; 11. the major step.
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
        # 12 to 15. The logarithms.
        m.submodules.major_log = major_log = Log2(width=q_shape.width)
        m.submodules.area_log = area_log = Log2(width=q_shape.width)
        m.d.comb += [major_log.x.eq(longer), area_log.x.eq(area)]
        u = {axis: wait(u[axis], major_log.latency, f"u{axis}") for axis in "xz"}
        w = {axis: wait(w[axis], major_log.latency, f"w{axis}") for axis in "xz"}
        # L(lambda) and e wait for them: e from stage 8, L(lambda) from the input.
        logs_at = 11 + major_log.latency
        e = wait(e, logs_at - 8, "e")
        lam_log = wait(lam_log, logs_at, "lam_log")
        # 16. L_major, L_minor; the scale.
        log_shape = signed(len(major_log.log) + 2)
        l_major = reg(major_log.log >> 1, "l_major", log_shape)
        l_minor = reg(area_log.log - (major_log.log >> 1), "l_minor", log_shape)
        scale_shape = signed(OFFSET_BITS + 3)
        scale = reg(lam_log + (e << LOG_FRAC) + self.lod_offset, "scale", scale_shape)
        u = {axis: reg(u[axis], f"u{axis}_16") for axis in "xz"}
        w = {axis: reg(w[axis], f"w{axis}_16") for axis in "xz"}
        # 17. k.
        top_k = self._taps.bit_length() - 1
        ratio = (l_major - l_minor + (1 << LOG_FRAC) - 1) >> LOG_FRAC
        taps_log = reg(Mux(ratio < 0, 0, Mux(ratio > top_k, top_k, ratio)), "taps_log",
                       range(top_k + 1))
        l_major, l_minor, scale = (reg(x, f"{n}_17") for x, n in
                                   ((l_major, "l_major"), (l_minor, "l_minor"), (scale, "scale")))
        u = {axis: reg(u[axis], f"u{axis}_17") for axis in "xz"}
        w = {axis: reg(w[axis], f"w{axis}_17") for axis in "xz"}
        # 18. The level, the spacing's log and the extents.
        longest = l_major - (taps_log << LOG_FRAC)
        lod = reg(scale + Mux(l_minor > longest, l_minor, longest), "lod", signed(scale_shape.width + 2))
        spacing = reg(scale - (taps_log << LOG_FRAC), "spacing", scale_shape)
        extent_shape = unsigned(MANTISSA_BITS + 2)
        extent = {axis: reg((Mux(u[axis] < 0, -u[axis], u[axis]) >> taps_log) +
                            Mux(w[axis] < 0, -w[axis], w[axis]), f"extent_{axis}", extent_shape)
                  for axis in "xz"}
        u = {axis: reg(u[axis], f"u{axis}_18") for axis in "xz"}
        taps_log = reg(taps_log, "taps_log_18")
        scale = reg(scale, "scale_18")
        # 19 and 20. The spacing: u·EXP2_TABLE[G mod 32], shifted by G >> 5.
        fraction = Signal(range(1 << (EXP2_BITS + 1)))
        with m.Switch(spacing[:LOG_FRAC]):
            for f, entry in enumerate(EXP2_TABLE):
                with m.Case(f):
                    m.d.comb += fraction.eq(entry)
        scaled = {axis: reg(u[axis] * fraction, f"scaled_{axis}") for axis in "xz"}
        octaves = reg(spacing >> LOG_FRAC, "octaves", signed(scale_shape.width - LOG_FRAC))
        span = WEIGHT_BITS + self._size_bits
        spaced = {}
        for axis in "xz":
            # Left by G >> 5 where that is positive (by EXP2_BITS less than exp2_scale's
            # shift of G + WEIGHT_BITS·2**LOG_FRAC, as EXP2_BITS = WEIGHT_BITS), else right.
            out = Signal(span + 1, name=f"spaced_{axis}")
            value = scaled[axis]
            with m.If(octaves >= 0):
                with m.Switch(octaves):
                    for n in range(span + 1):
                        with m.Case(n):
                            m.d.sync += out.eq((value << n)[:span + 1])
                    with m.Default():
                        m.d.sync += out.eq(0)
            with m.Else():
                m.d.sync += out.eq((value >> (-octaves).as_unsigned())[:span + 1])
            spaced[axis] = out
        assert EXP2_BITS == WEIGHT_BITS
        # 19 to 22. The extents' logarithms; 23. the magnifications and the level clamped.
        logs = {}
        for axis in "xz":
            m.submodules[f"extent_log_{axis}"] = log = Log2(width=extent_shape.width)
            m.d.comb += log.x.eq(extent[axis])
            logs[axis] = log.log
        scale = wait(scale, log.latency, "scale")
        lod = wait(lod, log.latency, "lod")
        limit = MAGNIFY_LIMIT << LOG_FRAC
        for axis in "xz":
            minus = -(logs[axis] + scale)
            m.d.sync += getattr(self, "m" + axis).eq(
                Mux(minus < 0, 0, Mux(minus > limit, limit, minus)))
        top = (self._levels - 1) << LOG_FRAC
        clamped = Signal(range(top + 1))
        m.d.sync += clamped.eq(Mux(lod < 0, 0, Mux(lod > top, top, lod)))
        m.d.comb += [self.level.eq(clamped[LOG_FRAC:]), self.t.eq(clamped[:LOG_FRAC])]
        remaining = log.latency + 1 - 2
        for axis in "xz":
            m.d.comb += getattr(self, "s" + axis).eq(wait(spaced[axis], remaining, "s" + axis))
        m.d.comb += self.k.eq(wait(taps_log, log.latency + 1, "k"))
        # The extents' logarithms began at stage 18, and the outputs are registered once more.
        assert 18 + log.latency + 1 == self.LATENCY
        return m


class TapPoint(wiring.Component):
    """Tap i's coordinate (``golden.shading``'s step 3a), one axis: the point plus
    (s·(2(i mod n) + 1 - n)) >> 1, n = 2**k, modulo 2**span. One stage; one tap per clock.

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

    latency = 1

    def elaborate(self, platform):
        m = Module()
        n = Signal(range(self._taps + 1))
        m.d.comb += n.eq(1 << self.k)
        odd = Signal(signed(self._taps.bit_length() + 2))
        m.d.comb += odd.eq(2 * (self.tap & (n - 1)) + 1 - n)
        offset = (self.s.as_signed() * odd) >> 1
        m.d.sync += self.o.eq((self.x + offset)[:self._span])
        return m

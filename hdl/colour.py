"""The colour stage: a textured, trilinearly filtered ground, flat-coloured objects, haze and
a sky gradient, bit for bit as ``golden.shading`` specifies."""

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.shading import (HAZE_ENTRIES, HAZE_TABLE, LOG_FRAC, LOG_MANTISSA_BITS, LOG_TABLE,
                            MAGNIFY_LIMIT, OFFSET_BITS, SKY_SCALE_BITS, SKY_SHIFT, WEIGHT_BITS,
                            sky_pre)

from .shapes import shape_of


__all__ = ["ColourStage", "texture_banks"]


def _packed(rgb):
    r, g, b = (int(c) for c in rgb)
    return (r << 16) | (g << 8) | b


def texture_banks(texture):
    """The texture's levels in eight block RAMs: (parity, bank) -> list of packed RGB words, and
    each level's base address within its parity's banks.

    Levels alternate between two sets of four banks, the even levels' and the odd levels', so
    that the two levels of a trilinear sample are read at once; within a set, texel (i, j) of a
    level of side n lies in bank (i mod 2) + 2·(j mod 2) at base + (j >> 1)·(n/2) + (i >> 1), so
    that the four texels of a bilinear sample lie in four different banks."""
    banks = {(p, b): [] for p in (0, 1) for b in range(4)}
    bases = []
    for d, level in enumerate(texture.levels):
        n = level.shape[0]
        bases.append(len(banks[d % 2, 0]))
        for b in range(4):
            a, c = b & 1, b >> 1
            banks[d % 2, b] += [_packed(level[2 * jj + c, 2 * ii + a])
                                for jj in range(n // 2) for ii in range(n // 2)]
    return banks, tuple(bases)


class _Pipe:
    """Named pipeline values, each valid at a stage; ``at`` delays one to a later stage
    through registers, each delay built once."""

    def __init__(self, m):
        self._m = m
        self._values = {}

    def put(self, name, value, stage):
        self._values[name] = (value, stage)
        return value

    def reg(self, name, shape, value, stage):
        """A register loading ``value`` (valid at ``stage - 1``): valid at ``stage``."""
        signal = Signal(shape, name=name)
        self._m.d.sync += signal.eq(value)
        return self.put(name, signal, stage)

    def at(self, name, stage):
        value, have = self._values[name]
        if have > stage:
            raise ValueError(f"{name} is valid from stage {have}, not at {stage}")
        while have < stage:
            key = f"{name}_s{have + 1}"
            if key not in self._values:
                self.reg(key, value.shape(), value, have + 1)
            value, have = self._values[key]
        return value


class ColourStage(wiring.Component):
    """Each pixel's colour from its answer, V_y and the frame's colour registers.

    The texture and its mip levels are read-only block RAMs (:func:`texture_banks`): eight
    reads a clock, the 2 x 2 texels of both levels. The stages: |V_y|; the leading ones of
    lambda and |V_y|; Mitchell's logarithms; the level of detail and the haze index; their
    clamps; the texel coordinates of both levels (and the haze table's read); the texels'
    indices and weights; the eight banks' addresses, read; the texels sorted into place; the
    horizontal, vertical and trilinear blends, two cycles each (the product, then the sum);
    the object's face colour or the texture; the haze blend, two cycles; and the choice of
    ground, haze or sky. The sky's gradient is computed beside them. Latency ``latency``, one
    pixel per clock; the weights and rounding are ``golden.shading``'s.

    Parameters
    ----------
    formats : golden.formats.Formats
    texture : golden.shading.Texture
    faces : tuple of int
        Per object unit, its faces (twice its slabs).
    object_bits, face_bits : int
        Widths of the answer's object and face.

    Members
    -------
    hit, oor : In(1)
    object : In(object_bits)
    face : In(face_bits)
    lam : In(lambda's shape)
    x, z : In(the point's shape)
    vy : In(V_g's shape)
    lod_offset, haze_offset : In(signed(OFFSET_BITS))
    haze_on : In(1)
    sky_scale : In(SKY_SCALE_BITS)
    sky_horizon, sky_zenith, haze : In(24)
        Packed (r << 16) | (g << 8) | b.
    face_rgb : In(ArrayLayout(24, sum(faces)))
        The objects' faces' colours, object by object.
    rgb : Out(ArrayLayout(8, 3))
        Red, green and blue.
    """

    def __init__(self, formats, texture, faces=(), object_bits=1, face_bits=1):
        self._formats = formats
        self._texture = texture
        self._faces = tuple(faces)
        point = shape_of(formats.point)
        super().__init__({
            "hit": In(1), "oor": In(1),
            "object": In(object_bits), "face": In(face_bits),
            "lam": In(shape_of(formats.lam)), "x": In(point), "z": In(point),
            "vy": In(shape_of(formats.vg)),
            "lod_offset": In(signed(OFFSET_BITS)), "haze_offset": In(signed(OFFSET_BITS)),
            "haze_on": In(1), "sky_scale": In(SKY_SCALE_BITS),
            "sky_horizon": In(24), "sky_zenith": In(24), "haze": In(24),
            "face_rgb": In(data.ArrayLayout(24, max(1, sum(self._faces)))),
            "rgb": Out(data.ArrayLayout(8, 3)),
        })

    #: Stages from the inputs to ``rgb``.
    LATENCY = 21

    @property
    def latency(self):
        return self.LATENCY

    def elaborate(self, platform):
        m = Module()
        p = _Pipe(m)
        fm, tex = self._formats, self._texture
        levels, size_bits = len(tex.levels), tex.size_bits

        for name in ("hit", "oor", "object", "face"):
            p.put(name, getattr(self, name), 0)

        # Stages 1-4: |V_y|; the leading ones; the bits after them; the logarithms.
        lam = p.reg("lam", self.lam.shape(), self.lam, 1)
        vy_abs = p.reg("vy_abs", unsigned(fm.vg.width), Mux(self.vy < 0, -self.vy, self.vy), 1)
        logs = {}
        for name, value in (("lam", lam), ("vy", vy_abs)):
            width = value.shape().width
            lead = Signal(range(width), name=f"{name}_lead")
            for i in range(width):
                with m.If(value[i]):
                    m.d.comb += lead.eq(i)
            e = p.reg(f"{name}_e", lead.shape(), lead, 2)
            normalize = Signal(range(width), name=f"{name}_normalize")
            normal = Signal(width, name=f"{name}_normal")
            m.d.comb += [normalize.eq(width - 1 - e),
                         normal.eq(p.at(name if name == "lam" else "vy_abs", 2) << normalize)]
            mantissa = p.reg(f"{name}_mantissa", LOG_MANTISSA_BITS,
                             normal[width - 1 - LOG_MANTISSA_BITS:width - 1], 3)
            fraction = Signal(LOG_FRAC, name=f"{name}_fraction")
            with m.Switch(mantissa):
                for k, entry in enumerate(LOG_TABLE):
                    with m.Case(k):
                        m.d.comb += fraction.eq(entry)
            log = Cat(fraction, p.at(f"{name}_e", 3))
            logs[name] = p.reg(f"{name}_log", unsigned(len(log)), log, 4)

        # Stage 5: the level of detail and the haze index; stage 6: their clamps, and the
        # octaves of magnification below level 0.
        lod = p.reg("lod", signed(OFFSET_BITS + 2),
                    logs["lam"] - (logs["vy"] - (logs["vy"] >> 2)) + self.lod_offset, 5)
        haze_index = p.reg("haze_index", signed(OFFSET_BITS + 2),
                           logs["lam"] + self.haze_offset, 5)
        top = (levels - 1) << LOG_FRAC
        lod_c = p.reg("lod_c", unsigned(top.bit_length()),
                      Mux(lod < 0, 0, Mux(lod > top, top, lod)), 6)
        below = (-lod) >> LOG_FRAC
        p.reg("magnify", range(MAGNIFY_LIMIT + 1),
              Mux(lod >= 0, 0, Mux(below > MAGNIFY_LIMIT, MAGNIFY_LIMIT, below)), 6)
        h_addr = p.reg("h_addr", range(HAZE_ENTRIES),
                       Mux(haze_index < 0, 0, Mux(haze_index > HAZE_ENTRIES - 1,
                                                   HAZE_ENTRIES - 1, haze_index)), 6)
        level = p.put("level", lod_c[LOG_FRAC:], 6)
        p.put("t", lod_c[:LOG_FRAC], 6)
        # The second level is d + 1; at the last level, where its weight is 0, d - 1 stands
        # in, from the same banks as d + 1 would be.
        p.put("level2", Mux(level == levels - 1, level - 1, level + 1)[:len(level)], 6)

        m.submodules.haze_rom = haze_rom = Memory(shape=unsigned(WEIGHT_BITS + 1),
                                                  depth=HAZE_ENTRIES, init=HAZE_TABLE)
        haze_read = haze_rom.read_port(domain="sync")
        m.d.comb += haze_read.addr.eq(h_addr)
        p.put("h", Mux(self.haze_on, haze_read.data, 0), 7)

        # Stage 7: the texel coordinates less half a texel, both axes, both levels.
        shift0 = fm.pos.frac_bits + tex.texel_exp - WEIGHT_BITS
        span = WEIGHT_BITS + size_bits
        for axis, value in (("x", self.x), ("z", self.z)):
            p.put(f"{axis}_slice", value[shift0:shift0 + span], 0)
            for k, lv in ((1, "level"), (2, "level2")):
                s = (p.at(f"{axis}_slice", 6) >> p.at(lv, 6)) - (1 << (WEIGHT_BITS - 1))
                p.reg(f"s{axis}{k}", unsigned(span), s[:span], 7)

        # Stage 8: the texels' indices (i0, i1) and the weights; stage 9: the weights
        # sharpened where the texture is magnified.
        half = 1 << (WEIGHT_BITS - 1)
        for k, lv in ((1, "level"), (2, "level2")):
            mask = Signal(size_bits, name=f"mask{k}")
            with m.Switch(p.at(lv, 7)):
                for d in range(levels):
                    with m.Case(d):
                        m.d.comb += mask.eq((1 << (size_bits - d)) - 1)
            for axis in "xz":
                s = p.at(f"s{axis}{k}", 7)
                i0 = s[WEIGHT_BITS:] & mask
                p.reg(f"{axis}0_{k}", unsigned(size_bits), i0, 8)
                p.reg(f"{axis}1_{k}", unsigned(size_bits), (i0 + 1)[:size_bits] & mask, 8)
                f = p.reg(f"f{axis}{k}_raw", unsigned(WEIGHT_BITS), s[:WEIGHT_BITS], 8)
                sharp = Signal(signed(WEIGHT_BITS + MAGNIFY_LIMIT + 2), name=f"f{axis}{k}_sharp")
                m.d.comb += sharp.eq(((f - half) << p.at("magnify", 8)) + half)
                p.reg(f"f{axis}{k}", unsigned(WEIGHT_BITS + 1),
                      Mux(sharp < 0, 0, Mux(sharp > 2 * half, 2 * half, sharp)), 9)

        # Stage 8 to 9: the banks' addresses, read; the data is there at stage 9.
        banks, bases = texture_banks(tex)
        words = {}
        for k, lv in ((1, "level"), (2, "level2")):
            x0, x1, z0, z1 = (p.at(f"{a}{e}_{k}", 8) for a, e in
                              (("x", 0), ("x", 1), ("z", 0), ("z", 1)))
            for bank in range(4):
                a, c = bank & 1, bank >> 1
                i = Mux(x0[0] == a, x0, x1)
                j = Mux(z0[0] == c, z0, z1)
                addr = Signal(range(max(len(banks[0, 0]), len(banks[1, 0]), 2)),
                              name=f"addr{k}_{bank}")
                with m.Switch(p.at(lv, 8)):
                    for d, base in enumerate(bases):
                        with m.Case(d):
                            m.d.comb += addr.eq(base + ((j >> 1) << (size_bits - 1 - d)) +
                                                (i >> 1))
                words[k, bank] = addr
        data_by_parity = {}
        for parity in (0, 1):
            for bank in range(4):
                init = banks[parity, bank]
                mem = Memory(shape=unsigned(24), depth=max(1, len(init)), init=init)
                m.submodules[f"tex{parity}_{bank}"] = mem
                port = mem.read_port(domain="sync")
                # Level d's banks are its parity's; level 2's the other's.
                d = p.at("level", 8)
                m.d.comb += port.addr.eq(Mux(d[0] == parity, words[1, bank], words[2, bank]))
                # The words registered as they leave the banks: a tall bank is several
                # block RAMs whose outputs a multiplexer joins, slow from the RAM's clock.
                data_by_parity[parity, bank] = p.reg(f"word{parity}_{bank}", 24, port.data, 10)

        # Stage 11: the texels in place, c[ij] of texel (i_i, j_j), for both levels.
        d10 = p.at("level", 10)
        for k in (1, 2):
            parity = d10[0] if k == 1 else ~d10[0]
            xa, za = p.at(f"x0_{k}", 10)[0], p.at(f"z0_{k}", 10)[0]
            for ci in (0, 1):
                for cj in (0, 1):
                    a, c = xa ^ ci, za ^ cj
                    bank = Cat(a, c)
                    word = Signal(24, name=f"w{k}_{ci}{cj}")
                    with m.Switch(Cat(bank, parity)):
                        for b in range(4):
                            for par in (0, 1):
                                with m.Case(b | (par << 2)):
                                    m.d.comb += word.eq(data_by_parity[par, b])
                    p.reg(f"c{k}_{ci}{cj}", 24, word, 11)

        def lerp(name, a, b, w, bits, stage):
            """a + (((b - a)·w + 2**(bits - 1)) >> bits) per channel of 24-bit a and b, valid
            at ``stage`` - 2; the result at ``stage``."""
            out = []
            for ch in range(3):
                lo = 8 * (2 - ch)
                ac, bc = a[lo:lo + 8], b[lo:lo + 8]
                diff = Cat(bc, Const(0, 1)).as_signed() - Cat(ac, Const(0, 1)).as_signed()
                product = p.reg(f"{name}_p{ch}", signed(10 + len(w) + 1), diff * w,
                                stage - 1)
                keep = p.reg(f"{name}_a{ch}", 8, ac, stage - 1)
                total = keep + ((product + (1 << (bits - 1))) >> bits)
                out.append(total[:8])
            return p.reg(name, 24, Cat(out[2], out[1], out[0]), stage)

        # Stages 12-17: the bilinear blends of both levels, then the trilinear one.
        for k in (1, 2):
            top_ = lerp(f"top{k}", p.at(f"c{k}_00", 11), p.at(f"c{k}_10", 11),
                        p.at(f"fx{k}", 11), WEIGHT_BITS, 13)
            bottom = lerp(f"bottom{k}", p.at(f"c{k}_01", 11), p.at(f"c{k}_11", 11),
                          p.at(f"fx{k}", 11), WEIGHT_BITS, 13)
            lerp(f"bilinear{k}", top_, bottom, p.at(f"fz{k}", 13), WEIGHT_BITS, 15)
        ground = lerp("trilinear", p.at("bilinear1", 15), p.at("bilinear2", 15),
                      p.at("t", 15), LOG_FRAC, 17)

        # Stage 18: an object's face colour, or the texture.
        obj, face = p.at("object", 17), p.at("face", 17)
        colour = Signal(24, name="surface_colour")
        m.d.comb += colour.eq(ground)
        first = 0
        for j, count in enumerate(self._faces):
            for f in range(count):
                with m.If((obj == j + 1) & (face == f)):
                    m.d.comb += colour.eq(self.face_rgb[first + f])
            first += count
        p.reg("shaded", 24, colour, 18)

        # Stages 19-20: the haze.
        hazed = lerp("hazed", p.at("shaded", 18), self.haze, p.at("h", 18), WEIGHT_BITS, 20)

        # The sky beside them: the gradient's weight (stages 1-3), its blend (4-5).
        pre = sky_pre(fm)
        sky_product = p.reg("sky_product", signed(fm.vg.width - pre + SKY_SCALE_BITS + 1),
                            (self.vy >> pre) * self.sky_scale, 1)
        sky_raw = p.reg("sky_raw", signed(sky_product.shape().width - SKY_SHIFT),
                        sky_product >> SKY_SHIFT, 2)
        full = 1 << WEIGHT_BITS
        sky_w = p.reg("sky_w", unsigned(WEIGHT_BITS + 1),
                      Mux(sky_raw < 0, 0, Mux(sky_raw > full, full, sky_raw)), 3)
        lerp("sky", self.sky_horizon, self.sky_zenith, sky_w, WEIGHT_BITS, 5)

        # Stage 21: the ground, the haze colour out of range, or the sky.
        final = Signal(24, name="final")
        m.d.comb += final.eq(Mux(p.at("hit", 20), hazed,
                                 Mux(p.at("oor", 20), self.haze, p.at("sky", 20))))
        out = p.reg("out", 24, final, self.LATENCY)
        m.d.comb += [self.rgb[0].eq(out[16:24]), self.rgb[1].eq(out[8:16]),
                     self.rgb[2].eq(out[0:8])]
        return m

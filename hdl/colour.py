"""The colour stage: a textured, trilinearly filtered ground, flat-coloured objects, haze and
a sky gradient, bit for bit as ``golden.shading`` specifies.

:class:`ColourStage` chains one component for each step of the method: :class:`Log2` of lambda
and of |V_y|; :class:`LevelOfDetail` and :class:`HazeWeight` from the logarithms;
:class:`TexelFetch` (:class:`TexelIndices`, :class:`Sharpen` and :class:`TextureBanks`), the
2 x 2 texels of two levels; :class:`Trilinear` (:class:`Bilinear`, :class:`Lerp`), their blend;
:class:`Sky` beside them; and :class:`Shade`, the pixel's colour. Each has a ``latency`` that
its static ``latency_for`` computes from its parameters; a value that skips components waits
in an ``hdl.delay.Delay`` as long as they are.
"""

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.logarithm import EXP2_BITS, EXP2_TABLE, LOG_FRAC
from golden.shading import (HAZE_ENTRIES, HAZE_TABLE, MAGNIFY_LIMIT, OFFSET_BITS,
                            SKY_SCALE_BITS, SKY_SHIFT, WEIGHT_BITS, pack_rgb, sky_pre)

from .delay import Delay
from .footprint import Footprint, TapPoint, STEP_LAYOUT, magnify_shape
from .logarithm import Log2
from .rom import DEPTH, ROM
from .shapes import shape_of


__all__ = ["ColourStage", "texture_banks", "Lerp", "LevelOfDetail", "HazeWeight",
           "TexelIndices", "Sharpen", "TextureBanks", "TexelFetch", "Bilinear", "Trilinear",
           "Sky", "Shade"]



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
            banks[d % 2, b] += [pack_rgb(level[2 * jj + c, 2 * ii + a])
                                for jj in range(n // 2) for ii in range(n // 2)]
    return banks, tuple(bases)


#: A bilinear, haze or sky weight: up to 2**WEIGHT_BITS, b's whole.
_WEIGHT = unsigned(WEIGHT_BITS + 1)
#: :class:`Lerp`'s parameters for a blend by such a weight.
_BY_WEIGHT = dict(weight_bits=_WEIGHT.width, frac_bits=WEIGHT_BITS)


def _footprint(texture):
    """Where a bilinear sample reads: its level and the texels' columns i0, i1 and rows j0,
    j1 within it."""
    index = unsigned(texture.size_bits)
    return data.StructLayout({"level": range(len(texture.levels)),
                              "i0": index, "i1": index, "j0": index, "j1": index})


#: A bilinear sample: its 2 x 2 texels, packed RGB (texel (i_a, j_b) at a + 2·b), and the
#: weights of i1 and of j1.
_SAMPLE = data.StructLayout({"texels": data.ArrayLayout(24, 4), "fx": _WEIGHT, "fz": _WEIGHT})


class Lerp(wiring.Component):
    """a + (((b - a)·w + 2**(frac_bits - 1)) >> frac_bits) for each channel of two packed RGB
    words, as ``golden.shading.lerp``.

    Two stages: the channels' products (b - a)·w, a registered beside them; then the rounded
    sums, each kept to 8 bits. ``pipelined``, three: the differences b - a registered before
    the products. One blend per clock.

    Parameters
    ----------
    weight_bits : int
        Width of the unsigned weight.
    frac_bits : int
        Its fraction bits.
    pipelined : bool
    multipliers : bool
        The products as ``*``, which yosys gives a hardware multiplier each (default), or else
        as a sum of the difference shifted by each set bit of w, in the fabric, for an FPGA
        whose multipliers the geometry needs.

    Members
    -------
    a, b : In(24)
        Packed (r << 16) | (g << 8) | b.
    w : In(weight_bits)
    o : Out(24)
    """

    def __init__(self, *, weight_bits, frac_bits, pipelined=False, multipliers=True):
        self._weight_bits = weight_bits
        self._frac_bits = frac_bits
        self._pipelined = pipelined
        self._multipliers = multipliers
        super().__init__({"a": In(24), "b": In(24), "w": In(weight_bits), "o": Out(24)})

    @staticmethod
    def latency_for(*, weight_bits, frac_bits, pipelined=False, multipliers=True):
        return 3 if pipelined else 2

    @property
    def latency(self):
        return self.latency_for(weight_bits=self._weight_bits, frac_bits=self._frac_bits,
                                pipelined=self._pipelined)

    def elaborate(self, platform):
        m = Module()
        out = []
        w = self.w
        if self._pipelined:
            w = Signal.like(self.w, name="w_held")
            m.d.sync += w.eq(self.w)
        for ch in range(3):
            lo = 8 * (2 - ch)
            ac, bc = self.a[lo:lo + 8], self.b[lo:lo + 8]
            # A difference of two channels is 9 bits signed; the product's sign bit is one more.
            diff = Cat(bc, Const(0, 1)).as_signed() - Cat(ac, Const(0, 1)).as_signed()
            if self._pipelined:
                held, kept = Signal(signed(10), name=f"d{ch}"), Signal(8, name=f"a{ch}_held")
                m.d.sync += [held.eq(diff), kept.eq(ac)]
                diff, ac = held, kept
            product = Signal(signed(10 + self._weight_bits + 1), name=f"p{ch}")
            keep = Signal(8, name=f"a{ch}")
            if self._multipliers:
                m.d.sync += product.eq(diff * w)
            else:
                m.d.sync += product.eq(sum(Mux(w[i], diff, 0) << i for i in range(len(w))))
            m.d.sync += keep.eq(ac)
            total = keep + ((product + (1 << (self._frac_bits - 1))) >> self._frac_bits)
            out.append(total[:8])
        m.d.sync += self.o.eq(Cat(out[2], out[1], out[0]))
        return m


class LevelOfDetail(wiring.Component):
    """The level of detail of ``golden.shading``'s step 2: the level d, the trilinear weight t
    and the octaves of magnification m, from L(lambda) and L(|V_y|).

    Two stages: lod = L(lambda) - (L(|V_y|) - (L(|V_y|) >> 2)) + ``offset``; then lod clamped
    to [0, (levels - 1)·2**LOG_FRAC], d its integer part and t its fraction, and m beside it.
    ``pipelined``, three: lod and -lod registered before the clamps. One pixel per clock.

    Parameters
    ----------
    formats : golden.formats.Formats
    levels : int
        The texture's levels.
    pipelined : bool

    Members
    -------
    lam_log, vy_log : In(Log2.log_shape of lambda's and of V_g's width)
    offset : In(signed(OFFSET_BITS))
    level : Out(range(levels))
    t : Out(LOG_FRAC)
    magnify : Out(range(MAGNIFY_LIMIT + 1))
    """

    def __init__(self, formats, levels, pipelined=False):
        self._formats = formats
        self._levels = levels
        self._pipelined = pipelined
        super().__init__({
            "lam_log": In(Log2.log_shape(formats.lam.width)),
            "vy_log": In(Log2.log_shape(formats.vg.width)),
            "offset": In(signed(OFFSET_BITS)),
            "level": Out(range(levels)), "t": Out(LOG_FRAC),
            "magnify": Out(range(MAGNIFY_LIMIT + 1)),
        })

    @staticmethod
    def latency_for(formats, levels, pipelined=False):
        return 3 if pipelined else 2

    @property
    def latency(self):
        return self.latency_for(self._formats, self._levels, self._pipelined)

    def elaborate(self, platform):
        m = Module()
        lod = Signal(signed(OFFSET_BITS + 2))
        m.d.sync += lod.eq(self.lam_log - (self.vy_log - (self.vy_log >> 2)) + self.offset)
        negated = -lod
        if self._pipelined:
            held, negated = Signal.like(lod, name="lod_held"), Signal(signed(OFFSET_BITS + 3))
            m.d.sync += [held.eq(lod), negated.eq(-lod)]
            lod = held
        top = (self._levels - 1) << LOG_FRAC
        clamped = Signal(unsigned(top.bit_length()))
        below = negated >> LOG_FRAC
        m.d.sync += [
            clamped.eq(Mux(lod < 0, 0, Mux(lod > top, top, lod))),
            self.magnify.eq(Mux(lod >= 0, 0, Mux(below > MAGNIFY_LIMIT, MAGNIFY_LIMIT, below))),
        ]
        m.d.comb += [self.level.eq(clamped[LOG_FRAC:]), self.t.eq(clamped[:LOG_FRAC])]
        return m


class HazeWeight(wiring.Component):
    """The haze's weight h of ``golden.shading``'s step 5, from L(lambda).

    Three stages: the index L(lambda) + ``offset``; its clamp to the table; the table's read,
    a block RAM. h is 0 where ``on`` is low. One pixel per clock.

    Parameters
    ----------
    formats : golden.formats.Formats

    Members
    -------
    lam_log : In(Log2.log_shape of lambda's width)
    offset : In(signed(OFFSET_BITS))
    on : In(1)
        Sampled with the table's word.
    h : Out(WEIGHT_BITS + 1)
    """

    def __init__(self, formats):
        self._formats = formats
        super().__init__({"lam_log": In(Log2.log_shape(formats.lam.width)),
                          "offset": In(signed(OFFSET_BITS)), "on": In(1), "h": Out(_WEIGHT)})

    @staticmethod
    def latency_for(formats):
        return 3

    @property
    def latency(self):
        return self.latency_for(self._formats)

    def elaborate(self, platform):
        m = Module()
        index = Signal(signed(OFFSET_BITS + 2))
        m.d.sync += index.eq(self.lam_log + self.offset)
        addr = Signal(range(HAZE_ENTRIES))
        m.d.sync += addr.eq(Mux(index < 0, 0, Mux(index > HAZE_ENTRIES - 1, HAZE_ENTRIES - 1,
                                                    index)))
        m.submodules.haze_rom = rom = Memory(shape=_WEIGHT, depth=HAZE_ENTRIES, init=HAZE_TABLE)
        read = rom.read_port(domain="sync")
        m.d.comb += [read.addr.eq(addr), self.h.eq(Mux(self.on, read.data, 0))]
        return m


class TexelIndices(wiring.Component):
    """Where the two levels of a trilinear sample read (``golden.shading``'s step 3): the
    texels' indices and the unsharpened weights, at level d and at d + 1 (at the last level,
    where its weight is 0, d - 1, from the same banks as d + 1 would be).

    Two stages: per axis and level, the coordinate shifted by the level, less half a texel;
    then the indices, modulo the level's side, and the weights, its fraction. One pixel per
    clock.

    Parameters
    ----------
    texture : golden.shading.Texture
    pipelined : bool
        :class:`TextureBanks`'s.

    Members
    -------
    level : In(range(levels))
        d.
    x, z : In(WEIGHT_BITS + size_bits)
        X and Z in level 0's texels, ``WEIGHT_BITS`` of fraction, modulo the texture's side.
    samples : Out(ArrayLayout(footprint, 2))
        Level d's footprint and the other level's.
    fx, fz : Out(ArrayLayout(WEIGHT_BITS, 2))
        Their weights of i1 and of j1.
    """

    def __init__(self, texture, pipelined=False):
        self._texture = texture
        self._pipelined = pipelined
        span = WEIGHT_BITS + texture.size_bits
        weights = data.ArrayLayout(WEIGHT_BITS, 2)
        super().__init__({"level": In(range(len(texture.levels))), "x": In(span), "z": In(span),
                          "samples": Out(data.ArrayLayout(_footprint(texture), 2)),
                          "fx": Out(weights), "fz": Out(weights)})

    @staticmethod
    def latency_for(texture):
        return 2

    @property
    def latency(self):
        return self.latency_for(self._texture)

    def elaborate(self, platform):
        m = Module()
        levels, size_bits = len(self._texture.levels), self._texture.size_bits
        span = WEIGHT_BITS + size_bits
        level = self.level
        second = Mux(level == levels - 1, level - 1, level + 1)[:len(level)]
        for k, d in enumerate((level, second)):
            sample = self.samples[k]
            shifted = Signal.like(level, name=f"level{k}")
            m.d.sync += [shifted.eq(d), sample.level.eq(shifted)]
            mask = Signal(size_bits, name=f"mask{k}")
            with m.Switch(shifted):
                for n in range(levels):
                    with m.Case(n):
                        m.d.comb += mask.eq((1 << (size_bits - n)) - 1)
            for axis, coordinate, index in (("x", self.x, "i"), ("z", self.z, "j")):
                s = Signal(span, name=f"s{axis}{k}")
                m.d.sync += s.eq(((coordinate >> d) - (1 << (WEIGHT_BITS - 1)))[:span])
                i0 = s[WEIGHT_BITS:] & mask
                m.d.sync += [sample[f"{index}0"].eq(i0),
                             sample[f"{index}1"].eq((i0 + 1)[:size_bits] & mask),
                             getattr(self, f"f{axis}")[k].eq(s[:WEIGHT_BITS])]
        return m


class Sharpen(wiring.Component):
    """A bilinear weight sharpened where the texture is magnified: ``golden.shading.sharpen``.

    One stage, the shift and the clamp; ``pipelined``, two, the clamp in the second. One
    weight per clock. Whole octaves are a shift; ``fractional`` ones, the anisotropic
    filter's, take a product by ``golden.logarithm.EXP2_TABLE``'s entry first, and pipelined
    four stages: the table's entry, the product, the shift, the clamp.

    Parameters
    ----------
    pipelined : bool
    fractional : bool
        The magnification's fraction bits read (default False: they must be 0).
    multipliers : bool
        A fractional product as ``*`` (default), or else in the fabric.

    Members
    -------
    f : In(WEIGHT_BITS)
    magnify : In(magnify_shape())
        LOG_FRAC fraction bits.
    w : Out(WEIGHT_BITS + 1)
    """

    def __init__(self, pipelined=False, fractional=False, multipliers=True):
        self._pipelined = pipelined
        self._fractional = fractional
        self._multipliers = multipliers
        super().__init__({"f": In(WEIGHT_BITS), "magnify": In(magnify_shape()),
                          "w": Out(_WEIGHT)})

    @staticmethod
    def latency_for(pipelined=False, fractional=False, multipliers=True):
        if not pipelined:
            return 1
        return 4 if fractional else 2

    @property
    def latency(self):
        return self.latency_for(self._pipelined, self._fractional)

    def elaborate(self, platform):
        m = Module()
        half = 1 << (WEIGHT_BITS - 1)
        octaves = self.magnify[LOG_FRAC:]
        sharp = Signal(signed(WEIGHT_BITS + MAGNIFY_LIMIT + 2 +
                              (EXP2_BITS + 1 if self._fractional else 0)))
        step = "sync" if self._pipelined else "comb"
        if self._fractional:
            entry = Signal(range(1 << (EXP2_BITS + 1)))
            with m.Switch(self.magnify[:LOG_FRAC]):
                for f, value in enumerate(EXP2_TABLE):
                    with m.Case(f):
                        m.d.comb += entry.eq(value)
            centred = self.f - half
            if self._pipelined:
                held = [Signal.like(entry, name="entry"), Signal(signed(WEIGHT_BITS + 1),
                                                                 name="centred"),
                        Signal.like(octaves, name="octaves")]
                m.d.sync += [held[0].eq(entry), held[1].eq(centred), held[2].eq(octaves)]
                entry, centred, octaves = held
            product = Signal(signed(WEIGHT_BITS + EXP2_BITS + 2))
            m.d[step] += product.eq(centred * entry if self._multipliers else
                                    sum(Mux(entry[i], centred, 0) << i
                                        for i in range(len(entry))))
            if self._pipelined:
                held = Signal.like(octaves, name="octaves_product")
                m.d.sync += held.eq(octaves)
                octaves = held
            scaled = ((product << octaves) >> EXP2_BITS) + half
        else:
            scaled = ((self.f - half) << octaves) + half
        m.d[step] += sharp.eq(scaled)
        m.d.sync += self.w.eq(Mux(sharp < 0, 0, Mux(sharp > 2 * half, 2 * half, sharp)))
        return m


class TextureBanks(wiring.Component):
    """The 2 x 2 texels of both levels of a trilinear sample, from the eight block RAMs of
    :func:`texture_banks`.

    Three stages: the banks' addresses, read; the eight words registered as they leave the
    banks; the words sorted into place. One sample per clock. ``pipelined`` adds three, for a
    clock of several pixel clocks: each bank is cut into :class:`hdl.rom.ROM` s of
    ``hdl.rom.DEPTH`` words, its address registered and then registered again for each ROM
    before it fans out to the ROM's block RAMs, and the ROMs' words leave through a register
    before the multiplexer that joins a tall bank.

    Parameters
    ----------
    texture : golden.shading.Texture
    pipelined : bool

    Members
    -------
    samples : In(ArrayLayout(footprint, 2))
        Level d's footprint and the other level's, whose level has the other parity.
    texels : Out(ArrayLayout(ArrayLayout(24, 4), 2))
        Each footprint's texels, packed RGB, texel (i_a, j_b) at a + 2·b.
    """

    def __init__(self, texture, pipelined=False):
        self._texture = texture
        self._pipelined = pipelined
        super().__init__({"samples": In(data.ArrayLayout(_footprint(texture), 2)),
                          "texels": Out(data.ArrayLayout(data.ArrayLayout(24, 4), 2))})

    @staticmethod
    def latency_for(texture, pipelined=False):
        return 6 if pipelined else 3

    @property
    def latency(self):
        return self.latency_for(self._texture, self._pipelined)

    def elaborate(self, platform):
        m = Module()
        size_bits = self._texture.size_bits
        banks, bases = texture_banks(self._texture)
        addrs = {}
        for k, sample in enumerate(self.samples):
            for bank in range(4):
                i = Mux(sample.i0[0] == (bank & 1), sample.i0, sample.i1)
                j = Mux(sample.j0[0] == (bank >> 1), sample.j0, sample.j1)
                addr = Signal(range(max(len(banks[0, 0]), len(banks[1, 0]), 2)),
                              name=f"addr{k}_{bank}")
                with m.Switch(sample.level):
                    for d, base in enumerate(bases):
                        with m.Case(d):
                            m.d.comb += addr.eq(base + ((j >> 1) << (size_bits - 1 - d)) +
                                                (i >> 1))
                addrs[k, bank] = addr
        words = {}
        parity = self.samples[0].level[0]
        for p in (0, 1):
            for bank in range(4):
                # Level d's banks are its parity's; the other level's the other's.
                addr = Signal.like(addrs[0, bank], name=f"addr_{p}_{bank}")
                chosen = Mux(parity == p, addrs[0, bank], addrs[1, bank])
                m.d["sync" if self._pipelined else "comb"] += addr.eq(chosen)
                words[p, bank] = Signal(24, name=f"word{p}_{bank}")
                init = banks[p, bank]
                if not self._pipelined:
                    m.submodules[f"tex{p}_{bank}"] = mem = Memory(
                        shape=unsigned(24), depth=max(1, len(init)), init=init)
                    port = mem.read_port(domain="sync")
                    # The words registered as they leave the banks: a tall bank is several
                    # block RAMs whose outputs a multiplexer joins, slow from the RAM's clock.
                    m.d.comb += port.addr.eq(addr)
                    m.d.sync += words[p, bank].eq(port.data)
                    continue
                # Each ROM takes the address from a register of its own, so that no one
                # register drives the whole bank's block RAMs across the die.
                chunks = []
                for c in range(0, max(1, len(init)), DEPTH):
                    m.submodules[f"tex{p}_{bank}_{c // DEPTH}"] = rom = \
                        ROM(init[c:c + DEPTH] or [0], 24)
                    m.d.sync += rom.addr.eq(addr[:len(rom.addr)])
                    chunks.append(rom.data)
                high = addr[DEPTH.bit_length() - 1:]
                held = [Signal.like(high, name=f"high{p}_{bank}_{n}") for n in range(3)]
                m.d.sync += [held[0].eq(high), held[1].eq(held[0]), held[2].eq(held[1])]
                m.d.sync += words[p, bank].eq(Array(chunks)[held[2]])
        # The parities that sort the words (d's, then each sample's i0's and j0's) wait beside
        # the read and the words' register.
        parities = Cat(parity, *(Cat(s.i0[0], s.j0[0]) for s in self.samples))
        m.submodules.parities = waiting = Delay(len(parities), self.latency - 1)
        m.d.comb += waiting.i.eq(parities)
        for k in (0, 1):
            level_parity = waiting.o[0] ^ k
            for a in (0, 1):
                for b in (0, 1):
                    bank = Cat(waiting.o[1 + 2 * k] ^ a, waiting.o[2 + 2 * k] ^ b)
                    word = Signal(24, name=f"w{k}_{a}{b}")
                    with m.Switch(Cat(bank, level_parity)):
                        for n in range(4):
                            for p in (0, 1):
                                with m.Case(n | (p << 2)):
                                    m.d.comb += word.eq(words[p, n])
                    m.d.sync += self.texels[k][a + 2 * b].eq(word)
        return m


class TexelFetch(wiring.Component):
    """Both levels' bilinear samples: :class:`TexelIndices`, then the texels from
    :class:`TextureBanks` and, beside them, the weights, level d's through :class:`Sharpen`
    where d is level 0.

    Latency ``latency``, the indices' and the banks'; one pixel per clock.

    Parameters
    ----------
    texture : golden.shading.Texture
    pipelined : bool
        :class:`TextureBanks`'s.
    fractional, multipliers : bool
        :class:`Sharpen`'s.

    Members
    -------
    level : In(range(levels))
    mx, mz : In(magnify_shape())
        Each axis's magnification, LOG_FRAC fraction bits.
    x, z : In(WEIGHT_BITS + size_bits)
        As :class:`TexelIndices`'s.
    samples : Out(ArrayLayout(sample, 2))
        Level d's and the other level's texels and weights.
    """

    def __init__(self, texture, pipelined=False, fractional=False, multipliers=True):
        self._texture = texture
        self._pipelined = pipelined
        self._fractional = fractional
        self._multipliers = multipliers
        span = WEIGHT_BITS + texture.size_bits
        super().__init__({"level": In(range(len(texture.levels))),
                          "mx": In(magnify_shape()), "mz": In(magnify_shape()),
                          "x": In(span), "z": In(span),
                          "samples": Out(data.ArrayLayout(_SAMPLE, 2))})

    @staticmethod
    def latency_for(texture, pipelined=False, fractional=False, multipliers=True):
        return (TexelIndices.latency_for(texture) +
                TextureBanks.latency_for(texture, pipelined))

    @property
    def latency(self):
        return self.latency_for(self._texture, self._pipelined)

    def elaborate(self, platform):
        m = Module()
        m.submodules.indices = indices = TexelIndices(self._texture)
        m.submodules.banks = banks = TextureBanks(self._texture, self._pipelined)
        m.d.comb += [indices.level.eq(self.level), indices.x.eq(self.x), indices.z.eq(self.z),
                     banks.samples.eq(indices.samples)]
        # Level d's weights are sharpened where d is level 0 (at a lower level the
        # magnification is 0); the other level's never are, its weight 0 where it is level 0.
        at_zero = indices.samples[0].level == 0
        for k, sample in enumerate(self.samples):
            m.d.comb += sample.texels.eq(banks.texels[k])
            for name in ("fx", "fz"):
                weight = getattr(indices, name)[k]
                if k == 0:
                    m.submodules[f"{name}_magnify"] = magnify = Delay(
                        magnify_shape(), indices.latency)
                    m.d.comb += magnify.i.eq(getattr(self, "m" + name[1]))
                    m.submodules[f"sharpen_{name}"] = sharpen = Sharpen(
                        self._pipelined, self._fractional, self._multipliers)
                    m.d.comb += [sharpen.f.eq(weight),
                                 sharpen.magnify.eq(Mux(at_zero, magnify.o, 0))]
                    weight, depth = sharpen.w, banks.latency - sharpen.latency
                else:
                    depth = banks.latency
                m.submodules[f"{name}{k}_delay"] = delay = Delay(_WEIGHT, depth)
                m.d.comb += [delay.i.eq(weight), sample[name].eq(delay.o)]
        return m


class Bilinear(wiring.Component):
    """A bilinear sample's colour: the horizontal blends of its two rows by fx, then their
    vertical blend by fz (:class:`Lerp`), ``golden.shading``'s step 3.

    Latency ``latency``, two blends'; one sample per clock.

    Members
    -------
    sample : In(sample)
    o : Out(24)
    """

    def __init__(self, pipelined=False, multipliers=True):
        self._pipelined = pipelined
        self._multipliers = multipliers
        super().__init__({"sample": In(_SAMPLE), "o": Out(24)})

    @staticmethod
    def latency_for(pipelined=False):
        return 2 * Lerp.latency_for(**_BY_WEIGHT, pipelined=pipelined)

    @property
    def latency(self):
        return self.latency_for(self._pipelined)

    def elaborate(self, platform):
        m = Module()
        texels = self.sample.texels
        blend = dict(_BY_WEIGHT, pipelined=self._pipelined, multipliers=self._multipliers)
        m.submodules.top = top = Lerp(**blend)
        m.submodules.bottom = bottom = Lerp(**blend)
        m.submodules.vertical = vertical = Lerp(**blend)
        m.submodules.fz_delay = fz = Delay(_WEIGHT, top.latency)
        m.d.comb += [top.a.eq(texels[0]), top.b.eq(texels[1]), top.w.eq(self.sample.fx),
                     bottom.a.eq(texels[2]), bottom.b.eq(texels[3]),
                     bottom.w.eq(self.sample.fx), fz.i.eq(self.sample.fz),
                     vertical.a.eq(top.o), vertical.b.eq(bottom.o), vertical.w.eq(fz.o),
                     self.o.eq(vertical.o)]
        return m


class Trilinear(wiring.Component):
    """The trilinear blend of ``golden.shading``'s step 4: the two levels' :class:`Bilinear`
    samples, then their blend by t.

    Latency ``latency``; one pixel per clock.

    Members
    -------
    samples : In(ArrayLayout(sample, 2))
        Level d's, then the other level's.
    t : In(LOG_FRAC)
        The other level's weight, ``LOG_FRAC`` fraction bits.
    o : Out(24)
    """

    def __init__(self, pipelined=False, multipliers=True):
        self._pipelined = pipelined
        self._multipliers = multipliers
        super().__init__({"samples": In(data.ArrayLayout(_SAMPLE, 2)), "t": In(LOG_FRAC),
                          "o": Out(24)})

    @staticmethod
    def latency_for(pipelined=False):
        return Bilinear.latency_for(pipelined) + Lerp.latency_for(
            weight_bits=LOG_FRAC, frac_bits=LOG_FRAC, pipelined=pipelined)

    @property
    def latency(self):
        return self.latency_for(self._pipelined)

    def elaborate(self, platform):
        m = Module()
        m.submodules.trilinear = lerp = Lerp(weight_bits=LOG_FRAC, frac_bits=LOG_FRAC,
                                             pipelined=self._pipelined,
                                             multipliers=self._multipliers)
        for k, (sample, end) in enumerate(zip(self.samples, (lerp.a, lerp.b))):
            m.submodules[f"bilinear{k}"] = bilinear = Bilinear(self._pipelined,
                                                               self._multipliers)
            m.d.comb += [bilinear.sample.eq(sample), end.eq(bilinear.o)]
        m.submodules.t_delay = t = Delay(self.t.shape(), bilinear.latency)
        m.d.comb += [t.i.eq(self.t), lerp.w.eq(t.o), self.o.eq(lerp.o)]
        return m


class Sky(wiring.Component):
    """The sky's gradient of ``golden.shading``'s step 6, from V_y.

    Three stages for its weight: (V_y >> sky_pre)·``scale``, one 18 x 18 multiplier; the
    product shifted by ``SKY_SHIFT``; clamped to [0, 2**WEIGHT_BITS]. Then the blend of
    ``horizon`` and ``zenith`` (:class:`Lerp`). One pixel per clock.

    Parameters
    ----------
    formats : golden.formats.Formats

    Members
    -------
    vy : In(V_g's shape)
    scale : In(SKY_SCALE_BITS)
    horizon, zenith : In(24)
    o : Out(24)
    """

    def __init__(self, formats, pipelined=False, multipliers=True):
        self._formats = formats
        self._pipelined = pipelined
        self._multipliers = multipliers
        super().__init__({"vy": In(shape_of(formats.vg)), "scale": In(SKY_SCALE_BITS),
                          "horizon": In(24), "zenith": In(24), "o": Out(24)})

    @staticmethod
    def latency_for(formats, pipelined=False):
        return 3 + Lerp.latency_for(**_BY_WEIGHT, pipelined=pipelined)

    @property
    def latency(self):
        return self.latency_for(self._formats, self._pipelined)

    def elaborate(self, platform):
        m = Module()
        pre = sky_pre(self._formats)
        product = Signal(signed(self._formats.vg.width - pre + SKY_SCALE_BITS + 1))
        raw = Signal(signed(product.shape().width - SKY_SHIFT))
        w = Signal(_WEIGHT)
        full = 1 << WEIGHT_BITS
        m.d.sync += [product.eq((self.vy >> pre) * self.scale), raw.eq(product >> SKY_SHIFT),
                     w.eq(Mux(raw < 0, 0, Mux(raw > full, full, raw)))]
        m.submodules.blend = blend = Lerp(**_BY_WEIGHT, pipelined=self._pipelined,
                                          multipliers=self._multipliers)
        m.d.comb += [blend.a.eq(self.horizon), blend.b.eq(self.zenith), blend.w.eq(w),
                     self.o.eq(blend.o)]
        return m


class Shade(wiring.Component):
    """A pixel's colour from its surface's: an object's face colour or the ground's, hazed;
    the haze colour out of range; else the sky.

    Stages: the surface's colour, the face's or ``ground``; its blend towards ``haze`` by h
    (:class:`Lerp`); the choice. ``pipelined``, one more first: the object's faces, then
    the face's colour. Latency ``latency``; one pixel per clock.

    Parameters
    ----------
    faces : tuple of int
        Per object unit, its faces.
    object_bits, face_bits : int

    Members
    -------
    ground : In(24)
    hit, oor : In(1)
    object : In(object_bits)
    face : In(face_bits)
    face_rgb : In(ArrayLayout(24, sum(faces)))
    h : In(WEIGHT_BITS + 1)
    haze, sky : In(24)
    rgb : Out(ArrayLayout(8, 3))
        Red, green and blue.
    """

    def __init__(self, faces, object_bits, face_bits, pipelined=False, multipliers=True):
        self._pipelined = pipelined
        self._multipliers = multipliers
        self._faces = tuple(faces)
        self._object_bits = object_bits
        self._face_bits = face_bits
        super().__init__({
            "ground": In(24), "hit": In(1), "oor": In(1),
            "object": In(object_bits), "face": In(face_bits),
            "face_rgb": In(data.ArrayLayout(24, max(1, sum(self._faces)))),
            "h": In(_WEIGHT), "haze": In(24), "sky": In(24),
            "rgb": Out(data.ArrayLayout(8, 3)),
        })

    @staticmethod
    def latency_for(faces, object_bits, face_bits, pipelined=False):
        return int(pipelined) + 1 + Lerp.latency_for(**_BY_WEIGHT, pipelined=pipelined) + 1

    @property
    def latency(self):
        return self.latency_for(self._faces, self._object_bits, self._face_bits,
                                self._pipelined)

    def elaborate(self, platform):
        m = Module()
        inputs = {name: getattr(self, name) for name in ("ground", "hit", "oor", "h", "sky")}
        colour = Signal(24, name="surface_colour")
        if not self._pipelined:
            m.d.comb += colour.eq(self.ground)
            first = 0
            for j, count in enumerate(self._faces):
                for f in range(count):
                    with m.If((self.object == j + 1) & (self.face == f)):
                        m.d.comb += colour.eq(self.face_rgb[first + f])
                first += count
        else:
            # One stage more: the object's faces registered, then its face, each through a
            # balanced multiplexer, where the chain of comparisons above crosses the die.
            held = {name: Signal.like(value, name=f"{name}_held")
                    for name, value in inputs.items()}
            m.d.sync += [held[name].eq(value) for name, value in inputs.items()]
            inputs = held
            m.d.comb += colour.eq(held["ground"])
            widest = max(self._faces, default=0)
            if widest:
                entries = 2 ** self._object_bits
                rows, counts, first = [Const(0, 24 * widest)], [0], 0
                for count in self._faces:
                    rows.append(Cat(*(self.face_rgb[first + f] for f in range(count)),
                                    Const(0, 24 * (widest - count))))
                    counts.append(count)
                    first += count
                rows += [rows[0]] * (entries - len(rows))
                counts += [0] * (entries - len(counts))
                row = Signal(data.ArrayLayout(24, widest), name="object_faces")
                face = Signal.like(self.face, name="face_held")
                on = Signal(name="on_a_face")
                m.d.sync += [
                    row.eq(Array(rows)[self.object]),
                    face.eq(self.face),
                    on.eq(self.face < Array(Const(c, self._face_bits + 1)
                                            for c in counts)[self.object]),
                ]
                with m.If(on):
                    m.d.comb += colour.eq(Array(row[f] for f in range(widest))[face])
        # The surface's colour registered, and beside it the haze's weight and what the
        # choice waits for.
        shaded, h = Signal(24), Signal(_WEIGHT)
        waiting = data.StructLayout({"hit": 1, "oor": 1, "sky": 24})
        m.submodules.hazed = hazed = Lerp(**_BY_WEIGHT, pipelined=self._pipelined,
                                          multipliers=self._multipliers)
        m.submodules.waiting = wait = Delay(waiting, hazed.latency)
        m.d.sync += [shaded.eq(colour), h.eq(inputs["h"]), wait.i.hit.eq(inputs["hit"]),
                     wait.i.oor.eq(inputs["oor"]), wait.i.sky.eq(inputs["sky"])]
        m.d.comb += [hazed.a.eq(shaded), hazed.b.eq(self.haze), hazed.w.eq(h)]
        final = Mux(wait.o.hit, hazed.o, Mux(wait.o.oor, self.haze, wait.o.sky))
        m.d.sync += self.rgb.eq(Cat(final[16:24], final[8:16], final[0:8]))
        return m


class ColourStage(wiring.Component):
    """Each pixel's colour from its answer, V_g and the frame's colour registers.

    The components in order: :class:`Log2` of lambda and of |V_y|; :class:`LevelOfDetail`
    (and :class:`HazeWeight` beside it); :class:`TexelFetch`, whose texture and mip levels are
    read-only block RAMs (:func:`texture_banks`), eight reads a clock, the 2 x 2 texels of both
    levels; :class:`Trilinear`; and :class:`Shade`. The sky's gradient (:class:`Sky`) is
    computed beside them. Latency ``latency``, their sum (:meth:`latency_for`); one pixel per
    clock; the weights and rounding are ``golden.shading``'s.

    With ``taps`` (M, a power of two from 2), the anisotropic filter: a pixel's inputs held
    for ``clocks`` clocks (N >= M), :class:`hdl.footprint.Footprint` replaces the level of
    detail, and on the pixel's clock i < M the texel fetch and the trilinear blend take tap i
    (:class:`hdl.footprint.TapPoint`); after tap M - 1 the taps' rounded mean is registered,
    and held for the pixel's N clocks, for the shading, whose other inputs wait M clocks more.

    Parameters
    ----------
    formats : golden.formats.Formats
    texture : golden.shading.Texture
    faces : tuple of int
        Per object unit, its faces (twice its slabs).
    object_bits, face_bits : int
        Widths of the answer's object and face.
    pipelined : bool
        :class:`TextureBanks`'s, for a clock of several pixel clocks.
    multipliers : bool
        :class:`Lerp`'s, for its nine blends, and :class:`Sharpen`'s.
    taps : int
        0, the isotropic filter, or M.
    surfaces, clocks : int
        With taps: the surface units, and N.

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

    With taps, also:

    vx, vz : In(V_g's shape)
    surface : In(range(max(surfaces, 2)))
    clock : In(range(clocks))
        The clock of the pixel at the inputs, 0 to N - 1.
    steps : In(ArrayLayout(hdl.footprint.STEP_LAYOUT, surfaces))
    a : In(ArrayLayout(A's shape, 4))
        As :class:`hdl.footprint.Footprint`'s.
    """

    def __init__(self, formats, texture, faces=(), object_bits=1, face_bits=1,
                 pipelined=False, multipliers=True, taps=0, surfaces=1, clocks=1):
        if taps and (taps & (taps - 1) or not 2 <= taps <= clocks):
            raise ValueError(f"taps must be 0 or a power of two from 2 to the clocks a pixel, "
                             f"{clocks}, not {taps!r}")
        self._pipelined = pipelined
        self._multipliers = multipliers
        self._formats = formats
        self._texture = texture
        self._faces = tuple(faces)
        self._object_bits = object_bits
        self._face_bits = face_bits
        self._taps = taps
        self._surfaces = surfaces
        self._clocks = clocks
        super().__init__(self.signature_for(formats, texture, faces, object_bits, face_bits,
                                            taps=taps, surfaces=surfaces, clocks=clocks))

    @staticmethod
    def signature_for(formats, texture, faces=(), object_bits=1, face_bits=1, pipelined=False,
                      multipliers=True, taps=0, surfaces=1, clocks=1):
        """The ports of the stage these parameters build."""
        point = shape_of(formats.point)
        members = {
            "hit": In(1), "oor": In(1),
            "object": In(object_bits), "face": In(face_bits),
            "lam": In(shape_of(formats.lam)), "x": In(point), "z": In(point),
            "vy": In(shape_of(formats.vg)),
            "lod_offset": In(signed(OFFSET_BITS)), "haze_offset": In(signed(OFFSET_BITS)),
            "haze_on": In(1), "sky_scale": In(SKY_SCALE_BITS),
            "sky_horizon": In(24), "sky_zenith": In(24), "haze": In(24),
            "face_rgb": In(data.ArrayLayout(24, max(1, sum(faces)))),
            "rgb": Out(data.ArrayLayout(8, 3)),
        }
        if taps:
            members.update({
                "vx": In(shape_of(formats.vg)), "vz": In(shape_of(formats.vg)),
                "surface": In(range(max(surfaces, 2))), "clock": In(range(max(clocks, 2))),
                "steps": In(data.ArrayLayout(STEP_LAYOUT, max(surfaces, 1))),
                "a": In(data.ArrayLayout(shape_of(formats.coef), 4)),
            })
        return wiring.Signature(members)

    @staticmethod
    def latency_for(formats, texture, faces=(), object_bits=1, face_bits=1, pipelined=False,
                    multipliers=True, taps=0, surfaces=1, clocks=1):
        """Stages from the inputs to ``rgb`` of the stage these parameters build."""
        detail = Footprint.LATENCY + TapPoint.latency if taps else \
            LevelOfDetail.latency_for(formats, len(texture.levels), pipelined)
        return (Log2.latency_for(width=formats.lam.width) + detail +
                TexelFetch.latency_for(texture, pipelined) + Trilinear.latency_for(pipelined) +
                taps + Shade.latency_for(tuple(faces), object_bits, face_bits, pipelined))

    @property
    def latency(self):
        return self.latency_for(self._formats, self._texture, self._faces, self._object_bits,
                                self._face_bits, self._pipelined, taps=self._taps)

    def elaborate(self, platform):
        m = Module()
        fm, tex = self._formats, self._texture
        m.submodules.lam_log = lam_log = Log2(width=fm.lam.width)
        m.submodules.haze_weight = haze_weight = HazeWeight(fm)
        m.submodules.fetch = fetch = TexelFetch(tex, self._pipelined, self._taps > 0,
                                                self._multipliers)
        m.submodules.filter = filter_ = Trilinear(self._pipelined, self._multipliers)
        m.submodules.sky = sky = Sky(fm, self._pipelined, self._multipliers)
        m.submodules.shade = shade = Shade(self._faces, self._object_bits, self._face_bits,
                                           self._pipelined, self._multipliers)
        m.d.comb += [
            lam_log.x.eq(self.lam),
            haze_weight.lam_log.eq(lam_log.log), haze_weight.offset.eq(self.haze_offset),
            haze_weight.on.eq(self.haze_on),
            filter_.samples.eq(fetch.samples),
            sky.vy.eq(self.vy), sky.scale.eq(self.sky_scale),
            sky.horizon.eq(self.sky_horizon), sky.zenith.eq(self.sky_zenith),
            shade.face_rgb.eq(self.face_rgb), shade.haze.eq(self.haze), self.rgb.eq(shade.rgb),
        ]
        # Only X's and Z's bits that reach a texel wait: in level 0's texels, with
        # WEIGHT_BITS of fraction, modulo the texture's side.
        shift = fm.pos.frac_bits + tex.texel_exp - WEIGHT_BITS
        span = WEIGHT_BITS + tex.size_bits
        point = {"x": self.x[shift:shift + span], "z": self.z[shift:shift + span]}
        waits = {}
        if self._taps:
            fetch_at, t_from = self._anisotropic(m, lam_log, fetch, point, waits)
        else:
            fetch_at, t_from = self._isotropic(m, lam_log, fetch, point, waits)
        # The stages at which the shading takes its inputs; what it takes from further back
        # waits for it.
        filtered_at = fetch_at + fetch.latency + filter_.latency
        shade_at = filtered_at + self._taps
        if self._taps:
            self._mean(m, filter_.o, shade.ground, filtered_at)
        else:
            m.d.comb += shade.ground.eq(filter_.o)
        waits.update({
            "t": (filter_.t, t_from, fetch.latency),
            "h": (shade.h, haze_weight.h, shade_at - lam_log.latency - haze_weight.latency),
            "sky": (shade.sky, sky.o, shade_at - sky.latency),
            **{name: (getattr(shade, name), getattr(self, name), shade_at)
               for name in ("hit", "oor", "object", "face")},
        })
        for name, (port, value, depth) in waits.items():
            m.submodules[f"{name}_delay"] = delay = Delay(port.shape(), depth)
            m.d.comb += [delay.i.eq(value), port.eq(delay.o)]
        return m

    def _isotropic(self, m, lam_log, fetch, point, waits):
        """The level of detail of L(lambda) and L(|V_y|); returns the stage at which the
        fetch takes its inputs, and the trilinear weight there."""
        fm, tex = self._formats, self._texture
        m.submodules.vy_log = vy_log = Log2(width=fm.vg.width)
        m.submodules.detail = detail = LevelOfDetail(fm, len(tex.levels), self._pipelined)
        magnify = detail.magnify << LOG_FRAC
        m.d.comb += [
            vy_log.x.eq(Mux(self.vy < 0, -self.vy, self.vy)),
            detail.lam_log.eq(lam_log.log), detail.vy_log.eq(vy_log.log),
            detail.offset.eq(self.lod_offset),
            fetch.level.eq(detail.level), fetch.mx.eq(magnify), fetch.mz.eq(magnify),
        ]
        fetch_at = lam_log.latency + detail.latency
        for axis in "xz":
            waits[axis] = (getattr(fetch, axis), point[axis], fetch_at)
        return fetch_at, detail.t

    def _anisotropic(self, m, lam_log, fetch, point, waits):
        """The footprint, then each clock's tap; returns the stage at which the fetch takes
        its inputs, and the trilinear weight there."""
        fm, tex = self._formats, self._texture
        m.submodules.footprint = footprint = Footprint(fm, len(tex.levels), tex.size_bits,
                                                       self._surfaces, self._taps)
        m.d.comb += [footprint.lam_log.eq(lam_log.log), footprint.steps.eq(self.steps),
                     footprint.a.eq(self.a), footprint.lod_offset.eq(self.lod_offset)]
        for name in ("lam", "vx", "vz", "surface"):
            waits[name] = (getattr(footprint, name), getattr(self, name), lam_log.latency)
        at = lam_log.latency + footprint.latency
        m.submodules.tap_delay = tap = Delay(self.clock.shape(), at)
        m.d.comb += tap.i.eq(self.clock)
        for axis in "xz":
            m.submodules[f"tap_{axis}"] = place = TapPoint(len(point[axis]), self._taps)
            m.d.comb += [place.s.eq(getattr(footprint, "s" + axis)), place.k.eq(footprint.k),
                         place.tap.eq(tap.o[:len(place.tap)]),
                         getattr(fetch, axis).eq(place.o)]
            waits[axis] = (place.x, point[axis], at)
        fetch_at = at + TapPoint.latency
        waits.update({
            "level": (fetch.level, footprint.level, TapPoint.latency),
            "mx": (fetch.mx, footprint.mx, TapPoint.latency),
            "mz": (fetch.mz, footprint.mz, TapPoint.latency),
        })
        m.submodules.t_early = t = Delay(footprint.t.shape(), TapPoint.latency)
        m.d.comb += t.i.eq(footprint.t)
        return fetch_at, t.o

    def _mean(self, m, colour, ground, filtered_at):
        """The taps' rounded mean per channel, registered after tap M - 1 and held."""
        taps = self._taps
        m.submodules.tap_out_delay = tap = Delay(self.clock.shape(), filtered_at)
        m.d.comb += tap.i.eq(self.clock)
        mean = []
        for ch in range(3):
            lo = 8 * (2 - ch)
            total = Signal(8 + taps.bit_length(), name=f"taps_sum{ch}")
            running = Signal.like(total, name=f"taps_running{ch}")
            m.d.comb += total.eq(Mux(tap.o == 0, 0, running) + colour[lo:lo + 8])
            m.d.sync += running.eq(total)
            kept = Signal(8, name=f"taps_mean{ch}")
            with m.If(tap.o == taps - 1):
                m.d.sync += kept.eq((total + (taps >> 1)) >> (taps.bit_length() - 1))
            mean.append(kept)
        m.d.comb += ground.eq(Cat(mean[2], mean[1], mean[0]))

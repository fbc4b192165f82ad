"""The colour stage against golden.shading.shade: random answers over the whole range of every
input, on small and full-size textures, in Amaranth's simulator; and its components against
golden.shading's functions."""

from dataclasses import replace

import numpy as np
import pytest

from golden.artwork import default_texture_image
from golden.colour_registers import ColourRegisters
from golden.formats import Formats
from golden.footprint import K_BITS, S_LIMIT
from golden.logarithm import LOG_FRAC, LOG_MANTISSA_BITS, log2_fixed
from golden.shading import (COLOUR_FIELDS, HAZE_ENTRIES, MAGNIFY_LIMIT, OFFSET_BITS,
                            SKY_SCALE_BITS, WEIGHT_BITS, Texture, lerp, pack_rgb, shade, sharpen)
from golden.shading import _blend, _lanes
from hdl.colour import ColourStage, Lerp, Log2, Sharpen, texture_banks
from tests.rtl import footprint_constants, run_pipeline


F = Formats()



def random_answers(rng, n, faces):
    """n pixels' answers: hits, out of range and sky; lambda log-uniform over its range."""
    kind = rng.integers(0, 3, n)
    lam = np.minimum((2.0 ** rng.uniform(0, F.lam.width, n)).astype(np.int64), F.lam.max_int)
    obj = rng.integers(0, len(faces) + 1, n) * (rng.random(n) < 0.3)
    face = np.array([rng.integers(0, faces[o - 1]) if o else 0 for o in obj])
    span = 1 << int(rng.integers(20, F.point.width - 1))
    vy = rng.integers(F.vg.min_int, F.vg.max_int + 1, n)
    vy[: n // 8] = rng.integers(-64, 64, n // 8)
    return {"hit": kind == 0, "oor": kind == 1, "object": obj, "face": face,
            "lam": np.where(kind == 0, lam, 0),
            "x": rng.integers(-span, span, n), "z": rng.integers(-span, span, n)}, vy


def vg_of(vy):
    """V_g whose Y is ``vy``: the isotropic filter reads no other."""
    return np.stack([np.zeros_like(vy), vy, np.zeros_like(vy)], axis=-1)


def random_registers(rng, faces):
    def colour():
        return tuple(int(c) for c in rng.integers(0, 256, 3))
    half = 1 << (OFFSET_BITS - 1)
    return ColourRegisters(
        lod_offset=int(rng.integers(-half // 4, half // 4)),
        haze_offset=int(rng.integers(-HAZE_ENTRIES, HAZE_ENTRIES)),
        haze_on=bool(rng.integers(0, 2)),
        sky_scale=int(rng.integers(0, 1 << SKY_SCALE_BITS)),
        sky_horizon=colour(), sky_zenith=colour(), haze=colour(),
        faces=tuple(tuple(colour() for _ in range(n)) for n in faces))


def rtl_shade(texture, faces, raw, colour, vy, pipelined=False, multipliers=True):
    dut = ColourStage(F, texture, faces, object_bits=3, face_bits=4, pipelined=pipelined,
                      multipliers=multipliers)
    n = len(vy)
    inputs = [[(dut.hit, int(raw["hit"][i])), (dut.oor, int(raw["oor"][i])),
               (dut.object, int(raw["object"][i])), (dut.face, int(raw["face"][i])),
               (dut.lam, int(raw["lam"][i])), (dut.x, int(raw["x"][i])),
               (dut.z, int(raw["z"][i])), (dut.vy, int(vy[i]))] for i in range(n)]
    got = run_pipeline(dut, inputs, {name: dut.rgb[i] for i, name in enumerate(COLOUR_FIELDS)},
                       dut.latency, colour_constants(dut, colour))
    return {name: np.array([g[name] for g in got]) for name in COLOUR_FIELDS}


def colour_constants(dut, colour):
    """The colour stage's per-frame registers ``colour`` as run_pipeline's constants."""
    constants = [(dut.lod_offset, colour.lod_offset), (dut.haze_offset, colour.haze_offset),
                 (dut.haze_on, int(colour.haze_on)), (dut.sky_scale, colour.sky_scale),
                 (dut.sky_horizon, pack_rgb(colour.sky_horizon)),
                 (dut.sky_zenith, pack_rgb(colour.sky_zenith)), (dut.haze, pack_rgb(colour.haze))]
    flat = [c for face in colour.faces for c in face]
    return constants + [(dut.face_rgb[i], pack_rgb(c)) for i, c in enumerate(flat)]


def test_lerp_hand_worked():
    # 100 + ((200 - 100)·128 + 128) >> 8 = 100 + 12928 >> 8 = 100 + 50 = 150
    assert lerp(100, 200, 128) == 150
    # 200 + ((100 - 200)·1 + 128) >> 8 = 200 + (28 >> 8) = 200
    assert lerp(200, 100, 1) == 200
    # 200 + ((100 - 200)·255 + 128) >> 8 = 200 + (-25372 >> 8) = 200 - 100 = 100
    assert lerp(200, 100, 255) == 100
    # The full weight 256 gives b exactly: 10 + (245·256 + 128) >> 8 = 255
    assert lerp(10, 255, 256) == 255


@pytest.mark.parametrize("bits", [WEIGHT_BITS, LOG_FRAC])
def test_lane_blend_is_lerp_of_each_channel(bits):
    # shade() blends the three channels in one word; each must be the channel's own blend,
    # a + (((b - a)·w + 2**(bits - 1)) >> bits), for every pair of channel values and weight.
    a, b = (x.reshape(-1) for x in np.meshgrid(np.arange(256), np.arange(256)))
    for w in range((1 << bits) + 1):
        # Three different channels a word: (a, b, 255 - a) blended towards (b, a, 255 - b).
        starts, ends = (a, b, 255 - a), (b, a, 255 - b)
        got = _blend(_lanes(np.stack(starts, axis=-1)), _lanes(np.stack(ends, axis=-1)), w, bits)
        for i, (x, y) in enumerate(zip(starts, ends)):
            want = x + (((y - x) * w + (1 << (bits - 1))) >> bits)
            assert np.array_equal((got >> (16 * i)) & 0xFFFF, want), (i, w)


def rtl_log2(width, xs):
    dut = Log2(width=width)
    got = run_pipeline(dut, [[(dut.x, int(x))] for x in xs], {"log": dut.log}, dut.latency)
    return np.array([g["log"] for g in got])


@pytest.mark.parametrize("width", [F.lam.width, F.vg.width])
def test_log2_matches_golden(width):
    rng = np.random.default_rng(width)
    corners = [0, 1, 2, 3, (1 << LOG_MANTISSA_BITS) - 1, 1 << LOG_MANTISSA_BITS,
               (1 << width) - 1, 1 << (width - 1)]
    spread = np.minimum((2.0 ** rng.uniform(0, width, 300)).astype(np.int64), (1 << width) - 1)
    xs = np.concatenate([corners, spread])
    np.testing.assert_array_equal(rtl_log2(width, xs), log2_fixed(xs))


def test_log2_refuses_a_narrow_input():
    with pytest.raises(ValueError, match=rf"^log2 width must be more than {LOG_MANTISSA_BITS} "
                                         rf"bits, not {LOG_MANTISSA_BITS}$"):
        Log2.latency_for(width=LOG_MANTISSA_BITS)


@pytest.mark.parametrize("pipelined, fractional, multipliers, step",
                         [(False, False, True, 1 << LOG_FRAC), (True, False, True, 1 << LOG_FRAC),
                          (True, True, True, 1), (True, True, False, 7)])
def test_sharpen_matches_golden(pipelined, fractional, multipliers, step):
    # Whole octaves for the isotropic filter; every fraction for the anisotropic one, and
    # for its product in the fabric, every 7th.
    dut = Sharpen(pipelined, fractional, multipliers)
    pairs = [(f, m) for m in range(0, (MAGNIFY_LIMIT << LOG_FRAC) + 1, step)
             for f in range(1 << WEIGHT_BITS)]
    got = run_pipeline(dut, [[(dut.f, f), (dut.magnify, m)] for f, m in pairs], {"w": dut.w},
                       dut.latency)
    assert [g["w"] for g in got] == [int(sharpen(f, m)) for f, m in pairs]


@pytest.mark.parametrize("pipelined, multipliers", [(False, True), (True, True), (False, False),
                                                    (True, False)])
@pytest.mark.parametrize("weight_bits, frac_bits", [(WEIGHT_BITS + 1, WEIGHT_BITS),
                                                    (LOG_FRAC, LOG_FRAC)])
def test_lerp_matches_golden(weight_bits, frac_bits, pipelined, multipliers):
    rng = np.random.default_rng(weight_bits)
    n = 400
    a, b = rng.integers(0, 256, (n, 3)), rng.integers(0, 256, (n, 3))
    w = rng.integers(0, min(1 << weight_bits, (1 << frac_bits) + 1), n)
    w[:2] = 0, min((1 << weight_bits) - 1, 1 << frac_bits)
    dut = Lerp(weight_bits=weight_bits, frac_bits=frac_bits, pipelined=pipelined,
               multipliers=multipliers)
    got = run_pipeline(dut, [[(dut.a, pack_rgb(a[i])), (dut.b, pack_rgb(b[i])), (dut.w, int(w[i]))]
                             for i in range(n)], {"o": dut.o}, dut.latency)
    want = lerp(a, b, w[:, None], frac_bits)
    assert [g["o"] for g in got] == [pack_rgb(c) for c in want]


def test_banks_hold_every_texel_once():
    image = np.random.default_rng(1).integers(0, 256, (8, 8, 3), dtype=np.uint8)
    texture = Texture(image, 0)
    banks, bases = texture_banks(texture)
    for d, level in enumerate(texture.levels):
        n = level.shape[0]
        for j in range(n):
            for i in range(n):
                word = banks[d % 2, (i & 1) | ((j & 1) << 1)][
                    bases[d] + (j >> 1) * (n // 2) + (i >> 1)]
                assert word == pack_rgb(level[j, i])


@pytest.mark.parametrize("size, texel_exp, seed, pipelined, multipliers",
                         [(4, -4, 1, False, True), (16, 0, 2, False, True),
                          (32, 8, 3, False, True), (16, 0, 5, True, True),
                          (16, 0, 6, False, False)])
def test_colour_stage_matches_golden(size, texel_exp, seed, pipelined, multipliers):
    rng = np.random.default_rng(seed)
    texture = Texture(rng.integers(0, 256, (size, size, 3), dtype=np.uint8), texel_exp)
    faces = (6, 10)
    raw, vy = random_answers(rng, 300, faces)
    colour = random_registers(rng, faces)
    want = shade(raw, colour, texture, F, vg_of(vy))
    got = rtl_shade(texture, faces, raw, colour, vy, pipelined, multipliers)
    for name in COLOUR_FIELDS:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


# Pipelined, the full-size texture's even banks are three block RAMs' words apiece, each
# registered before the multiplexer that joins them.
@pytest.mark.parametrize("pipelined", [False, True])
def test_colour_stage_full_size_texture(pipelined):
    rng = np.random.default_rng(4)
    texture = Texture(default_texture_image(), 2)
    raw, vy = random_answers(rng, 200, (6,))
    colour = random_registers(rng, (6,))
    want = shade(raw, colour, texture, F, vg_of(vy))
    got = rtl_shade(texture, (6,), raw, colour, vy, pipelined)
    for name in COLOUR_FIELDS:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


def random_anisotropic(rng, n, faces, surfaces):
    """n pixels' answers and V_g as random_answers gives them, each on one of ``surfaces``;
    the anisotropic filter's registers: random (K, S), a random rotation's A, and a level
    offset about the example scenes'."""
    raw, vy = random_answers(rng, n, faces)
    raw["surface"] = rng.integers(0, surfaces, n)
    vg = np.stack([rng.integers(F.vg.min_int, F.vg.max_int + 1, n), vy,
                   rng.integers(F.vg.min_int, F.vg.max_int + 1, n)], axis=-1)
    vg[: n // 4, 0] >>= rng.integers(0, 20, n // 4)
    limit = 1 << (K_BITS - 1)
    steps = tuple((int(rng.integers(-limit + 1, limit)), int(rng.integers(0, S_LIMIT + 1)),
                   int(rng.integers(-limit + 1, limit)), int(rng.integers(0, S_LIMIT + 1)))
                  for _ in range(surfaces))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    a = [int(x) for x in F.coef.quantize(q).ravel()]
    return raw, vg, steps, a


def rtl_shade_taps(texture, faces, raw, colour, vg, a, taps, clocks, surfaces):
    """The anisotropic colour stage: each pixel's inputs held for ``clocks`` clocks, the clock
    counted beside them; the output on every clock of each pixel's window."""
    dut = ColourStage(F, texture, faces, object_bits=3, face_bits=4, pipelined=True,
                      taps=taps, surfaces=surfaces, clocks=clocks)
    n = len(vg)
    inputs = []
    for i in range(n):
        pixel = [(dut.hit, int(raw["hit"][i])), (dut.oor, int(raw["oor"][i])),
                 (dut.object, int(raw["object"][i])), (dut.face, int(raw["face"][i])),
                 (dut.lam, int(raw["lam"][i])), (dut.x, int(raw["x"][i])),
                 (dut.z, int(raw["z"][i])), (dut.vx, int(vg[i, 0])), (dut.vy, int(vg[i, 1])),
                 (dut.vz, int(vg[i, 2])), (dut.surface, int(raw["surface"][i]))]
        inputs += [pixel + [(dut.clock, c)] for c in range(clocks)]
    # The clock goes on counting after the last pixel, as the raster's does.
    inputs += [[(dut.clock, c)] for c in range(clocks)]
    constants = colour_constants(dut, colour) + footprint_constants(dut, colour.steps, a)
    got = run_pipeline(dut, inputs, {name: dut.rgb[i] for i, name in enumerate(COLOUR_FIELDS)},
                       dut.latency, constants)
    return {name: np.array([g[name] for g in got[:n * clocks]]).reshape(n, clocks)
            for name in COLOUR_FIELDS}


@pytest.mark.parametrize("taps, clocks, size, seed", [(2, 2, 16, 1), (2, 3, 4, 2),
                                                      (4, 4, 32, 3), (8, 8, 16, 4)])
def test_anisotropic_colour_stage_matches_golden(taps, clocks, size, seed):
    # Every clock of every pixel's window shows golden.shading's colour with M taps.
    rng = np.random.default_rng(seed)
    texture = Texture(rng.integers(0, 256, (size, size, 3), dtype=np.uint8), 0)
    faces, surfaces = (6, 10), 3
    raw, vg, steps, a = random_anisotropic(rng, 200, faces, surfaces)
    # The haze off, so that every textured pixel shows its taps' mean unblended.
    colour = replace(random_registers(rng, faces), steps=steps, haze_on=False,
                     lod_offset=int(rng.integers(-1400, -600)))
    want = shade(raw, colour, texture, F, vg, a, taps)
    got = rtl_shade_taps(texture, faces, raw, colour, vg, a, taps, clocks, surfaces)
    for name in COLOUR_FIELDS:
        np.testing.assert_array_equal(got[name], np.repeat(want[name][:, None], clocks, 1),
                                      err_msg=name)

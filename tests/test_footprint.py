"""golden.footprint, the anisotropic filter's footprint in integers, against a hand-worked view
and against the float design's footprint (golden.reference.footprint) over whole frames: its
level, its taps, their spacing and level 0's boxes; the anisotropic colour stage of
golden.shading against the float design of the same filter (golden.anisotropic); and
hdl.footprint against golden.footprint in Amaranth's simulator."""

import math
from dataclasses import replace

import numpy as np
import pytest

from golden.anisotropic import anisotropic_float
from golden.colour_registers import colour_registers, step_register, step_registers
from golden.fixed import colour_fixed, frame_registers, rotate, trace_fixed_raw, view_vectors
from golden.footprint import K_BITS, S_LIMIT, footprint_fixed
from golden.formats import Formats
from golden.logarithm import LOG_FRAC, exp2_scale, log2_fixed
from golden.psnr import psnr
from golden.reference import footprint, trace_float
from golden.render import point_sampled
from golden.scene import load_scene
from golden.shading import MAGNIFY_LIMIT, WEIGHT_BITS
from hdl.footprint import Footprint
from tests.rtl import footprint_constants, run_pipeline


F = Formats()
ONE = 1 << LOG_FRAC


def test_step_register_hand_worked():
    # k = 0.01: K = round(0.01·2**(S + 16 - 17)) must stay within 2**17 - 1 = 131071, so
    # 2**(S - 1) <= 1.3e7, S = 24 and K = round(0.01·2**23) = 83886.
    assert step_register(0.01, F) == (83886, 24)
    assert step_register(-0.01, F) == (-83886, 24)
    assert step_register(0.0, F) == (0, 63)
    # k = 2**18 is beyond K at S = 0 (2**18·2**-1 = 2**17): saturated.
    assert step_register(2.0 ** 18, F) == (131071, 0)


def test_footprint_hand_worked():
    # A = I, the eye 100 m above level ground, the ray V = (1, -0.1, 0): lambda = -100/-0.1 =
    # 1000. A column steps V by pitch·(0, 0, 1), n·a = 0 and k_col = 0; a row by
    # pitch·(0, -1, 0), k_row = (n·a)/F = -1/-100 = 0.01. c_row = lambda·k_row = 10, and
    # D_row = (0, -1, 0) - 10·(1, -0.1, 0) = (-10, 0, 0): with a pitch of 1 mm and 1 m
    # texels, J's columns are (0, 1) and (-10, 0) texels. The footprint is 10 x 1: n = 8 of
    # at most 8 taps, the level log2(max(1, 10/8)) = 0.32, the spacing (-1.25, 0) texels;
    # level 0's boxes 10/8 = 1.25 and 1 texels wide, neither magnified.
    a = [0] * 9
    a[0] = a[4] = a[8] = 1 << F.coef_frac
    steps = [[0, 63, *step_register(0.01, F)]]
    lod_offset = round((math.log2(1e-3) - F.lam.frac_bits - 12) * ONE)
    fp = footprint_fixed(F, [1000 << F.lam.frac_bits], [1 << F.vg_frac], [0], steps, a,
                         lod_offset, 8)
    assert int(fp["k"][0]) == 3
    assert abs(fp["lod"][0] / ONE - math.log2(1.25)) < 0.1
    spacing = [int(exp2_scale(fp["u" + axis], fp["spacing"] + (WEIGHT_BITS << LOG_FRAC))[0])
               for axis in "xz"]
    assert abs(spacing[0] / (1 << WEIGHT_BITS) + 1.25) < 0.03 and spacing[1] == 0
    assert fp["ex"][0] / ONE == pytest.approx(math.log2(1.25), abs=0.1)
    assert fp["ez"][0] / ONE == pytest.approx(0.0, abs=0.1)


def fixed_and_float(scene, taps):
    """golden.footprint's outputs and the float Jacobian in texels, (n, 2, 2), at the pixels
    whose centre rays meet the same surface in both."""
    regs = frame_registers(scene, F)
    colour = colour_registers(scene, F, anisotropic=True)
    rows, cols = np.arange(scene.height_px), np.arange(scene.width_px)
    raw = trace_fixed_raw(regs, F, rows, cols)
    vg = rotate(F, regs.a, view_vectors(regs, rows, cols))
    frame = trace_float(scene)
    jacobian = footprint(scene, frame) / scene.shading.texture.texel_m
    on = raw["hit"] & (raw["object"] == 0) & frame.hit & (frame.surface == raw["surface"]) & \
        np.isfinite(jacobian).all(axis=(-1, -2))
    steps = np.asarray(colour.steps)[raw["surface"][on]]
    fp = footprint_fixed(F, raw["lam"][on], vg[on][:, 0], vg[on][:, 2], steps, regs.a,
                         colour.lod_offset, taps)
    return fp, jacobian[on]


@pytest.mark.parametrize("path", [None, "scenes/approach.toml", "scenes/valley.toml"])
def test_footprint_against_the_float_jacobian(path):
    taps = 8
    scene = load_scene(path)
    fp, j = fixed_and_float(scene, taps)
    lengths = np.hypot(j[:, 0, :], j[:, 1, :])
    longer = np.argmax(lengths, axis=-1)
    u, w = j[np.arange(len(j)), :, longer], j[np.arange(len(j)), :, 1 - longer]
    major = lengths.max(axis=-1)
    minor = np.abs(np.linalg.det(j)) / major
    ratio = np.log2(major / minor)
    n = 2.0 ** fp["k"]
    # Where the float ratio is not within 0.15 octaves of a count's boundary, the same count.
    clear = np.abs(ratio - np.round(ratio)) > 0.15
    want_k = np.clip(np.ceil(ratio), 0, 3)
    np.testing.assert_array_equal(fp["k"][clear], want_k[clear])
    # The level within 0.15 octaves: L's 1/32 in four logarithms and the offset's rounding.
    # Only the levels that the texture has count: beyond its last, at the horizon, the area's
    # few bits of a footprint thousands of times longer than wide are not needed.
    lod = np.log2(np.maximum(minor, major / n))
    drawn = lod < len(scene.shading.texture.levels)
    np.testing.assert_allclose((fp["lod"] / ONE)[drawn], lod[drawn], atol=0.15)
    # The spacing u/n within 3 % and 2/256 texels, where the major step is clear (the float
    # lengths 2 % apart): the logarithm's 1/32 octave is 2.2 %.
    distinct = drawn & (np.abs(lengths[:, 0] - lengths[:, 1]) > 0.02 * major)
    for axis, name in enumerate("xz"):
        got = exp2_scale(fp["u" + name], fp["spacing"] + (WEIGHT_BITS << LOG_FRAC)) / \
            (1 << WEIGHT_BITS)
        want = u[:, axis] / n
        error = np.abs(got - want)[distinct]
        assert (error <= 0.03 * np.abs(major / n)[distinct] + 2 / 256).all(), error.max()
        # Level 0's box on the axis, where it is at least a tenth of the footprint's length.
        extent = np.abs(u[:, axis]) / n + np.abs(w[:, axis])
        wide = distinct & (extent > major / 10)
        np.testing.assert_allclose(fp["e" + name][wide] / ONE, np.log2(extent[wide]),
                                   atol=0.15)
    assert distinct.mean() > 0.9 and (fp["k"] > 0).any() and (fp["k"] == 3).any()


def test_sphere_takes_the_plane_below_the_eye():
    # The cruise flies over a sphere: its registers are those of the level plane that touches
    # it below the eye, at the altitude that the sphere's geometry gives.
    scene = load_scene("scenes/cruise.toml")
    (sphere,) = [s for s in scene.surfaces if not s.is_plane]
    altitude = sphere.sphere_geometry(scene.eye_position()).altitude
    eye = scene.eye_position()
    normal = sphere.sphere_geometry(eye).u
    plane = replace(sphere, kind="plane", normal=tuple(normal),
                    d_m=float(np.dot(normal, eye)) - altitude, radius_m=None)
    flat = replace(scene, surfaces=tuple(plane if s is sphere else s for s in scene.surfaces))
    k = scene.surfaces.index(sphere)
    assert step_registers(scene, F)[k] == step_registers(flat, F)[k]


@pytest.mark.parametrize("path", [None, "scenes/approach.toml", "scenes/valley.toml"])
def test_anisotropic_shade_against_the_float_design(path):
    # The colour stage's integers against the float design of the same filter, over the
    # ground that both draw, haze off: 33 dB or better at 2, 4 and 8 taps.
    scene = load_scene(path)
    scene = replace(scene, shading=replace(scene.shading, haze_m=0.0))
    raw = trace_fixed_raw(frame_registers(scene, F), F, np.arange(scene.height_px),
                          np.arange(scene.width_px))
    _, frame = point_sampled(scene)
    on = frame.hit & (frame.surface < len(scene.surfaces)) & raw["hit"] & \
        (raw["object"] == 0) & (raw["surface"] == frame.surface)
    for taps in (2, 4, 8):
        image = colour_fixed(scene, F, taps).astype(np.float64)
        assert psnr(image, anisotropic_float(scene, taps), on) > 33


def random_footprints(rng, n, surfaces):
    """n pixels' inputs over every range the footprint takes: lambda log-uniform, V_g's X and Z
    anywhere in its format, any surface; and random per-frame registers."""
    lam = np.minimum((2.0 ** rng.uniform(0, F.lam.width, n)).astype(np.int64), F.lam.max_int)
    vx, vz = (rng.integers(F.vg.min_int, F.vg.max_int + 1, n) for _ in range(2))
    vx[: n // 4] >>= rng.integers(0, 20, n // 4)
    surface = rng.integers(0, surfaces, n)
    limit = 1 << (K_BITS - 1)
    steps = [(int(rng.integers(-limit + 1, limit)), int(rng.integers(0, S_LIMIT + 1)),
              int(rng.integers(-limit + 1, limit)), int(rng.integers(0, S_LIMIT + 1)))
             for _ in range(surfaces)]
    # A's registers: a random rotation's, as the host quantizes it.
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    a = [int(x) for x in F.coef.quantize(q).ravel()]
    return lam, vx, vz, surface, steps, a


@pytest.mark.parametrize("taps, size_bits, seed", [(2, 8, 1), (4, 2, 2), (8, 6, 3)])
def test_footprint_unit_matches_golden(taps, size_bits, seed):
    # The hardware's footprint against golden.footprint and the spacing and magnifications
    # that golden.shading takes from it, every output on every pixel.
    rng = np.random.default_rng(seed)
    levels, surfaces = size_bits, 3
    lam, vx, vz, surface, steps, a = random_footprints(rng, 400, surfaces)
    lod_offset = int(rng.integers(-1400, -600))
    fp = footprint_fixed(F, lam, vx, vz, np.asarray(steps)[surface], a, lod_offset, taps)
    span = WEIGHT_BITS + size_bits
    lod = np.clip(fp["lod"], 0, (levels - 1) << LOG_FRAC)
    want = {"level": lod >> LOG_FRAC, "t": lod & (ONE - 1), "k": fp["k"],
            **{"s" + axis: exp2_scale(fp["u" + axis], fp["spacing"] + (WEIGHT_BITS << LOG_FRAC))
               & ((1 << (span + 1)) - 1) for axis in "xz"},
            **{"m" + axis: np.clip(-fp["e" + axis], 0, MAGNIFY_LIMIT << LOG_FRAC)
               for axis in "xz"}}
    assert (fp["k"] > 0).any() and (want["mx"] > 0).any() and (want["level"] > 0).any()
    dut = Footprint(F, levels, size_bits, surfaces, taps)
    constants = [(dut.lod_offset, lod_offset)] + footprint_constants(dut, steps, a)
    logs = log2_fixed(lam)
    inputs = [[(dut.lam, int(lam[i])), (dut.lam_log, int(logs[i])), (dut.vx, int(vx[i])),
               (dut.vz, int(vz[i])), (dut.surface, int(surface[i]))] for i in range(len(lam))]
    got = run_pipeline(dut, inputs, {name: getattr(dut, name) for name in want}, dut.latency,
                       constants)
    for name, values in want.items():
        np.testing.assert_array_equal([g[name] for g in got], values, err_msg=name)

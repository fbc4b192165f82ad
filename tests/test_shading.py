"""golden.shading and the modules around it: the texture and its levels, Mitchell's logarithm,
the haze table, the packing of a colour, the [shading] table's checks (golden.shading_table), the
float picture (golden.render), the filtering's measured gain and the reference's cache
(golden.psnr), against hand-worked values and independent computations."""

import math
import re
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from golden.colour_registers import colour_registers
from golden.fixed import frame_registers, trace_fixed_raw
from golden.formats import Formats
from golden import psnr
from golden.psnr import (filtering_psnr, footprint_texels, reference_file,
                         reference_image, reference_key, sharpness)
from golden.render import point_sampled, render_float, render_reference
from golden.reference import trace_float
from golden.scene import (DEFAULT_SCENE_TOML, SceneError, default_scene, load_scene,
                          parse_scene, resized)
from golden.logarithm import LOG_FRAC, log2_fixed
from golden.shading import (HAZE_ENTRIES, HAZE_LOG_RANGE, HAZE_TABLE, COLOUR_FIELDS,
                            ShadingError, Texture, pack_rgb, sharpen)
from tests.conftest import small_scene


F = Formats()


def test_mip_levels_are_rounded_means():
    image = np.zeros((4, 4, 3), dtype=np.uint8)
    image[0, 0], image[0, 1], image[1, 0], image[1, 1] = (1, 0, 255), (2, 0, 255), \
        (2, 1, 254), (2, 1, 255)
    texture = Texture(image, 0)
    assert [level.shape[0] for level in texture.levels] == [4, 2]
    # (1 + 2 + 2 + 2 + 2) >> 2 = 2; (0 + 0 + 1 + 1 + 2) >> 2 = 1; (255·3 + 254 + 2) >> 2 = 255
    assert texture.levels[1][0, 0].tolist() == [2, 1, 255]


def test_levels_of_the_default_texture_against_float_means():
    texture = default_scene().shading.texture
    for finer, coarser in zip(texture.levels, texture.levels[1:]):
        blocks = finer.astype(np.float64).reshape(coarser.shape[0], 2, coarser.shape[0], 2, 3)
        np.testing.assert_array_equal(coarser, np.floor(blocks.mean(axis=(1, 3)) + 0.5))


def test_reduced_texture_starts_at_a_coarser_level():
    image = np.random.default_rng(3).integers(0, 256, (8, 8, 3), dtype=np.uint8)
    texture = Texture(image, 1)
    smaller = texture.reduced(4)
    # Level 0 of the smaller texture is the 2 x 2 blocks' rounded means, twice as wide.
    means = np.floor(image.astype(np.float64).reshape(4, 2, 4, 2, 3).mean(axis=(1, 3)) + 0.5)
    np.testing.assert_array_equal(smaller.levels[0], means)
    assert (smaller.size, smaller.texel_m) == (4, 4.0)
    assert [level.shape[0] for level in smaller.levels] == [4, 2]
    assert texture.reduced(8) == texture
    # Beyond the texture, below the smallest size, or texels wider than 2**8 m.
    assert texture.reduced(16) is None and texture.reduced(2) is None
    assert Texture(image, 8).reduced(4) is None


@pytest.mark.parametrize("x, log", [(0, 0), (1, 0), (2, 32), (3, 51), (5, 75), (255, 255),
                                    (1 << 36, 36 * 32)])
def test_log2_hand_worked(x, log):
    # e = floor(log2 x), and the 6 bits after the leading one index round(32·log2(1 + (k +
    # 0.5)/64)): 3 = 0b11, k = 0b100000 = 32, 32·log2(1.5078) = 18.96 -> 19, L = 32 + 19;
    # 5 = 0b101, k = 0b010000 = 16, 32·log2(1.2578) = 10.59 -> 11, L = 64 + 11; 255, k = 63,
    # 32·log2(1.9922) = 31.8, at most 31: L = 7·32 + 31.
    assert LOG_FRAC == 5
    assert int(log2_fixed(x)) == log


def test_log2_is_within_its_bound():
    x = np.unique(np.geomspace(1, 2.0 ** 40, 5000).astype(np.int64))
    error = np.log2(x) - log2_fixed(x) / 32
    # Half a bin of 1/64 in the mantissa (0.0113 in log2), the table's rounding (1/64) and
    # its top entry held at 31/32: within one step of 1/32.
    assert np.abs(error).max() < 1 / 32


@pytest.mark.parametrize("f, octaves, sharp", [(200, 0, 200), (200, 1, 272), (100, 2, 16),
                                               (10, 3, 0), (128, 7, 128), (200, 0.5, 229),
                                               (100, 0.5, 88)])
def test_sharpen_hand_worked(f, octaves, sharp):
    # ((200 - 128) << 1) + 128 = 272, clamped to 256; ((100 - 128) << 2) + 128 = 16.
    # Half an octave: 2**8.5 = 362.04, so 72·362 >> 8 = 101 (101.8 floored) and
    # -28·362 >> 8 = -40 (-39.6 floored).
    assert int(sharpen(f, round(octaves * (1 << LOG_FRAC)))) == min(sharp, 256)


def test_haze_table():
    assert len(HAZE_TABLE) == HAZE_ENTRIES == 12 * 32
    assert all(a <= b for a, b in zip(HAZE_TABLE, HAZE_TABLE[1:]))
    # From under 1/256 of haze at haze_m / 512 to all of it at 8·haze_m.
    assert HAZE_TABLE[0] <= 1 and HAZE_TABLE[-1] == 256
    # At distance = haze_m, log2 = 0: entry 9·32, 256·(1 - e^-1) = 161.8 a step either way.
    i = -HAZE_LOG_RANGE[0] * 32
    assert HAZE_TABLE[i - 1] <= round(256 * (1 - math.exp(-1))) <= HAZE_TABLE[i]


@pytest.mark.parametrize("rgb, word", [((0, 0, 0), 0), ((1, 2, 3), 0x010203),
                                       ((255, 0, 128), 0xFF0080), ((255, 255, 255), 0xFFFFFF)])
def test_pack_rgb_hand_worked(rgb, word):
    assert pack_rgb(rgb) == word


@pytest.mark.parametrize("rgb", [(256, 0, 0), (0, -1, 0)])
def test_pack_rgb_refuses_a_channel_out_of_range(rgb):
    message = f"a colour's channels must be 0 to 255, not {rgb!r}"
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        pack_rgb(rgb)


@pytest.mark.parametrize("shape, message", [
    ((8, 4, 3), "t.png: a texture of 8x4 texels; it must be square, a power of two from 4 to "
                "256 on a side"),
    ((6, 6, 3), "t.png: a texture of 6x6 texels; it must be square, a power of two from 4 to "
                "256 on a side"),
    ((512, 512, 3), "t.png: a texture of 512x512 texels; it must be square, a power of two "
                    "from 4 to 256 on a side"),
])
def test_texture_refuses_sizes(shape, message):
    with pytest.raises(ShadingError, match=f"^{re.escape(message)}$"):
        Texture(np.zeros(shape, dtype=np.uint8), 0, "t.png")


def _scene_with(tmp_path, shading):
    path = tmp_path / "scene.toml"
    path.write_text(DEFAULT_SCENE_TOML + "\n[shading]\n" + shading)
    return path


def test_shading_table(tmp_path):
    image = np.random.default_rng(3).integers(0, 256, (16, 16, 3), dtype=np.uint8)
    Image.fromarray(image).save(tmp_path / "ground.png")
    scene = load_scene(_scene_with(tmp_path, 'texture = "ground.png"\ntexel_m = 0.5\n'
                                               'haze_m = 0\nhaze = [1, 2, 3]\n'))
    shading = scene.shading
    np.testing.assert_array_equal(shading.texture.levels[0], image)
    assert shading.texture.texel_exp == -1 and shading.haze_m == 0 and shading.haze == (1, 2, 3)
    assert not colour_registers(scene, F).haze_on


def test_the_built_in_texture_without_its_runway(tmp_path):
    # The runway's asphalt, (70, 70, 74), and its white paint are the runway's alone: without
    # it, neither is in the texture, and the rest is the same texels.
    scene = load_scene(_scene_with(tmp_path, "builtin_runway = false\n"))
    plain = scene.shading.texture.levels[0]
    full = default_scene().shading.texture.levels[0]
    for colour in ((70, 70, 74), (255, 255, 250)):
        assert (full == colour).all(axis=-1).any() and not (plain == colour).all(axis=-1).any()
    differ = (plain != full).any(axis=-1)
    rows, cols = np.nonzero(differ)
    # The runway is 11 texels wide, centred on row 0 (wrapping), and 200 long, columns -100
    # to 99: every one of its texels differs, and no other.
    across = np.minimum(rows, 256 - rows)
    along = np.where(cols < 128, cols, cols - 256)
    assert across.max() == 5 and along.min() == -100 and along.max() == 99
    assert differ.sum() == 11 * 200
    airfield = load_scene("scenes/airfield.toml").shading.texture
    np.testing.assert_array_equal(airfield.levels[0], plain)


@pytest.mark.parametrize("shading, message", [
    ("texel_m = 3.0", "shading.texel_m = 3.0: must be a power of two from 0.0625 to 256 metres "
                      "(the hardware shifts X and Z by it)"),
    ("texel_m = 512.0", "shading.texel_m = 512.0: must be a power of two from 0.0625 to 256 "
                        "metres"),
    ("texel_m = nan", "shading.texel_m = nan: must be a power of two from 0.0625 to 256 metres"),
    ('texture = "missing.png"', "shading.texture = '{dir}/missing.png': no such file"),
    ('texture = "notes.txt"', "shading.texture = '{dir}/notes.txt': not an image; it must be "
                              "a PNG"),
    ('texture = "photo.jpg"', "shading.texture = '{dir}/photo.jpg': a JPEG image; it must be a "
                              "PNG"),
    ('texture = "odd.png"', "odd.png: a texture of 6x6 texels; it must be square, a power of "
                            "two from 4 to 256 on a side"),
    ("haze_m = -1", "shading.haze_m = -1: must be 0 (no haze) or a finite number of metres from "
                    "1 to 1e6"),
    ("haze_m = 0.5", "shading.haze_m = 0.5: must be 0 (no haze) or a finite number of metres "
                     "from 1 to 1e6"),
    ("sky_zenith = [0, 0, 256]", "shading.sky_zenith = [0, 0, 256]: must be 3 integers, red, "
                                 "green and blue, each 0 to 255"),
    ("haze = [1.5, 0, 0]", "shading.haze = [1.5, 0, 0]: must be 3 integers, red, green and "
                           "blue, each 0 to 255"),
    ("fog = 1", "shading.fog = 1: unknown field; shading has builtin_runway, haze, haze_m, "
                "sky_horizon, sky_zenith, texel_m, texture"),
    ("builtin_runway = 0", "shading.builtin_runway = 0: must be true (the built-in texture's "
                           "runway, the default) or false (its fields and roads alone)"),
    ('texture = "odd.png"\nbuiltin_runway = false',
     "shading.builtin_runway = false: only for the built-in texture, not with texture = "
     "'odd.png'"),
])
def test_shading_table_refuses(tmp_path, shading, message):
    (tmp_path / "notes.txt").write_text("not a picture")
    Image.fromarray(np.zeros((8, 8, 3), dtype=np.uint8)).save(tmp_path / "photo.jpg")
    Image.fromarray(np.zeros((6, 6, 3), dtype=np.uint8)).save(tmp_path / "odd.png")
    path = _scene_with(tmp_path, shading + "\n")
    message = f"{path}: " + message.format(dir=tmp_path)
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        load_scene(path)


def test_point_sampling_of_a_flat_texture_is_its_colour():
    scene = default_scene()
    flat = Texture(np.full((4, 4, 3), 77, dtype=np.uint8), 2)
    scene = replace(scene, shading=replace(scene.shading, texture=flat, haze_m=0.0))
    image = render_float(scene, 1)
    frame_hit = image[-1]                      # the bottom row is all ground
    np.testing.assert_allclose(frame_hit, 77.0)


def test_filtering_gains_six_db_on_the_default_scene():
    # The fixed model's frame is the hardware's, bit for bit (tests/test_colour.py and
    # cpproc sim); the issue asks for 6 dB over point sampling.
    scene = default_scene()
    regs = frame_registers(scene, F)
    regs = replace(regs, colour=colour_registers(scene, F))
    raw = trace_fixed_raw(regs, F, np.arange(scene.height_px), np.arange(scene.width_px),
                          scene.shading.texture)
    image = np.stack([raw[name] for name in COLOUR_FIELDS], axis=-1)
    figures, _ = filtering_psnr(scene, image)
    assert figures["gain_db"] >= 6
    # Every ground pixel's footprint is longer than a texel: 300 m up, pixels of 0.19 m
    # at the nearest.
    assert [b["texels"] for b in figures["bins"]] == ["under 1", "1-4", "4-16", "over 16"]
    assert figures["bins"][0]["pixels"] == 0 and figures["bins"][0]["gain_db"] is None
    assert sum(b["pixels"] for b in figures["bins"]) == figures["ground_pixels"]
    assert all(b["gain_db"] >= 6 for b in figures["bins"][1:])


def _looking(width, height, **aircraft):
    """A small scene of the default ground, level (yaw and roll 0) unless told."""
    return small_scene(width, height, **({"yaw_deg": 0.0, "roll_deg": 0.0} | aircraft))


def test_footprint_looking_straight_down():
    # Nose down: the eye 100 m up (the eye's offset is 0.5 m behind the aircraft's origin,
    # which is now below it), the screen 1 m in front of it. The centre pixel of an odd frame
    # looks straight down, and a pixel p across is p·100/1 m on the ground both ways: its
    # footprint is 100·p / 4 texels of 4 m.
    scene = _looking(31, 23, pitch_deg=-90.0, position_m=[0.0, 100.5, 0.0])
    assert scene.eye_position()[1] == pytest.approx(100.0)
    _, frame = point_sampled(scene)
    length = footprint_texels(scene, frame)
    assert length[11, 15] == pytest.approx(100 * scene.pixel_pitch_m / 4, rel=1e-12)


def test_footprint_along_a_level_view():
    # Level flight, the eye H = 50 m up: the pixel r rows below the centre, on the centre
    # column, looks along V = (1, -y, 0), y = r·p, and meets the ground at X = H/y. A row
    # moves that by H·p/y² along X, a column by H·p/y along Z: the long axis is H·p/y² m.
    scene = _looking(31, 23, pitch_deg=0.0, position_m=[0.0, 48.8, 0.0])
    assert scene.eye_position()[1] == pytest.approx(50.0)
    _, frame = point_sampled(scene)
    length = footprint_texels(scene, frame)
    p = scene.pixel_pitch_m
    for r in (12, 16, 22):
        y = (r - 11) * p
        assert length[r, 15] == pytest.approx(50 * p / y ** 2 / 4, rel=1e-9)
    # Above the horizon, no surface.
    assert np.isnan(length[:11]).all()


@pytest.mark.parametrize("path", [None, "scenes/cruise.toml", "scenes/valley.toml"])
def test_footprint_is_the_points_neighbours(path):
    # Independently: the Jacobian of the centre rays' points by central differences of their
    # neighbours' (the float reference), its larger singular value by numpy's SVD. Planes of
    # any slope and the sphere, banked and turned.
    scene = load_scene(path)
    _, frame = point_sampled(scene)
    length = footprint_texels(scene, frame)
    texel = scene.shading.texture.texel_m
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(1000):
        r, c = rng.integers(1, scene.height_px - 1), rng.integers(1, scene.width_px - 1)
        near = frame.surface[r - 1:r + 2, c - 1:c + 2]
        if not (frame.hit[r - 1:r + 2, c - 1:c + 2].all() and (near == near[1, 1]).all()
                and near[1, 1] < len(scene.surfaces)):
            continue
        x, z = frame.x / texel, frame.z / texel
        ahead = np.array([[x[r, c + 1] - x[r, c], x[r + 1, c] - x[r, c]],
                          [z[r, c + 1] - z[r, c], z[r + 1, c] - z[r, c]]])
        behind = np.array([[x[r, c] - x[r, c - 1], x[r, c] - x[r - 1, c]],
                           [z[r, c] - z[r, c - 1], z[r, c] - z[r - 1, c]]])
        # Near the horizon a pixel's neighbours are too far for a difference to be a
        # derivative: only where the differences ahead and behind agree within 1 %.
        if np.abs(ahead - behind).max() > 0.01 * np.abs(ahead + behind).max() / 2:
            continue
        jacobian = (ahead + behind) / 2
        assert length[r, c] == pytest.approx(np.linalg.svd(jacobian)[1][0], rel=1e-4)
        checked += 1
    assert checked > 100


def test_sharpness_counts_the_pairs_within():
    reference = np.zeros((2, 4, 3))
    reference[:, 1::2] = 10.0                  # steps of 10 between every pair
    image = reference / 2                       # half the steps: a quarter of the energy
    where = np.ones((2, 4), dtype=bool)
    assert sharpness(image, reference, where) == pytest.approx(0.25)
    where[:, 1] = False                         # only the pair (2, 3) of each row is left
    image[:, 3] = 20.0                          # its step is 20 there, the reference's 10
    assert sharpness(image, reference, where) == pytest.approx(4.0)
    assert sharpness(image, reference, np.eye(2, 4, dtype=bool)) is None


def test_ground_is_where_every_ray_meets_a_surface():
    doc = resized(tomllib.loads(Path("scenes/airfield.toml").read_text()), 64, 48)
    scene = parse_scene(doc, "scenes/airfield.toml")
    image, ground = render_reference(scene, 3)
    np.testing.assert_array_equal(image, render_float(scene, 3))
    _, frame = point_sampled(scene)
    on = frame.hit & (frame.surface < len(scene.surfaces))
    # A pixel of ground has its centre ray on a surface; the runway's and the hill's pixels
    # and the horizon's row are not ground.
    assert not (ground & ~on).any()
    assert (on & ~ground).any() and ground.any()
    assert not ground[frame.surface >= len(scene.surfaces)].any()


def test_render_is_the_same_in_any_tiles():
    scene = small_scene(24, 16)
    progress = []
    whole = render_float(scene, 3, tile_rays=1 << 20, progress=lambda *a: progress.append(a))
    assert progress == [(24 * 16, 24 * 16)]
    # Tiles of a pixel, of part of a row and of rows: the same picture to float64's rounding.
    for tile_rays in (1, 100, 9 * 24 * 5):
        progress = []
        tiled = render_float(scene, 3, tile_rays=tile_rays,
                             progress=lambda *a: progress.append(a))
        np.testing.assert_allclose(tiled, whole, rtol=0, atol=1e-9)
        done = [d for d, _ in progress]
        assert done == sorted(done) and len(done) > 1 and progress[-1] == (24 * 16, 24 * 16)


def test_point_sampled_frame_is_trace_float():
    scene = small_scene(24, 16)
    image, frame = point_sampled(scene)
    want = trace_float(scene)
    for name in frame.FIELDS:
        np.testing.assert_array_equal(getattr(frame, name), getattr(want, name))
    np.testing.assert_array_equal(image, render_float(scene, 1))


def _fail_render(*args, **kwargs):
    raise AssertionError("rendered, not read from the cache")


def test_reference_cache_reads_the_file_the_second_time(tmp_path, monkeypatch):
    scene = small_scene(16, 12)
    first = reference_image(scene, 2, cache_dir=tmp_path / "cache")
    files = list((tmp_path / "cache").iterdir())
    assert files == [reference_file(tmp_path / "cache", scene, 2)]
    assert files[0].name == f"reference-{reference_key(scene, 2)}.npz"
    with np.load(files[0]) as data:
        for kept, drawn in zip((data["image"], data["ground"]), render_reference(scene, 2)):
            np.testing.assert_array_equal(kept, drawn)
    monkeypatch.setattr(psnr, "render_reference", _fail_render)
    progress = []
    again = reference_image(scene, 2, cache_dir=tmp_path / "cache",
                            progress=lambda *a: progress.append(a))
    for kept, drawn in zip(again, first):
        np.testing.assert_array_equal(kept, drawn)
    assert progress == [(16 * 12, 16 * 12)]
    # The same scene and texture read from other files are the same picture.
    texture = scene.shading.texture
    same = replace(scene, source="elsewhere.toml", shading=replace(
        scene.shading, texture=Texture(texture.levels[0], texture.texel_exp, "ground.png")))
    np.testing.assert_array_equal(reference_image(same, 2, cache_dir=tmp_path / "cache")[0],
                                  first[0])


def _changed_scenes(scene):
    shading, texture = scene.shading, scene.shading.texture
    other = texture.levels[0].copy()
    other[3, 5, 1] ^= 1
    return {
        "yaw": replace(scene, yaw_deg=scene.yaw_deg + 0.5),
        "yaw by a hair": replace(scene, yaw_deg=scene.yaw_deg + 1e-9),
        "position": replace(scene, position_m=(0.0, 300.5, 0.0)),
        "pitch of a pixel": replace(scene, pixel_pitch_m=scene.pixel_pitch_m * 1.01),
        "timing": replace(scene, timing=replace(scene.timing, h_total=scene.timing.h_total + 1)),
        "surface": replace(scene, surfaces=(replace(scene.surfaces[0], d_m=-1.0),)),
        "one texel": replace(scene, shading=replace(
            shading, texture=Texture(other, texture.texel_exp))),
        "texture": replace(scene, shading=replace(
            shading, texture=Texture(255 - texture.levels[0], texture.texel_exp))),
        "texel size": replace(scene, shading=replace(
            shading, texture=Texture(texture.levels[0], 3))),
        "haze": replace(scene, shading=replace(shading, haze_m=9000.0)),
        "sky": replace(scene, shading=replace(shading, sky_zenith=(60, 100, 181))),
    }


def test_reference_key_changes_with_what_changes_the_picture(monkeypatch):
    scene = small_scene(16, 12)
    key = reference_key(scene, 2)
    changed = {name: reference_key(s, 2) for name, s in _changed_scenes(scene).items()}
    changed["samples"] = reference_key(scene, 3)
    monkeypatch.setattr(psnr, "REFERENCE_VERSION", psnr.REFERENCE_VERSION + 1)
    changed["version"] = reference_key(scene, 2)
    assert [name for name, k in changed.items() if k == key] == []
    assert len(set(changed.values())) == len(changed)


@pytest.mark.parametrize("change", ["yaw", "texture"])
def test_reference_cache_misses_on_a_change(tmp_path, change):
    scene = small_scene(16, 12)
    reference_image(scene, 2, cache_dir=tmp_path)
    other = _changed_scenes(scene)[change]
    image, _ = reference_image(other, 2, cache_dir=tmp_path)
    np.testing.assert_array_equal(image, render_float(other, 2))
    assert not np.array_equal(image, render_float(scene, 2))
    assert sorted(tmp_path.iterdir()) == sorted(
        reference_file(tmp_path, s, 2) for s in (scene, other))


def test_filtering_psnr_is_the_same_from_the_cache(tmp_path, monkeypatch):
    scene = small_scene(16, 12)
    image = np.full((12, 16, 3), 128, dtype=np.uint8)
    figures, reference = filtering_psnr(scene, image)
    filtering_psnr(scene, image, cache_dir=tmp_path)
    monkeypatch.setattr(psnr, "render_reference", _fail_render)
    cached, cached_reference = filtering_psnr(scene, image, cache_dir=tmp_path)
    assert cached == figures
    np.testing.assert_array_equal(cached_reference, reference)

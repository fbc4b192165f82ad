import json
import re

import numpy as np
import pytest

from golden.fixed import trace_fixed
from golden.frame import Frame
from golden.formats import Formats
from golden.scene import DEFAULT_SCENE_TOML, default_scene
from sim.app.cli import main


def test_golden_writes_arrays(tmp_path):
    out = tmp_path / "f.npz"
    png = tmp_path / "f.png"
    assert main(["golden", "--model", "fixed", "--out", str(out), "--png", str(png)]) == 0
    expected = trace_fixed(default_scene(), Formats())
    loaded = Frame.load(out)
    assert np.array_equal(loaded.point(), expected.point(), equal_nan=True)
    with np.load(out) as data:
        assert set(data.files) == {"x", "y", "z", "lam", "hit", "surface", "oor", "face"}
        for name in ("x", "y", "z", "lam"):
            assert data[name].shape == (480, 640) and data[name].dtype == np.float64
            assert np.array_equal(data[name], getattr(expected, name), equal_nan=True)
        assert data["hit"].dtype == bool and data["surface"].dtype == np.int16
        assert np.all(np.isnan(data["x"][~data["hit"]]))
        sky = ~data["hit"] & ~data["oor"]
        assert np.all(data["surface"][sky] == -1) and np.all(data["surface"][data["oor"]] == 0)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_field_is_one_line_and_exit_2(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(DEFAULT_SCENE_TOML.replace("pitch_deg = -3.0", "pitch_deg = nan"))
    assert main(["golden", str(scene), "--out", str(tmp_path / "f.npz")]) == 2
    err = capsys.readouterr().err
    assert err == (f"cpproc golden: error: {scene}: aircraft.pitch_deg = nan: must be a finite "
                   f"number of degrees in [-90, 90]\n")
    assert not (tmp_path / "f.npz").exists()


def test_sphere_drawn_by_both_models(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(DEFAULT_SCENE_TOML.replace('kind = "horizontal"\nheight_m = 0.0',
                                                'kind = "sphere"\nradius_m = 6371000.0'))
    for model in ("fixed", "float"):
        assert main(["golden", str(scene), "--model", model, "--out",
                     str(tmp_path / f"{model}.npz")]) == 0
    fixed, float_ = (Frame.load(tmp_path / f"{m}.npz") for m in ("fixed", "float"))
    # Over the earth's curve the horizon is lower than over the plane: fewer hits.
    assert 0 < fixed.hit.sum() < 307200
    assert abs(int(fixed.hit.sum()) - int(float_.hit.sum())) < 640


def test_unknown_option_exits_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["golden", "--out", "x.npz", "--frobnicate"])
    assert e.value.code == 2
    assert "unrecognized arguments: --frobnicate" in capsys.readouterr().err


def test_a_verilator_failure_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    from sim.simulation import verilator_backend
    monkeypatch.setattr(verilator_backend, "OPT_LEVEL", "-O9")
    assert main(["sim", "--no-psnr", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (
        "cpproc sim: error: CPPROC_VERILATOR_OPT='-O9': the C++ optimization level of Verilator "
        "builds must be one of -O0, -O1, -O2, -O3, -Os\n")


def test_out_must_be_npz(tmp_path, capsys):
    assert main(["golden", "--out", str(tmp_path / "f.txt")]) == 2
    assert re.search(r"--out '.*f\.txt': must name a \.npz file", capsys.readouterr().err)


@pytest.mark.parametrize("command", ["golden", "accuracy", "sim", "verilog", "fly"])
def test_help(command, capsys):
    with pytest.raises(SystemExit) as e:
        main([command, "--help"])
    assert e.value.code == 0
    assert "usage: cpproc" in capsys.readouterr().out


SMALL_SCENE = DEFAULT_SCENE_TOML.replace(
    "width_px = 640\nheight_px = 480\npixel_pitch_m = 0.000625",
    "width_px = 32\nheight_px = 24\npixel_pitch_m = 0.0125").replace(
    'mode = "640x480@60"', "h_total = 40\nv_total = 27\npixel_clock_mhz = 25.0")


def test_sim_writes_frame_diff_and_report(tmp_path, capsys):
    scene = tmp_path / "small.toml"
    scene.write_text(SMALL_SCENE)
    out = tmp_path / "out"
    assert main(["sim", str(scene), "--backend", "amaranth", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["mismatches"] == 0 and report["pixels_checked"] == 32 * 24
    assert report["backend"] == "amaranth" and report["budget_ns"] == 50
    assert report["clock_period_ns"] == pytest.approx(40.0)
    assert report["cycles"] > 40 * 27 and report["cycles_per_second"] > 0
    from hdl.processor import ProcessorConfig
    assert report["latency_cycles"] == ProcessorConfig(texture=default_scene().shading.texture).latency
    assert set(report["psnr"]) >= {"filtered_db", "point_db", "gain_db"}
    with np.load(out / "frame.npz") as data:
        assert data["hit"].shape == (24, 32) and data["hit"].any()
    for png in ("frame.png", "diff.png", "reference.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    assert "PASS: 768 pixels" in capsys.readouterr().out


def test_sim_exits_1_on_mismatch(tmp_path, monkeypatch):
    import sim.simulation.run
    real = sim.simulation.run.expected_stream

    def off_by_one(program, formats, latency, **kwargs):
        return real(program, formats, latency + 1, **kwargs)

    monkeypatch.setattr(sim.simulation.run, "expected_stream", off_by_one)
    scene = tmp_path / "small.toml"
    scene.write_text(SMALL_SCENE)
    assert main(["sim", str(scene), "--backend", "amaranth", "--out",
                 str(tmp_path / "out")]) == 1
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["mismatches"] > 0 and report["first_mismatches"]


def test_fly_refuses_a_single_frame(capsys):
    assert main(["fly", "--frames", "1", "--out", "x.gif"]) == 2
    assert "--frames 1: a fly-through needs at least 2 frames" in capsys.readouterr().err


def test_fly_writes_a_checked_animation(tmp_path, capsys):
    from PIL import Image
    scene = tmp_path / "small.toml"
    scene.write_text(SMALL_SCENE)
    out = tmp_path / "fly.gif"
    assert main(["fly", str(scene), "--frames", "3", "--backend", "verilator",
                 "--out", str(out)]) == 0
    assert "PASS: 2304 pixels in 3 frame(s)" in capsys.readouterr().out
    with Image.open(out) as gif:
        assert gif.n_frames == 3 and gif.size == (32, 24)


def test_object_units_follow_the_scene_or_the_options():
    from pathlib import Path
    from golden.scene import load_scene
    from sim.app.cli import build_parser, hardware_from_arguments
    airfield = load_scene(Path(__file__).parent.parent / "scenes" / "airfield.toml")

    def parameters(argv, scene):
        p = hardware_from_arguments(build_parser().parse_args(["verilog", "--out", "f.v", *argv]), scene)
        return p.parameters["objects"], p.parameters["slabs"], p.parameters["object_horizontal"]

    # The runway, tower, hangar and hill: 3, 3, 3 and 5 slabs, each with a horizontal first.
    assert parameters([], airfield) == (4, (3, 3, 3, 5), True)
    assert parameters(["--objects", "6"], airfield) == (6, (3, 3, 3, 5, 5, 5), True)
    assert parameters(["--slabs", "6"], airfield) == (4, (6, 6, 6, 6), True)
    assert parameters([], default_scene()) == (0, (), False)
    assert parameters(["--objects", "2"], default_scene()) == (2, (3, 3), False)


def test_texture_writes_every_level(tmp_path, capsys):
    assert main(["texture", "--out", str(tmp_path)]) == 0
    texture = default_scene().shading.texture
    from PIL import Image
    level = np.asarray(Image.open(tmp_path / "level0.png"))
    for d in range(1, len(texture.levels)):
        coarser = np.asarray(Image.open(tmp_path / f"level{d}.png"))
        n = coarser.shape[0]
        # Each texel the rounded mean of the four below it, computed here in float.
        means = level.astype(np.float64).reshape(n, 2, n, 2, 3).mean(axis=(1, 3))
        np.testing.assert_array_equal(coarser, np.floor(means + 0.5))
        level = coarser
    assert level.shape == (2, 2, 3)
    assert "8 block RAMs of 17,476 and 4,369 words" in capsys.readouterr().out


DVI_SCENE = SMALL_SCENE.replace("h_total = 40\nv_total = 27\npixel_clock_mhz = 25.0",
                                "h_total = 44\nv_total = 30\npixel_clock_mhz = 25.0\n"
                                "hsync_px = [34, 38]\nvsync_lines = [26, 28]\n"
                                "hsync_positive = true")


def test_sim_video_dvi_decodes_to_the_frame(tmp_path, capsys):
    scene = tmp_path / "small.toml"
    scene.write_text(DVI_SCENE)
    out = tmp_path / "out"
    assert main(["sim", str(scene), "--backend", "amaranth", "--video", "dvi",
                 "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["mismatches"] == 0 and report["frames"] == 2
    dvi = report["dvi"]
    assert dvi["ok"] and dvi["standard"] and dvi["matches_frame"] and not dvi["errors"]
    assert dvi["timing"]["hsync"] == [34, 38] and dvi["timing"]["vsync"] == [26, 28]
    assert dvi["timing"]["hsync_active_high"] and not dvi["timing"]["vsync_active_high"]
    with np.load(out / "tmds.npz") as data:
        lanes = data["lanes"]
    assert lanes.shape[1] == 3 and lanes.shape[0] >= 44 * 30
    from PIL import Image
    np.testing.assert_array_equal(np.asarray(Image.open(out / "decoded.png")),
                                  np.asarray(Image.open(out / "frame.png")))
    assert "DVI: PASS" in capsys.readouterr().out


def test_sim_video_dvi_catches_a_wrong_symbol(tmp_path, monkeypatch):
    # One lane's symbols of the hardware stream flipped in one bit: the comparison with
    # golden.tmds must count it.
    import sim.simulation.run
    real = sim.simulation.run.unpack

    def corrupt(words, layout):
        words = words.copy()
        offset = layout["tmds"].offset + 3
        words[500:510, offset // 64] ^= np.uint64(1 << (offset % 64))
        return real(words, layout)
    monkeypatch.setattr(sim.simulation.run, "unpack", corrupt)
    scene = tmp_path / "small.toml"
    scene.write_text(DVI_SCENE)
    assert main(["sim", str(scene), "--backend", "amaranth", "--video", "dvi",
                 "--out", str(tmp_path / "out")]) == 1
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["mismatches"] == 10
    assert {m["field"] for m in report["first_mismatches"]} == {"tmds0"}

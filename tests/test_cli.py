import re

import numpy as np
import pytest

from golden.fixed import trace_fixed
from golden.formats import Formats
from golden.scene import DEFAULT_SCENE_TOML, default_scene
from sim.cli import main


def test_golden_writes_arrays(tmp_path):
    out = tmp_path / "f.npz"
    png = tmp_path / "f.png"
    assert main(["golden", "--model", "fixed", "--out", str(out), "--png", str(png)]) == 0
    expected = trace_fixed(default_scene(), Formats())
    with np.load(out) as data:
        assert set(data.files) == {"x", "y", "z", "lam", "hit", "surface"}
        for name in ("x", "y", "z", "lam"):
            assert data[name].shape == (480, 640) and data[name].dtype == np.float64
            assert np.array_equal(data[name], getattr(expected, name), equal_nan=True)
        assert data["hit"].dtype == bool and data["surface"].dtype == np.int16
        assert np.all(np.isnan(data["x"][~data["hit"]]))
        assert np.all(data["surface"][~data["hit"]] == -1)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_field_is_one_line_and_exit_2(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(DEFAULT_SCENE_TOML.replace("pitch_deg = -3.0", "pitch_deg = nan"))
    assert main(["golden", str(scene), "--out", str(tmp_path / "f.npz")]) == 2
    err = capsys.readouterr().err
    assert err == (f"cpproc golden: error: {scene}: aircraft.pitch_deg = nan: must be a finite "
                   f"number of degrees in [-90, 90]\n")
    assert not (tmp_path / "f.npz").exists()


def test_sphere_refused_by_fixed_model(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(DEFAULT_SCENE_TOML.replace('kind = "horizontal"\nheight_m = 0.0',
                                                'kind = "sphere"\nradius_m = 6371000.0'))
    assert main(["golden", str(scene), "--out", str(tmp_path / "f.npz")]) == 2
    assert "surface[0].kind = 'sphere': the fixed-point model and the hardware have no " \
           "sphere unit" in capsys.readouterr().err
    assert main(["golden", str(scene), "--model", "float", "--out",
                 str(tmp_path / "f.npz")]) == 0


def test_unknown_option_exits_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["golden", "--out", "x.npz", "--frobnicate"])
    assert e.value.code == 2
    assert "unrecognized arguments: --frobnicate" in capsys.readouterr().err


def test_out_must_be_npz(tmp_path, capsys):
    assert main(["golden", "--out", str(tmp_path / "f.txt")]) == 2
    assert re.search(r"--out '.*f\.txt': must name a \.npz file", capsys.readouterr().err)


@pytest.mark.parametrize("command", ["golden", "accuracy"])
def test_help(command, capsys):
    with pytest.raises(SystemExit) as e:
        main([command, "--help"])
    assert e.value.code == 0
    assert "usage: cpproc" in capsys.readouterr().out

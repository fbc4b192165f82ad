"""Flight paths: CSV and TOML read alike, interpolation worked by hand, every refusal, and
cpproc fly along a path on the hardware."""

import re

import pytest

from golden.path import load_path
from golden.scene import SceneError, default_scene, load_scene
from sim.app.cli import main
from tests.test_cli import SMALL_SCENE


CSV = """# a comment
t_s, x_m, y_m, z_m, yaw_deg, pitch_deg, roll_deg
0, 0, 100, 0, 170, -3, 0
2, 100, 50, 10, -170, -1, 10
"""

TOML = """
[[point]]
t_s = 0
position_m = [0, 100, 0]
yaw_deg = 170
pitch_deg = -3
roll_deg = 0

[[point]]
t_s = 2.0
position_m = [100.0, 50, 10]
yaw_deg = -170
pitch_deg = -1
roll_deg = 10
"""


def test_csv_and_toml_read_alike(tmp_path):
    (tmp_path / "p.csv").write_text(CSV)
    (tmp_path / "p.toml").write_text(TOML)
    assert load_path(tmp_path / "p.csv").poses == load_path(tmp_path / "p.toml").poses


def test_interpolation_hand_worked(tmp_path):
    (tmp_path / "p.csv").write_text(CSV)
    path = load_path(tmp_path / "p.csv")
    half = path.at(1.0)
    assert half.position_m == (50.0, 75.0, 5.0)
    # 170 to -170 the short way: through 180, half way is -180.
    assert half.yaw_deg == -180.0 and half.pitch_deg == -2.0 and half.roll_deg == 5.0
    assert path.at(-5).position_m == (0.0, 100.0, 0.0)       # held at the ends
    scenes = path.scenes(default_scene(), 3)
    assert [s.position_m for s in scenes] == [(0.0, 100.0, 0.0), (50.0, 75.0, 5.0),
                                              (100.0, 50.0, 10.0)]


@pytest.mark.parametrize("name, text, message", [
    ("p.txt", CSV, "{p}: a flight path is a .csv or .toml file"),
    ("p.csv", "t_s, x_m, y_m, z_m, yaw_deg, pitch_deg\n0, 0, 1, 0, 0, 0\n",
     "{p}: the header t_s, x_m, y_m, z_m, yaw_deg, pitch_deg lacks roll_deg; a CSV path has "
     "the columns t_s, x_m, y_m, z_m, yaw_deg, pitch_deg, roll_deg"),
    ("p.csv", CSV.replace("pitch_deg", "pitch"),
     "{p}: the header t_s, x_m, y_m, z_m, yaw_deg, pitch, roll_deg lacks pitch_deg; a CSV "
     "path has the columns t_s, x_m, y_m, z_m, yaw_deg, pitch_deg, roll_deg"),
    ("p.csv", CSV.replace("2, 100", "0, 100"),
     "{p}: row 3: t_s = 0: times must increase, and the point before is at 0 s"),
    ("p.csv", CSV.replace("50, 10, -170", "nan, 10, -170"),
     "{p}: row 3: y_m = 'nan': must be a finite number of metres within ±65536"),
    ("p.csv", CSV.replace("-3, 0", "-95, 0"),
     "{p}: row 2: pitch_deg = '-95': must be a finite number of degrees in [-90, 90]"),
    ("p.csv", CSV.replace(", 10, -170", ", -170"), "{p}: row 3: 6 values for 7 columns"),
    ("p.csv", CSV.splitlines()[0] + "\n" + CSV.splitlines()[1] + "\n" + CSV.splitlines()[2],
     "{p}: 1 points; a path needs at least 2"),
    ("p.toml", TOML.replace("roll_deg = 10", ""),
     "{p}: point[1]: roll_deg is missing; a point has t_s, position_m, yaw_deg, pitch_deg, "
     "roll_deg"),
    ("p.toml", TOML.replace("[100.0, 50, 10]", "[100.0, 50]"),
     "{p}: point[1]: position_m = [100.0, 50]: must be 3 numbers, x, y and z in metres"),
    ("p.toml", TOML + "speed = 3\n",
     "{p}: point[1]: speed = 3: unknown field; a point has t_s, position_m, yaw_deg, "
     "pitch_deg, roll_deg"),
])
def test_bad_paths_are_refused(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(SceneError, match=f"^{re.escape(message.format(p=path))}$"):
        load_path(path)


def test_a_frame_inside_an_object_is_refused(tmp_path):
    # Into the airfield's control tower, 10 m square and 40 m tall at (600, 20, -150).
    path = tmp_path / "p.csv"
    path.write_text(CSV.replace("2, 100, 50, 10", "2, 600, 20, -150"))
    with pytest.raises(SceneError, match=rf"^{re.escape(str(path))} at 2 s: object\[1\]: the "
                                         rf"eye, at .* is inside this box .*$"):
        load_path(path).scenes(load_scene("scenes/airfield.toml"), 3)


def test_fly_along_a_path(tmp_path, capsys):
    scene = tmp_path / "small.toml"
    scene.write_text(SMALL_SCENE)
    path = tmp_path / "p.csv"
    path.write_text(CSV)
    out = tmp_path / "fly.gif"
    assert main(["fly", str(scene), "--path", str(path), "--frames", "2", "--backend",
                 "amaranth", "--out", str(out)]) == 0
    from PIL import Image
    with Image.open(out) as gif:
        assert gif.n_frames == 2 and gif.size == (32, 24)
    assert "PASS: 1536 pixels in 2 frame(s)" in capsys.readouterr().out

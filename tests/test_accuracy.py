import math
from pathlib import Path

import pytest

import numpy as np

from golden import accuracy
from golden.accuracy import measure, object_scenes, random_scenes, sweep_scenes
from golden.bound import RULE_FOOTPRINT, RULE_PX, frame_bounds
from golden.formats import Formats
from golden.scene import default_scene, load_scene
from sim.app.cli import main


def test_default_scene_keeps_the_rule():
    a = measure(default_scene(), Formats())
    assert a.ok, a
    assert a.max_px <= RULE_PX and a.max_surface <= RULE_FOOTPRINT
    assert a.farthest_hit_m > 500000.0


@pytest.mark.parametrize("scene", list(random_scenes(50)), ids=lambda s: s.source)
def test_random_scenes_keep_the_rule(scene):
    a = measure(scene, Formats())
    assert a.ok, a


@pytest.mark.parametrize("scene", [load_scene(Path(__file__).parent.parent / "scenes" /
                                              "airfield.toml"), *object_scenes(24)],
                         ids=lambda s: s.source)
def test_objects_keep_the_rule(scene):
    a = measure(scene, Formats())
    assert a.ok, a
    assert len(scene.objects) >= 3


def test_object_scenes_show_their_objects():
    # The random scenes of objects are not ground alone: together they show every kind of
    # object, and most of them several faces.
    from golden.reference import trace_float
    shown = set()
    for scene in object_scenes(24):
        frame = trace_float(scene)
        for j in np.unique(frame.surface[frame.surface >= len(scene.surfaces)]):
            shown.add(scene.objects[j - len(scene.surfaces)].kind)
    assert shown == {"facet", "box", "solid"}


def test_a_hit_naming_what_is_not_there_breaks_the_rule(monkeypatch):
    # The measure can fail on names: a fixed frame whose hits all name the runway's other face.
    scene = next(object_scenes(1))
    real = accuracy.trace_fixed

    def misnamed(scene, formats):
        frame = real(scene, formats)
        frame.face = np.where(frame.hit, 5, frame.face).astype(np.int16)
        return frame

    monkeypatch.setattr(accuracy, "trace_fixed", misnamed)
    a = measure(scene, Formats())
    assert a.misnamed > 0 and not a.ok


@pytest.mark.parametrize("scene", list(sweep_scenes()), ids=lambda s: s.source)
def test_sweep_keeps_the_rule_and_its_reach(scene):
    a = measure(scene, Formats())
    assert a.ok, a


def test_reach_over_a_plane_ends_at_lambdas_range():
    # The sweep's 1 m plane case aims the middle row 1e-6 rad below the horizon; its centre ray,
    # |V| = 1 m, meets the ground sin(1e-6)^-1 m away, lambda = 1e6, just short of lambda's
    # range 2^20: the nearest ray left without a point is that row's.
    scene = next(s for s in sweep_scenes() if s.source == "plane 1 m, 1e-6 rad below the horizon")
    a = measure(scene, Formats())
    assert a.limit == "lambda's range" and a.limit_m == pytest.approx(2.0 ** 20, rel=1e-4)
    assert a.reach == pytest.approx(1 / (math.sin(1e-6) * 2 ** 20), rel=2e-3)


def test_reach_on_the_sphere_is_a_fraction_of_the_horizon():
    scene = next(s for s in sweep_scenes() if s.source.startswith("sphere 300 m, 1e-3"))
    a = measure(scene, Formats())
    assert a.limit == "the horizon"
    assert a.limit_m == pytest.approx(math.sqrt(2 * 6371000.0 * 300 + 300 ** 2))
    assert a.reach == math.inf and a.farthest_hit_m < a.limit_m


def test_coarse_formats_lose_reach():
    # The measure can fail: with a coarse A the bounds put every pixel out of range.
    a = measure(default_scene(), Formats(coef_frac=10))
    assert a.lost > 0 and not a.ok
    assert a.reach < 0.5


def test_docs_quote_the_sweep(capsys):
    assert main(["accuracy", "--random", "50", "--sweep"]) == 0
    table = "\n".join(line for line in capsys.readouterr().out.splitlines()
                      if line.startswith("|"))
    doc = (Path(__file__).parent.parent / "docs" / "accuracy.md").read_text()
    assert table in doc, "docs/accuracy.md's table is stale; paste `cpproc accuracy " \
                         "--random 50 --sweep` into it"


def test_docs_quote_the_default_lam_min():
    bounds = frame_bounds(default_scene(), Formats())
    doc = (Path(__file__).parent.parent / "docs" / "accuracy.md").read_text()
    assert f"For the default scene lam_min is {bounds.lam_min:.2f}: points nearer than " \
           f"{bounds.lam_min * bounds.view_min_m:.2f} m from the eye\n  (the shortest view " \
           f"vector is {bounds.view_min_m:g} m)" in doc


def test_objects_doc_quotes_the_command(capsys, monkeypatch):
    monkeypatch.chdir(Path(__file__).parent.parent)
    assert main(["accuracy", "scenes/airfield.toml", "--objects", "24"]) == 0
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines()
            if line.startswith("| scenes/") or line.startswith("| 24 random")]
    assert len(rows) == 2
    doc = Path("docs/objects.md").read_text()
    for cells in rows:
        name = cells[0].lstrip("| ").split(", worst")[0]
        screen, surface = cells[6], cells[7]
        assert any(line.startswith(f"| {name}") and f"| {screen} | {surface} | yes |" in line
                   for line in doc.splitlines()), (name, screen, surface)

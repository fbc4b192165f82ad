from pathlib import Path

import numpy as np
import pytest

from golden.accuracy import measure, random_scenes, sweep_scenes
from golden.bound import RULE_FOOTPRINT, RULE_PX
from golden.formats import Formats
from golden.scene import default_scene
from sim.cli import main


def test_default_scene_keeps_the_rule():
    a = measure(default_scene(), Formats())
    assert a.ok, a
    assert a.max_px <= RULE_PX and a.max_surface <= RULE_FOOTPRINT
    assert a.farthest_hit_m > 500000.0


@pytest.mark.parametrize("scene", list(random_scenes(50)), ids=lambda s: s.source)
def test_random_scenes_keep_the_rule(scene):
    a = measure(scene, Formats())
    assert a.ok, a


@pytest.mark.parametrize("scene", list(sweep_scenes()), ids=lambda s: s.source)
def test_sweep_keeps_the_rule_and_its_reach(scene):
    a = measure(scene, Formats())
    assert a.ok, a


def test_coarse_formats_lose_reach():
    # The measure can fail: with a coarse A the bounds put every pixel out of range.
    a = measure(default_scene(), Formats(coef_frac=10))
    assert a.lost > 0 and not a.ok


def test_docs_quote_the_sweep(capsys):
    assert main(["accuracy", "--random", "50", "--sweep"]) == 0
    table = "\n".join(line for line in capsys.readouterr().out.splitlines()
                      if line.startswith("|"))
    doc = (Path(__file__).parent.parent / "docs" / "accuracy.md").read_text()
    assert table in doc, "docs/accuracy.md's table is stale; paste `cpproc accuracy " \
                         "--random 50 --sweep` into it"

from pathlib import Path

import pytest

from golden.accuracy import FOOTPRINT_BOUND, measure, random_scenes
from golden.formats import Formats
from golden.scene import default_scene
from sim.cli import main


def test_default_scene_within_bound():
    a = measure(default_scene(), Formats())
    assert a.max_error < FOOTPRINT_BOUND
    assert a.missed_in_range == 0 and a.extra_hits == 0
    assert a.farthest_hit_m > 20000.0


@pytest.mark.parametrize("scene", list(random_scenes(50)), ids=lambda s: s.source)
def test_random_scenes_within_bound(scene):
    a = measure(scene, Formats())
    assert a.max_error < FOOTPRINT_BOUND, a
    assert a.missed_in_range == 0 and a.extra_hits == 0, a


def test_coarse_formats_break_the_bound():
    # The measure can fail: a coarse A puts points many footprints away.
    a = measure(default_scene(), Formats(coef_frac=14))
    assert a.max_error > FOOTPRINT_BOUND


def test_readme_quotes_the_accuracy_table(capsys):
    assert main(["accuracy", "--random", "50"]) == 0
    table = "\n".join(line for line in capsys.readouterr().out.splitlines()
                      if line.startswith("|"))
    readme = (Path(__file__).parent.parent / "README.md").read_text()
    assert table in readme, "README.md's accuracy table is stale; paste `cpproc accuracy " \
                            "--random 50` into it"

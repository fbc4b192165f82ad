import copy
import math
import os
import tomllib

import pytest
from hypothesis import settings

from golden.scene import DEFAULT_SCENE_TOML, parse_scene, resized


# The suite's Verilator builds at -O1: its runs are short, and -O1 builds a processor about a
# third faster than -O2 and runs it a quarter slower (sim.simulation.verilator_backend). Set
# before any test imports sim, and inherited by the cpproc commands the tests run.
os.environ.setdefault("CPPROC_VERILATOR_OPT", "-O1")


# Hypothesis: CI (the CI variable set, as .ci/run's machines do) draws the same examples on
# every run, so that a run fails only for a change; local runs draw new ones and keep the
# failures they find in .hypothesis/; `make fuzz` draws ten times as many.
settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          print_blob=True)
settings.register_profile("dev", deadline=None)
settings.register_profile("explore", deadline=None)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev")
settings.load_profile(PROFILE)


def pytest_collection_modifyitems(items):
    """The slow tests first, in their order, then the others in theirs: started last, a test of
    minutes would keep one worker busy after the other had finished."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


def examples(n):
    """The number of examples for a property test that draws ``n`` in CI."""
    return 10 * n if PROFILE == "explore" else n


@pytest.fixture
def default_doc():
    """The default scene as a TOML document (a dict) to edit."""
    return copy.deepcopy(tomllib.loads(DEFAULT_SCENE_TOML))


#: The most pixel times from the raster to the output of any processor that the small frames
#: are drawn on at one clock a pixel, with room: the spheres' 101 cycles, the colour stage's 81.
DRAIN_PX = 110


def blanking(width):
    """The least blanking of a small frame ``width`` pixels wide: two columns, and the fewest
    lines after the last active pixel that drain a pipeline of ``DRAIN_PX`` pixel times
    (``sim.host.registers.check_timing``). The Python simulator takes as long for a cycle of
    blanking as for an active one; 16 columns and 4 lines took 1.4 times as many cycles a frame
    of 32 x 24, and 1.5 times as many a frame of 16 x 8."""
    return dict(h_blank=2, v_blank=max(1, math.ceil((DRAIN_PX - 2) / (width + 2))))


def small_scene(width=32, height=24, h_blank=None, v_blank=None, surfaces=None, **aircraft):
    """A small test frame of the default geometry: the screen shrunk, its pitch scaled up so the
    field of view stays the default one, and an explicit timing, by default the least blanking
    (:func:`blanking`)."""
    least = blanking(width)
    doc = resized(tomllib.loads(DEFAULT_SCENE_TOML), width, height,
                  h_blank=least["h_blank"] if h_blank is None else h_blank,
                  v_blank=least["v_blank"] if v_blank is None else v_blank)
    doc["aircraft"].update(aircraft)
    if surfaces is not None:
        doc["surface"] = surfaces
    return parse_scene(doc, "<small>")

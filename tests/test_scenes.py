"""The example scenes of scenes/: each loads, and the hardware draws it bit for bit, shrunk on
Amaranth's simulator, with the configuration `cpproc sim` picks
(``hdl.processor.processor_for``), and at full size on Verilator: the airfield at 4 clocks a
pixel, the 85F's build, whose colour stage filters with 4 anisotropic taps, the approach at 8
clocks and 8 taps, the others at 1 clock and the isotropic filter. Amaranth's runs leave out
the colour stage, which the full-size runs in Verilator check on every example, and
tests/test_cli.py and tests/test_colour.py on Amaranth's simulator."""

import tomllib
from pathlib import Path

import pytest

from golden.scene import parse_scene, resized
from hdl.processor import processor_for
from sim.simulation import simulate
from tests.conftest import blanking


SCENES = sorted((Path(__file__).parent.parent / "scenes").glob("*.toml"))


def _shrunk(path, width=32, height=24):
    """The scene at a small size with the same field of view and the least blanking."""
    return parse_scene(resized(tomllib.loads(path.read_text()), width, height, **blanking(width)),
                       f"{path.name} shrunk")


def test_the_examples_are_there():
    assert {p.stem for p in SCENES} >= {"approach", "cruise", "valley"}


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_shrunk_on_amaranth(path):
    scene = _shrunk(path)
    result = simulate(processor_for(scene, colour=False), [scene], backend="amaranth")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert result.frames[0].hit.any()


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_full_size_on_verilator(path):
    from golden.scene import load_scene
    scene = load_scene(path)
    n = {"airfield": 4, "approach": 8}.get(path.stem, 1)
    processor = processor_for(scene, clocks_per_pixel=n)
    assert processor.taps == (n if n > 1 else 0)
    result = simulate(processor, [scene], backend="verilator")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert result.report["pixels_checked"] == scene.width_px * scene.height_px

"""Processors of several clocks per pixel: every N the capacity issue names, on the default
scene, a scene of two spheres and a plane, and the airfield, bit for bit and cycle for cycle
against the golden model, in Amaranth on small frames and in Verilator at full size. N = 1 is
every other test's. The spheres' processors run in Amaranth at N = 3 only: at every N they
are the pipeline fuzzing's in Verilator, the same hardware.

The airfield's processor takes half a minute to elaborate and two to build in Verilator, so
it runs where its lanes differ: in Amaranth at N = 4 (its four objects in one lane of 5
slabs), and in Verilator at N = 2, the board's (a lane of two boxes, and one of a box and
the 5-slab solid), with its colour stage and DVI output. The other N of the
airfield's lanes, and of lanes of planes and of spheres, are fuzzed in Verilator
(tests/test_pipeline_fuzz.py), whose sphere processors draw the spheres' scene here."""

import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

from golden.scene import default_scene, load_scene, parse_scene, resized
from hdl.processor import ProcessorConfig, processor_for
from sim.simulation import simulate
from tests.conftest import blanking, small_scene


N_VALUES = [2, 3, 4, 6]
AIRFIELD = Path(__file__).parent.parent / "scenes" / "airfield.toml"
HILL = dict(kind="sphere", radius_m=1500.0)
EARTH = dict(kind="sphere", radius_m=6371000.0)
VALLEY = dict(kind="plane", normal=[0.0, 1.0, 0.02], d_m=-60.0)
# The hill first: hidden inside the earth, it is unit 0 of the spheres' lane, so that the
# earth, the unit the lane serves on its second clock, is what the frame shows.
SPHERES = dict(surfaces=[HILL, EARTH, VALLEY], position_m=[2000.0, 300.0, 0.0],
               pitch_deg=-5.0, yaw_deg=90.0)


def _small(name):
    if name == "default":
        return small_scene(16, 8)
    if name == "spheres":
        return small_scene(16, 8, **SPHERES)
    return parse_scene(resized(tomllib.loads(AIRFIELD.read_text()), 16, 8, **blanking(16)),
                       "airfield")


def _check(result, scene):
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert result.report["pixels_checked"] == scene.width_px * scene.height_px
    assert result.frames[0].hit.any()


@pytest.mark.parametrize("name, n, taps", [("default", n, None) for n in N_VALUES + [8]] +
                         [("default", 4, 0), ("spheres", 3, None), ("airfield", 4, None)])
def test_on_amaranth(name, n, taps):
    # The default scene with its colour stage: at every N its anisotropic filter's taps, the
    # largest power of two up to N (2, 2, 4, 4, 8), and the isotropic filter at N = 4.
    scene = _small(name)
    processor = processor_for(scene, clocks_per_pixel=n, colour=name == "default",
                              video="dvi" if name == "default" else None, taps=taps)
    result = simulate(processor, [scene], backend="amaranth")
    _check(result, scene)
    assert result.report["clocks_per_pixel"] == n
    if name == "default":
        assert processor.taps == (1 << (n.bit_length() - 1) if taps is None else taps)


def test_the_lanes_serve_every_unit():
    airfield = load_scene(AIRFIELD)
    for n in [1, *N_VALUES]:
        config = processor_for(airfield, clocks_per_pixel=n)
        units = [k for lane in config.lanes for k in lane.units]
        assert units == list(range(config.surfaces + config.objects))
        assert all(1 <= len(lane.units) <= n for lane in config.lanes)
    # The ground, then three objects of 3 slabs and one of 5: a lane has its objects' most.
    lanes = {n: [(lane.kind, lane.slabs, lane.units) for lane in
                 processor_for(airfield, clocks_per_pixel=n).lanes] for n in (2, 4)}
    assert lanes[2] == [("horizontal", 0, (0,)), ("object", 3, (1, 2)), ("object", 5, (3, 4))]
    assert lanes[4] == [("horizontal", 0, (0,)), ("object", 5, (1, 2, 3, 4))]


def test_the_spheres_scene_shows_the_second_sphere():
    from golden.fixed import frame_registers, trace_fixed_raw
    import numpy as np
    scene = small_scene(16, 8, **SPHERES)
    config = processor_for(scene, clocks_per_pixel=2)
    raw = trace_fixed_raw(frame_registers(scene, config.formats), config.formats,
                          np.arange(8), np.arange(16))
    shown = set(raw["surface"][raw["hit"] == 1].tolist())
    assert shown == {1, 2} and config.lanes[0].units == (0, 1)


@pytest.mark.slow
def test_airfield_and_default_full_size_on_verilator():
    # The airfield's processor draws the default scene too, in the airfield's texture, which
    # its colour stage holds: the object units it does not use are left empty.
    airfield = load_scene(AIRFIELD)
    processor = processor_for(airfield, clocks_per_pixel=2, video="dvi")
    for scene in (replace(default_scene(), shading=airfield.shading), airfield):
        _check(simulate(processor, [scene], backend="verilator"), scene)


@pytest.mark.parametrize("n", N_VALUES)
def test_spheres_full_size_on_verilator(n):
    spheres = small_scene(640, 480, **SPHERES)
    _check(simulate(processor_for(spheres, clocks_per_pixel=n, colour=False), [spheres],
                    backend="verilator"), spheres)


def test_config_refuses_a_bad_n():
    for bad in (0, 9, 2.0, "2"):
        with pytest.raises(ValueError, match="clocks_per_pixel must be an integer in"):
            ProcessorConfig(clocks_per_pixel=bad)


def test_config_refuses_bad_taps():
    texture = default_scene().shading.texture
    for bad in (1, 3, 8, -2, 2.0, True):
        with pytest.raises(ValueError, match=r"^taps must be 0 \(the isotropic filter\) or a "
                                             r"power of two from 2 to clocks_per_pixel, 4, not"):
            ProcessorConfig(texture=texture, clocks_per_pixel=4, taps=bad)
    with pytest.raises(ValueError, match="^the anisotropic filter's taps need the colour stage"):
        ProcessorConfig(clocks_per_pixel=4, taps=4)
    with pytest.raises(ValueError, match="^the anisotropic filter reads A's registers, which "
                                         "rotation 'incremental' does not have"):
        ProcessorConfig(texture=texture, clocks_per_pixel=4, taps=4, rotation="incremental")
    # By default: none at N = 1, without a texture, or with the incremental rotation.
    assert ProcessorConfig(texture=texture).taps == 0
    assert ProcessorConfig(clocks_per_pixel=4).taps == 0
    assert ProcessorConfig(texture=texture, clocks_per_pixel=4, rotation="incremental").taps == 0
    assert ProcessorConfig(texture=texture, clocks_per_pixel=6).taps == 4
    # processor_for names the option, as the command line spells it.
    scene = default_scene()
    with pytest.raises(ValueError, match=r"^taps = 3: must be 0 \(the isotropic filter\) or a "
                                         r"power of two from 2 to the clocks a pixel, 4$"):
        processor_for(scene, clocks_per_pixel=4, taps=3)
    with pytest.raises(ValueError, match=r"^taps = 2: the anisotropic filter is the colour "
                                         r"stage's"):
        processor_for(scene, clocks_per_pixel=4, taps=2, colour=False)


@pytest.mark.parametrize("field", ["r", "tmds1"])
def test_comparison_checks_every_held_clock(field):
    # A pixel's colour, and a TMDS symbol, wrong on the last of its three clocks only.
    from sim.host import program_for
    from sim.simulation import compare, unpack
    from sim.simulation.amaranth_backend import run_amaranth
    import numpy as np
    scene = small_scene(16, 8)
    processor = processor_for(scene, clocks_per_pixel=3, video="dvi")
    program = program_for(processor, [scene])
    words, _ = run_amaranth(processor, program)
    layout = processor.output_layout
    args = (program, processor.formats, processor.latency)
    kwargs = dict(texture=processor.texture, video_latency=processor.video_latency,
                  taps=processor.taps)
    fields = unpack(words, layout)
    assert compare(fields, *args, **kwargs).ok
    cycle = int(np.flatnonzero(fields["de"])[3 * 13]) + 2
    assert fields["de"][cycle - 2:cycle + 1].tolist() == [1, 1, 1]
    bit = layout["rgb"].offset if field == "r" else layout["tmds"].offset + 10
    bad = words.copy()
    bad[cycle, bit // 64] ^= np.uint64(1 << bit % 64)
    wrong = compare(unpack(bad, layout), *args, **kwargs)
    assert wrong.mismatches == 1
    assert (wrong.first[0]["cycle"], wrong.first[0]["field"]) == (cycle, field)


def test_the_pipelined_colour_stage_at_one_clock_a_pixel_on_amaranth():
    # As the board's fit chooses for a pixel clock beyond the one-stage form's (720p); in
    # Verilator it is the top level's at 1280x720@60 (tests/test_board_sim.py).
    scene = small_scene(16, 8)
    plain = processor_for(scene, video="dvi")
    processor = processor_for(scene, video="dvi", colour_pipelined=True)
    assert processor.latency > plain.latency
    result = simulate(processor, [scene], backend="amaranth")
    _check(result, scene)
    assert result.report["clocks_per_pixel"] == 1

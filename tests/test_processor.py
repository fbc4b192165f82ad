"""The whole pipeline on small frames, every bit of every pixel and its cycle against the
golden model."""

import re

import numpy as np
import pytest

from golden.fixed import frame_registers, trace_fixed_raw
from golden.formats import Formats
from golden.frames import SYNC_FIELDS
from golden.scene import SceneError, parse_scene
from hdl.processor import ProcessorConfig
from sim.simulation.compare import compare
from sim.host import program_for
from sim.simulation import BACKENDS, simulate
from tests.conftest import small_scene


GROUND = dict(kind="horizontal", height_m=0.0)
RIDGE = dict(kind="plane", normal=[0.0, 1.0, 0.6], d_m=120.0)

# name: (scene keyword arguments, property of the golden frame that makes the case a stress)
SCENES = {
    "level": (dict(pitch_deg=0.0, roll_deg=0.0), "horizon"),
    "straight_down": (dict(pitch_deg=-90.0), "all_hit"),
    "horizon_across": (dict(pitch_deg=-3.0, roll_deg=5.0), "horizon"),
    "bank_90": (dict(roll_deg=90.0, pitch_deg=0.0), "horizon"),
    "inverted": (dict(roll_deg=180.0, pitch_deg=3.0), "horizon"),
    "pitch_up_89": (dict(pitch_deg=89.0), "no_hit"),
    "pitch_down_89": (dict(pitch_deg=-89.0, yaw_deg=-75.0), "all_hit"),
    "all_sky": (dict(pitch_deg=30.0, position_m=[0.0, 5000.0, 0.0]), "no_hit"),
    "two_planes_crossing": (dict(pitch_deg=-8.0, yaw_deg=0.0, surfaces=[GROUND, RIDGE]),
                            "both_surfaces"),
}


def _frame_property(scene, formats):
    regs = frame_registers(scene, formats)
    raw = trace_fixed_raw(regs, formats, np.arange(scene.height_px), np.arange(scene.width_px))
    hit = raw["hit"]
    return {"horizon": hit.any() and not hit.all(), "all_hit": hit.all(),
            "no_hit": not hit.any(),
            "both_surfaces": set(raw["surface"][hit].tolist()) == {0, 1},
            "out_of_range": raw["oor"].any() and hit.any()}


def _eye_far_from_centre():
    scene = small_scene()
    doc = {"aircraft": dict(position_m=list(scene.position_m), yaw_deg=10.0, pitch_deg=-4.0,
                            roll_deg=30.0),
           "eye": dict(offset_m=[10.0, 5.0, -8.0]),
           "screen": dict(width_px=64, height_px=48, pixel_pitch_m=scene.pixel_pitch_m,
                          center_m=[11.0, 5.0, -8.0]),
           "timing": dict(h_total=80, v_total=52, pixel_clock_mhz=25.0),
           "surface": [GROUND]}
    return parse_scene(doc, "<eye far>")


@pytest.fixture(scope="module")
def processor():
    return ProcessorConfig(Formats(), surfaces=2)


@pytest.mark.parametrize("backend", sorted(BACKENDS))
@pytest.mark.parametrize("name", sorted(SCENES))
def test_scene(processor, backend, name):
    kwargs, stress = SCENES[name]
    scene = small_scene(**kwargs)
    assert _frame_property(scene, processor.formats)[stress], f"{name} does not stress {stress}"
    result = simulate(processor, [scene], backend=backend)
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert result.report["pixels_checked"] == 32 * 24
    assert len(result.frames) == 1


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_eye_far_from_centre_of_gravity(processor, backend):
    scene = _eye_far_from_centre()
    assert _frame_property(scene, processor.formats)["horizon"]
    result = simulate(processor, [scene], backend=backend)
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_back_to_back_frames_with_new_registers(processor, backend):
    scenes = [small_scene(pitch_deg=-5.0, surfaces=[GROUND, RIDGE]),
              small_scene(pitch_deg=-10.0, roll_deg=-40.0, yaw_deg=120.0),
              small_scene(pitch_deg=-2.0, position_m=[100.0, 50.0, -300.0],
                          surfaces=[RIDGE, GROUND])]
    result = simulate(processor, scenes, backend=backend)
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert len(result.frames) == 3
    # Each frame was drawn with its own registers: the frames differ.
    assert not np.array_equal(result.frames[0].hit, result.frames[1].hit)


FORMS = {"first_column": dict(rotation="first_column"),
         "incremental": dict(rotation="incremental"),
         "horizontal_unit": dict(horizontal=1),
         "incremental_horizontal": dict(rotation="incremental", horizontal=1)}


@pytest.mark.parametrize("backend", sorted(BACKENDS))
@pytest.mark.parametrize("form", sorted(FORMS))
def test_specialized_forms_are_bit_identical(form, backend):
    """Each specialized form against the same golden model as the canonical one."""
    processor = ProcessorConfig(Formats(), surfaces=2, **FORMS[form])
    scenes = [small_scene(pitch_deg=-8.0, surfaces=[GROUND, RIDGE]),
              small_scene(pitch_deg=-60.0, roll_deg=120.0, yaw_deg=-30.0),
              small_scene(pitch_deg=5.0, roll_deg=170.0, position_m=[50.0, 900.0, 20.0])]
    result = simulate(processor, scenes, backend=backend)
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert len(result.frames) == 3


def test_horizontal_unit_refuses_a_tilted_plane():
    processor = ProcessorConfig(Formats(), surfaces=2, horizontal=1)
    with pytest.raises(SceneError, match=re.escape(
            "surface[0]: surface unit 0 of this processor draws only horizontal planes, normal "
            "(0, 1, 0); list the horizontal surfaces first, one for each horizontal unit")):
        program_for(processor, [small_scene(surfaces=[RIDGE, GROUND])])


def test_comparison_catches_an_off_by_one_latency(processor):
    scene = small_scene()
    program = program_for(processor, [scene])
    result = simulate(processor, [scene], backend="amaranth")
    wrong = compare(result.stream, program, processor.formats, processor.latency + 1)
    assert wrong.mismatches > 0
    assert wrong.first[0]["field"] in SYNC_FIELDS


def test_comparison_catches_a_wrong_bit(processor):
    scene = small_scene()
    program = program_for(processor, [scene])
    result = simulate(processor, [scene], backend="amaranth")
    stream = {k: v.copy() for k, v in result.stream.items()}
    t = int(np.flatnonzero(stream["hit"] & stream["de"])[100])
    stream["z"][t] ^= 1
    wrong = compare(stream, program, processor.formats, processor.latency)
    assert wrong.mismatches == 1
    assert wrong.first[0]["field"] == "z" and wrong.first[0]["cycle"] == t
    assert wrong.mismatch_map[0].sum() == 1


def test_too_many_surfaces_refused():
    scene = small_scene(surfaces=[GROUND, RIDGE, GROUND])
    with pytest.raises(SceneError, match=re.escape(
            "surface: the scene has 3 surfaces, but this processor has 2 surface units")):
        program_for(ProcessorConfig(Formats(), surfaces=2), [scene])


EARTH = dict(kind="sphere", radius_m=6371000.0)
HILL = dict(kind="sphere", radius_m=1500.0)
VALLEY = dict(kind="plane", normal=[0.0, 1.0, 0.02], d_m=-60.0)

# Scenes for a processor whose first unit is a sphere unit.
SPHERE_SCENES = {
    "earth_5m_horizon": (dict(surfaces=[EARTH], position_m=[0.0, 4.0, 0.0], pitch_deg=-1.0,
                              roll_deg=4.0), "horizon"),
    "earth_12km_banked": (dict(surfaces=[EARTH], position_m=[0.0, 12000.0, 0.0],
                               pitch_deg=-4.0, roll_deg=-30.0), "horizon"),
    "hill_over_a_valley": (dict(surfaces=[HILL, VALLEY], position_m=[300.0, 700.0, 200.0],
                                pitch_deg=-60.0, yaw_deg=90.0), "both_surfaces"),
    # A wall 3-4 cm from the eye: its nearest pixels, in the corner of a 64x48 frame, are
    # nearer than lambda_min.
    "close_to_a_plane": (dict(surfaces=[EARTH, dict(kind="plane", normal=[0.0, 1.0, 1.0],
                                                    d_m=2.96 * 2 ** 0.5)],
                              position_m=[0.0, 4.0, 0.0], pitch_deg=-60.0, roll_deg=60.0,
                              width=64, height=48),
                         "out_of_range"),
}


@pytest.fixture(scope="module")
def sphere_processor():
    return ProcessorConfig(Formats(), surfaces=2, spheres=1)


@pytest.mark.parametrize("backend", sorted(BACKENDS))
@pytest.mark.parametrize("name", sorted(SPHERE_SCENES))
def test_sphere_scene(sphere_processor, backend, name):
    kwargs, stress = SPHERE_SCENES[name]
    scene = small_scene(**kwargs)
    assert _frame_property(scene, sphere_processor.formats)[stress], \
        f"{name} does not stress {stress}"
    result = simulate(sphere_processor, [scene], backend=backend)
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert len(result.frames) == 1


def test_sphere_on_a_plane_unit_refused():
    with pytest.raises(SceneError, match=re.escape(
            "surface[0]: surface unit 0 of this processor draws planes, but the scene's "
            "surface[0] is a sphere; list the spheres first, one for each sphere unit")):
        program_for(ProcessorConfig(), [small_scene(surfaces=[EARTH])])


def test_short_vertical_blanking_refused(processor):
    scene = small_scene(width=16, height=12, h_blank=2, v_blank=1)
    drain = 1 * 18 + 2
    assert drain < processor.latency
    with pytest.raises(SceneError, match=re.escape(
            f"timing: {drain} blanking cycles follow the last active pixel, fewer than the "
            f"pipeline latency of {processor.latency} cycles")):
        program_for(processor, [scene])


def test_two_cycle_lines_refused(processor):
    # One pixel a line and one of blanking: 40 blank lines drain the pipeline, but the raster
    # decides the frame's end two cycles ahead and needs lines of 3.
    scene = small_scene(width=1, height=1, h_blank=1, v_blank=40)
    with pytest.raises(SceneError, match=re.escape(
            "timing: h_total = 2: the raster needs lines of at least 3 cycles")):
        program_for(processor, [scene])


# K other than 2 (the nearest hit's tournament with a bye, and with two levels), and formats
# other than the default, where G's fraction differs from V_g's (the shifts of hdl/surface.py
# and hdl/dot.py that the default formats never take). Verilator, so that every run is a full
# small frame on its own build.
# A bowl of four planes rising away from the point below the eye: looking straight down, each
# is the nearest in its own sector, and all four tie at the bottom.
BOWL = [dict(kind="plane", normal=n, d_m=-50.0)
        for n in ([-0.4, 1.0, 0.0], [0.4, 1.0, 0.0], [0.0, 1.0, -0.4], [0.0, 1.0, 0.4])]
CONFIGURATIONS = {
    "one_unit": dict(surfaces=1),
    "three_units": dict(surfaces=3),
    "four_units": dict(surfaces=4),
    "g_frac_above_vg_frac": dict(formats=Formats(g_frac=24, vg_frac=20)),
    "g_frac_below_vg_frac": dict(formats=Formats(g_frac=20, vg_frac=22)),
}


@pytest.mark.parametrize("name", sorted(CONFIGURATIONS))
def test_other_configurations(name):
    processor = ProcessorConfig(**CONFIGURATIONS[name])
    surfaces = BOWL[:processor.surfaces]
    scenes = [small_scene(pitch_deg=-90.0, position_m=[0.0, 200.0, 0.0], surfaces=surfaces),
              small_scene(pitch_deg=20.0, yaw_deg=45.0, roll_deg=20.0,
                          position_m=[20.0, 200.0, 0.0], surfaces=surfaces)]
    result = simulate(processor, scenes, backend="verilator")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    # Every unit is the nearest somewhere; the second frame, looking up out of the bowl, has
    # sky and ground.
    assert set(result.frames[0].surface[result.frames[0].hit].tolist()) == \
        set(range(len(surfaces)))
    assert result.frames[1].hit.any() and not result.frames[1].hit.all()

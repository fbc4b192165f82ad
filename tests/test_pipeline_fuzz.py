"""The whole pipeline on scenes Hypothesis draws: attitudes, eyes, screens and one to four
surfaces of every kind, on processors of each rotation form, 1 to 4 units and sphere units,
at one clock per pixel and at several, in Verilator on small frames. Every pixel and every
cycle must equal the golden model. A scene may fill every unit: at N clocks per pixel, every
clock of every lane.

The processors are the configurations that tests/test_processor.py and
tests/test_clocks_per_pixel.py build, so the fuzzing reuses their Verilator builds."""

import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from golden.scene import SceneError
from hdl.processor import ProcessorConfig
from sim.host import program_for
from sim.simulation import simulate
from tests.conftest import examples, small_scene


# (Processor keyword arguments, the kinds its units draw, in order)
CONFIGURATIONS = [
    (dict(), ("any", "any")),
    (dict(surfaces=1), ("any",)),
    (dict(surfaces=3), ("any",) * 3),
    (dict(surfaces=4), ("any",) * 4),
    (dict(rotation="first_column"), ("any", "any")),
    (dict(rotation="incremental", horizontal=1), ("horizontal", "any")),
    (dict(spheres=1), ("sphere", "any")),
    *((dict(surfaces=3, spheres=2, clocks_per_pixel=n), ("sphere", "sphere", "any"))
      for n in (2, 3, 4, 6)),
    (dict(surfaces=4, rotation="incremental", horizontal=2, clocks_per_pixel=3),
     ("horizontal", "horizontal", "any", "any")),
]
PROCESSORS = {}

angles = st.floats(-180.0, 180.0, allow_nan=False)
metres = st.floats(-500.0, 500.0, allow_nan=False)
horizontal = st.builds(lambda h: dict(kind="horizontal", height_m=h), metres)
plane = st.builds(lambda n, d: dict(kind="plane", normal=n, d_m=d),
                  st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)
                  .filter(lambda n: sum(x * x for x in n) > 0.01),
                  metres)
sphere = st.builds(lambda r: dict(kind="sphere", radius_m=r),
                   st.sampled_from([6371000.0, 1737400.0, 50000.0]))


@st.composite
def cases(draw):
    index = draw(st.integers(0, len(CONFIGURATIONS) - 1))
    kwargs, kinds = CONFIGURATIONS[index]
    surfaces = []
    for k, kind in enumerate(kinds):
        if k > 0 and draw(st.booleans()):
            break           # fewer surfaces than units
        if kind == "sphere":
            surfaces.append(draw(sphere))
        elif kind == "horizontal":
            surfaces.append(draw(horizontal))
        else:
            surfaces.append(draw(st.one_of(horizontal, plane)))
    scene = dict(yaw_deg=draw(angles), pitch_deg=draw(st.floats(-90.0, 90.0)),
                 roll_deg=draw(angles),
                 position_m=[draw(metres), draw(st.floats(1.0, 3000.0)), draw(metres)])
    size = draw(st.sampled_from([(16, 12), (24, 8), (8, 20)]))
    return index, surfaces, scene, size


@pytest.mark.slow
@settings(max_examples=examples(120), suppress_health_check=[HealthCheck.too_slow])
@given(cases())
def test_any_scene_on_any_processor_matches_golden(case):
    index, surfaces, scene, (width, height) = case
    kwargs, _ = CONFIGURATIONS[index]
    if index not in PROCESSORS:
        PROCESSORS[index] = ProcessorConfig(**kwargs)
    processor = PROCESSORS[index]
    try:
        # Enough blanking for the longest pipeline to drain.
        scene = small_scene(width=width, height=height, h_blank=16, v_blank=8,
                            surfaces=surfaces, **scene)
        program_for(processor, [scene])
    except SceneError:
        assume(False)       # a scene the loader or the processor refuses, with its message
    result = simulate(processor, [scene], backend="verilator")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]

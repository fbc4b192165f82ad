"""The whole pipeline on objects Hypothesis draws, bit for bit and cycle for cycle against the
golden model: random boxes, facets and convex solids from random half-spaces, placed in
front of random eyes, in Verilator on small frames. On the processor `cpproc sim` builds for
the airfield (slab 0 of every object unit horizontal), sharing tests/test_scenes.py's build,
and on one whose object units draw any slab (random tetrahedra, tilted facets)."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from golden.scene import (DEFAULT_SCENE_TOML, SceneError, attitude_matrix, load_scene,
                          parse_scene, resized)
from hdl.processor import ProcessorConfig, processor_for
from sim.host import program_for
from sim.simulation import simulate
from tests.conftest import examples


#: The airfield's processor as cpproc builds it, its colour stage included: the build that
#: tests/test_scenes.py runs the airfield on.
AIRFIELD = Path(__file__).parent.parent / "scenes" / "airfield.toml"
ANY_SLAB = dict(surfaces=1, objects=2, slabs=4)
PROCESSORS = {}

unit = st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: sum(x * x for x in v) > 0.05)


def _normal(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


@st.composite
def boxes(draw, centre):
    size = [draw(st.floats(1.0, 60.0)) for _ in range(3)]
    return dict(kind="box", center_m=list(centre), size_m=size,
                yaw_deg=draw(st.floats(-180.0, 180.0)))


@st.composite
def horizontal_facets(draw, centre, sides):
    sides = draw(st.sampled_from(sides))
    radius = draw(st.floats(2.0, 200.0))
    turn = draw(st.floats(0.0, 2 * math.pi))
    stretch = draw(st.floats(0.05, 1.0))     # a long thin runway, or nearly a regular polygon
    # (a quadrilateral is centrally symmetric: a parallelogram)
    vertices = [[centre[0] + radius * math.cos(turn + 2 * math.pi * k / sides),
                 centre[1],
                 centre[2] + stretch * radius * math.sin(turn + 2 * math.pi * k / sides)]
                for k in range(sides)]
    return dict(kind="facet", vertices_m=vertices)


@st.composite
def tilted_facets(draw, centre):
    # A triangle or a rectangle in a random plane: 4 or 3 slabs.
    n = _normal(draw(unit))
    a = _normal(np.cross(n, [0.3, 0.5, 0.8]))
    b = np.cross(n, a)
    radius = draw(st.floats(2.0, 100.0))
    sides = draw(st.sampled_from([3, 4]))
    return dict(kind="facet", vertices_m=[list(np.asarray(centre) + radius * (
        math.cos(2 * math.pi * k / sides) * a + math.sin(2 * math.pi * k / sides) * b))
        for k in range(sides)])


@st.composite
def hills(draw, centre, sides):
    """A base y >= centre_y and ``sides`` random slopes through a point above it."""
    top = np.asarray(centre) + [0.0, draw(st.floats(5.0, 200.0)), 0.0]
    planes = [[0.0, -1.0, 0.0, -float(centre[1])]]
    for k in range(sides):
        azimuth = 2 * math.pi * (k + draw(st.floats(-0.2, 0.2))) / sides
        slope = draw(st.floats(0.2, 3.0))
        n = _normal([math.cos(azimuth) * slope, 1.0, math.sin(azimuth) * slope])
        planes.append([*n, float(n @ top)])
    return dict(kind="solid", planes=planes)


@st.composite
def tetrahedra(draw, centre):
    """Four random half-spaces about a point, their normals near a regular tetrahedron's."""
    radius = draw(st.floats(2.0, 50.0))
    turn = attitude_matrix(*[draw(st.floats(-180.0, 180.0)) for _ in range(3)])
    planes = []
    for corner in ([1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]):
        n = _normal(turn @ _normal(corner) + 0.3 * np.asarray(draw(unit)))
        planes.append([*n, float(n @ centre) + radius * draw(st.floats(0.5, 1.5))])
    return dict(kind="solid", planes=planes)


@st.composite
def cases(draw, airfield):
    yaw, pitch, roll = (draw(st.floats(-180.0, 180.0)), draw(st.floats(-60.0, 20.0)),
                        draw(st.floats(-45.0, 45.0)))
    eye = np.array([draw(st.floats(-500.0, 500.0)), draw(st.floats(2.0, 600.0)),
                    draw(st.floats(-500.0, 500.0))])
    forward = attitude_matrix(yaw, pitch, roll)[:, 0]
    side = attitude_matrix(yaw, pitch, roll)[:, 2]

    def ahead():
        distance = draw(st.floats(20.0, 2000.0))
        return eye + forward * distance + side * distance * draw(st.floats(-0.3, 0.3))

    objects = []
    for j in range(draw(st.integers(1, 4 if airfield else 2))):
        centre = ahead()
        if airfield and j < 3:
            # Units of 3 slabs, slab 0 horizontal: a box, or a parallelogram (its plane and
            # two pairs of parallel edges).
            obj = draw(st.one_of(boxes(centre), horizontal_facets(centre, [4])))
        elif airfield:
            obj = draw(st.one_of(boxes(centre), horizontal_facets(centre, [3, 4]),
                                 hills(centre, draw(st.integers(3, 4)))))
        else:
            obj = draw(st.one_of(tetrahedra(centre), tilted_facets(centre),
                                 boxes(centre)))
        objects.append(obj)
    ground = draw(st.floats(-50.0, 0.0))
    size = draw(st.sampled_from([(16, 12), (24, 8), (8, 20)]))
    return airfield, dict(yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll,
                          position_m=[float(x) for x in eye]), ground, objects, size


def _scene(aircraft, ground, objects, width, height, shading=None):
    doc = resized(tomllib.loads(DEFAULT_SCENE_TOML), width, height, h_blank=16, v_blank=8)
    if shading is not None:
        doc["shading"] = shading
    doc["aircraft"].update(aircraft)
    doc["eye"] = dict(offset_m=[0.0, 0.0, 0.0])
    doc["screen"]["center_m"] = [1.0, 0.0, 0.0]
    doc["surface"] = [dict(kind="horizontal", height_m=ground)]
    doc["object"] = objects
    return parse_scene(doc, "<objects>")


def _run(case, backend):
    airfield, aircraft, ground, objects, (width, height) = case
    key = "airfield" if airfield else "any slab"
    if key not in PROCESSORS:
        PROCESSORS[key] = processor_for(load_scene(AIRFIELD)) if airfield else \
            ProcessorConfig(**ANY_SLAB)
    processor = PROCESSORS[key]
    try:
        # On the airfield's processor, in the texture its colour stage holds.
        shading = tomllib.loads(AIRFIELD.read_text())["shading"] if airfield else None
        scene = _scene(aircraft, ground, objects, width, height, shading)
        program_for(processor, [scene])
    except SceneError:
        assume(False)       # refused by the loader or the processor, with its message
    result = simulate(processor, [scene], backend=backend)
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    return result


@pytest.mark.slow
@settings(max_examples=examples(50), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(cases(airfield=True))
def test_objects_on_verilator_match_golden(case):
    _run(case, "verilator")


@pytest.mark.slow
@settings(max_examples=examples(50), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(cases(airfield=False))
def test_any_slab_objects_on_verilator_match_golden(case):
    _run(case, "verilator")

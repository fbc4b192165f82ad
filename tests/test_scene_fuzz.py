"""Any document either loads as a scene or is refused with a SceneError naming a field: never
another exception from deep inside. And every scene that loads can be traced by both golden
models, its values within the formats and its points within the accuracy rule."""

import copy
import math
import re
import tomllib

import numpy as np
from hypothesis import HealthCheck, example, given, settings, strategies as st

from golden.accuracy import measure
from golden.bound import RULE_FOOTPRINT, RULE_PX
from golden.fixed import (dot_normal, frame_registers, rotate, trace_fixed, trace_fixed_raw,
                          view_vectors)
from golden.formats import Formats
from golden.scene import DEFAULT_SCENE_TOML, SceneError, parse_scene
from tests.conftest import examples


F = Formats()
BASE = tomllib.loads(DEFAULT_SCENE_TOML)
FIELDS = [("aircraft", "position_m"), ("aircraft", "yaw_deg"), ("aircraft", "pitch_deg"),
          ("aircraft", "roll_deg"), ("eye", "offset_m"), ("screen", "width_px"),
          ("screen", "height_px"), ("screen", "pixel_pitch_m"), ("screen", "center_m")]
# The checks an edited field takes part in besides its own, named by the field they report:
# the eye behind the screen (center_m), the longest view vector and the finest pitch
# (pixel_pitch_m), the blanking (h_total, v_total), the eye off the ground (height_m).
ALSO_NAMED = {"aircraft.position_m": {"surface[0].height_m"},
              "eye.offset_m": {"screen.center_m", "screen.pixel_pitch_m", "surface[0].height_m"},
              "aircraft.pitch_deg": {"surface[0].height_m"},
              "aircraft.roll_deg": {"surface[0].height_m"},
              "aircraft.yaw_deg": {"surface[0].height_m"},
              "screen.center_m": {"screen.pixel_pitch_m"},
              "screen.width_px": {"timing.h_total", "screen.pixel_pitch_m"},
              "screen.height_px": {"timing.v_total", "screen.pixel_pitch_m"}}

values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10 ** 6, 10 ** 6),
    st.lists(st.floats(-1e5, 1e5), min_size=0, max_size=4),
    st.text(max_size=3), st.booleans(), st.none())


def _near(limit, *beyond):
    """Numbers within ±limit; the limit and ``beyond`` exactly and just outside, either sign;
    and the non-finite."""
    edges = [x for edge in (limit, *beyond) for x in (edge, edge * (1 + 1e-9))]
    return st.one_of(st.floats(-limit, limit), st.sampled_from(
        edges + [-x for x in edges] + [math.nan, math.inf, -math.inf]))


def _vector(numbers):
    return st.lists(numbers, min_size=3, max_size=3)


# Per field, values about its limits, so that many edits load: the angles' ranges, positions'
# 2**16 m and the position format's 2**17 m, the eye and screen's ±16 m, the blanking of the
# timing below (h_total = 20, v_total = 14), and for this screen the finest pitch (2**-21 m),
# the subnormal one, and the pitch at which the longest view vector reaches 7.99 m
# (0.8523 m).
NEAR = {("aircraft", "position_m"): _vector(_near(2.0 ** 16, 2.0 ** 17)),
        ("aircraft", "yaw_deg"): _near(360),
        ("aircraft", "pitch_deg"): _near(90),
        ("aircraft", "roll_deg"): _near(180),
        ("eye", "offset_m"): _vector(_near(16)),
        ("screen", "width_px"): st.integers(0, 20),
        ("screen", "height_px"): st.integers(0, 14),
        ("screen", "pixel_pitch_m"): st.one_of(
            st.floats(0, 1), st.sampled_from([5e-324, 2.2e-309, 4.7e-7, 4.8e-7, 0.852, 0.853])),
        ("screen", "center_m"): _vector(_near(16))}
# Half the time a value about the field's limits, half the time anything.
edits = st.lists(st.sampled_from(FIELDS).flatmap(lambda field: st.tuples(
    st.just(field), st.booleans().flatmap(lambda near: NEAR[field] if near else values))),
    max_size=3)


def _assert_fits(fmt, raw, what):
    raw = np.asarray(raw)
    assert raw.size == 0 or (raw.min() >= fmt.min_int and raw.max() <= fmt.max_int), \
        f"{what} spans [{raw.min()}, {raw.max()}] LSB, outside {fmt}: " \
        f"[{fmt.min_int}, {fmt.max_int}]"


@settings(max_examples=examples(300))
@given(edits)
# The case: a pitch the loader took and the fixed model refused.
@example([(("screen", "pixel_pitch_m"), 2.2e-309)])
def test_any_edit_loads_or_is_refused(edits):
    doc = copy.deepcopy(BASE)
    doc["screen"].update(width_px=16, height_px=12)
    doc["timing"] = dict(h_total=20, v_total=14, pixel_clock_mhz=25.0)
    for (section, key), value in edits:
        if value is None:
            doc[section].pop(key, None)
        else:
            doc[section][key] = value
    try:
        scene = parse_scene(doc)
    except SceneError as e:
        # The message starts with the field it refuses: an edited one, or one whose check an
        # edited field takes part in.
        edited = {f"{section}.{key}" for (section, key), _ in edits}
        named = set().union(edited, *(ALSO_NAMED.get(field, set()) for field in edited))
        field = re.match(r"^(\w+(?:\[\d+\])?\.\w+)(?: = | is missing: )", str(e))
        assert field is not None and field[1] in named, (str(e), sorted(named))
        return
    # Outside the try: whatever either model raises on a loaded scene fails the test, the
    # SceneError of a check the loader forgot included. measure traces both models.
    accuracy = measure(scene, F)
    # The accuracy rule (golden.bound) on every fixed hit, judged on the exact geometry. Not the
    # reach: an eye millimetres from a plane sees it nearer than lambda_min, out of range.
    assert accuracy.max_px <= RULE_PX and accuracy.max_surface <= RULE_FOOTPRINT, accuracy
    # What the loader's limits promise (golden.formats): every active pixel's V_v and V_g, and
    # so G and P, within their formats, where the hardware's registers would wrap and the int64
    # model's do not. (lambda is in range by construction: the divider flags an overflow.)
    regs = frame_registers(scene, F)
    rows, cols = np.arange(scene.height_px), np.arange(scene.width_px)
    vv = view_vectors(regs, rows, cols)
    _assert_fits(F.view, vv, "V_v")
    vg = rotate(F, regs.a, vv)
    _assert_fits(F.vg, vg, "V_g")
    for k, (kind, normal) in enumerate(zip(regs.kinds, regs.normals)):
        if kind == "plane":
            _assert_fits(F.g, dot_normal(F, normal, vg), f"G of surface {k}")
    raw = trace_fixed_raw(regs, F, rows, cols)
    for axis in "xyz":
        _assert_fits(F.point, raw[axis], f"P_{axis}")


@settings(max_examples=examples(40), suppress_health_check=[HealthCheck.too_slow])
@given(yaw=st.floats(-360, 360), pitch=st.floats(-90, 90), roll=st.floats(-180, 180),
       height=st.floats(20, 5000))
def test_fixed_points_lie_on_the_ground_within_their_resolution(yaw, pitch, roll, height):
    doc = copy.deepcopy(BASE)
    doc["aircraft"].update(yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll,
                           position_m=[0.0, height, 0.0])
    doc["screen"].update(width_px=40, height_px=30, pixel_pitch_m=0.01)
    doc["timing"] = dict(h_total=50, v_total=34, pixel_clock_mhz=25.0)
    scene = parse_scene(doc)
    frame = trace_fixed(scene, F)
    # On the plane Y = 0, to within the error the formats allow at that distance.
    footprint = frame.lam[frame.hit] * scene.pixel_pitch_m
    assert np.all(np.abs(frame.y[frame.hit]) <= footprint / 8 + 2 * F.point.lsb)
    # Against the float reference, in the measure a viewer sees: within the rule, every float
    # hit answered short of lambda's range, and the horizon in its place to within a pixel.
    accuracy = measure(scene, F)
    assert accuracy.ok, accuracy

"""Any document either loads as a scene or is refused with a SceneError: never another
exception from deep inside. And every scene that loads can be traced by both golden models."""

import copy
import math
import tomllib

import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

from golden.fixed import trace_fixed
from golden.formats import Formats
from golden.reference import trace_float
from golden.scene import DEFAULT_SCENE_TOML, SceneError, parse_scene
from tests.conftest import examples


BASE = tomllib.loads(DEFAULT_SCENE_TOML)
FIELDS = [("aircraft", "position_m"), ("aircraft", "yaw_deg"), ("aircraft", "pitch_deg"),
          ("aircraft", "roll_deg"), ("eye", "offset_m"), ("screen", "width_px"),
          ("screen", "height_px"), ("screen", "pixel_pitch_m"), ("screen", "center_m")]

values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10 ** 6, 10 ** 6),
    st.lists(st.floats(-1e5, 1e5), min_size=0, max_size=4),
    st.text(max_size=3), st.booleans(), st.none())


@settings(max_examples=examples(300))
@given(st.lists(st.tuples(st.sampled_from(FIELDS), values), max_size=3))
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
    except SceneError:
        return
    # A scene that loads is one the golden models can trace, with no NaN on a hit.
    for frame in (trace_float(scene), trace_fixed(scene, Formats())):
        assert not np.isnan(frame.x[frame.hit]).any()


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
    frame = trace_fixed(scene, Formats())
    # On the plane Y = 0, to within the error the formats allow at that distance.
    footprint = frame.lam[frame.hit] * scene.pixel_pitch_m
    assert np.all(np.abs(frame.y[frame.hit]) <= footprint / 8 + 2 * Formats().point.lsb)
    assert math.isfinite(float(np.nansum(frame.x)))

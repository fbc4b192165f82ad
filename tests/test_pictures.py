"""make pictures' verdict on the filtering issue's musts, and the zoom's window, on hand-made
figures and scenes."""

import numpy as np

from golden.psnr import bin_names
from sim.reports.pictures import (DESIGN_TAPS, ZOOM, ZOOM_WINDOW, design_table, table, verdict,
                                  zoom_window, zoomed)

from tests.conftest import small_scene


def _figures(gain, bin_gains, near=0.8, far=0.9):
    bins = [{"texels": name, "pixels": 0 if g is None else 10, "filtered_db": None,
             "point_db": None, "gain_db": g} for name, g in zip(bin_names(), bin_gains)]
    return {"samples": 16, "ground_pixels": 40, "filtered_db": 30.0 + gain, "point_db": 30.0,
            "gain_db": gain, "bins": bins,
            "sharpness": {"near": {"filtered": near, "point": 2.0},
                          "far": {"filtered": far, "point": 5.0}}}


def test_verdict_met():
    rows = [("a", _figures(6.0, [None, 0.0, 3.0, 9.0])), ("b", _figures(7.5, [1.0] * 4))]
    assert verdict(rows) == [
        "- A gain of at least +6 dB over the whole ground on every scene: met; the least is "
        "+6.0 dB, on a.",
        "- No footprint bin worse than point sampling: met.",
        "- Goal, across-view sharpness of at least 0.7 in both halves: met."]


def test_verdict_names_what_misses():
    rows = [("a", _figures(9.0, [None, 1.0, 3.0, 9.0], far=0.05)),
            ("b", _figures(3.2, [-3.8, -1.8, 0.5, 5.5], near=0.22))]
    assert verdict(rows) == [
        "- A gain of at least +6 dB over the whole ground on every scene: not met; the least "
        "is +3.2 dB, on b.",
        "- No footprint bin worse than point sampling: not met, in 2: b under 1 (-3.8 dB), "
        "b 1-4 (-1.8 dB).",
        "- Goal, across-view sharpness of at least 0.7 in both halves: not met, in 2: a far "
        "0.05, b near 0.22."]


def test_table_has_a_row_a_scene_and_a_dash_for_an_empty_bin():
    lines = table([("a", _figures(6.0, [None, 0.0, 3.0, 9.0]))]).splitlines()
    assert len(lines) == 3
    assert all(line.count("|") == lines[0].count("|") for line in lines)
    assert "| - (0 px) |" in lines[2] and "+9.0 dB (10 px)" in lines[2]


def test_zoom_window_is_in_the_frame_on_the_ground():
    scene = small_scene(200, 120)
    top, left = zoom_window(scene)
    width, height = ZOOM_WINDOW
    assert left == 20 and 0 <= top <= scene.height_px - height
    images = [np.full((120, 200, 3), k, dtype=np.uint8) for k in (1, 2, 3)]
    strip = zoomed(images, top, left)
    assert strip.shape == (height * ZOOM, 3 * width * ZOOM, 3)
    assert (strip[:, :width * ZOOM] == 1).all() and (strip[:, -width * ZOOM:] == 3).all()


def test_design_table_has_each_taps_gain():
    rows = [("a", {m: _figures(float(m), [None, 1.0, 2.0, 3.0]) for m in DESIGN_TAPS})]
    lines = design_table(rows).splitlines()
    assert len(lines) == 3 and all(line.count("|") == lines[0].count("|") for line in lines)
    for m in DESIGN_TAPS:
        assert f"| {float(m):+.1f} dB | - / +1.0 dB / +2.0 dB / +3.0 dB | 0.80 / 0.90 |" in \
            lines[2]

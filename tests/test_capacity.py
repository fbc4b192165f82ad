"""make capacity's search: the most boxes that fit, by bisection, and the refusal of one more,
against a stand-in fit whose limit is known; and the scenes it draws."""

import pytest

from golden.objects import OBJECT_LIMIT
from sim.fpga.fit import FitError
from sim.reports import capacity


@pytest.mark.parametrize("limit", [-1, 0, 3, OBJECT_LIMIT])
def test_most_boxes_finds_the_limit(limit, monkeypatch):
    tried = []

    def fit_board(scene, target, **_):
        boxes = len(scene.objects)
        tried.append(boxes)
        if boxes > limit:
            raise FitError(f"{boxes} boxes do not fit the {target}")
        return f"fit of {boxes}"

    monkeypatch.setattr(capacity, "fit_board", fit_board)
    boxes, fit, refusal = capacity.most_boxes("ulx3s-25f", "640x480@60", lambda stage: None)
    assert boxes == limit
    assert fit == (None if limit < 0 else f"fit of {limit}")
    assert refusal == (None if limit == OBJECT_LIMIT else
                       f"{limit + 1} boxes do not fit the ecp5-25k")
    # Bisection over 0 to the limit of objects: at most four tries.
    assert len(tried) <= 4


@pytest.mark.parametrize("mode", capacity.CAPACITY_MODES)
def test_boxes_stand_on_the_ground_in_the_mode(mode):
    scene = capacity.scene_with_boxes(mode, OBJECT_LIMIT)
    assert scene.timing.mode == mode and len(scene.objects) == OBJECT_LIMIT
    assert all(len(obj.slabs) == 3 for obj in scene.objects)

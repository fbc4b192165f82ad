import copy
import tomllib

import pytest

from golden.scene import DEFAULT_SCENE_TOML, parse_scene


@pytest.fixture
def default_doc():
    """The default scene as a TOML document (a dict) to edit."""
    return copy.deepcopy(tomllib.loads(DEFAULT_SCENE_TOML))


def small_scene(width=64, height=48, h_blank=16, v_blank=4, surfaces=None, **aircraft):
    """A small test frame of the default geometry: the screen shrunk, its pitch scaled up so the
    field of view stays the default one, and an explicit timing."""
    doc = tomllib.loads(DEFAULT_SCENE_TOML)
    doc["screen"].update(width_px=width, height_px=height,
                         pixel_pitch_m=doc["screen"]["pixel_pitch_m"] * 640 / width)
    doc["timing"] = dict(h_total=width + h_blank, v_total=height + v_blank,
                         pixel_clock_mhz=25.0)
    doc["aircraft"].update(aircraft)
    if surfaces is not None:
        doc["surface"] = surfaces
    return parse_scene(doc, "<small>")

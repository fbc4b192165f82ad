"""Accuracy of the fixed-point model against the float reference, in pixel footprints.

A pixel's footprint is lambda·pitch, the distance one pixel step spans at the hit point. The
measure compares P of the two models on every pixel both hit, and lists the pixels where they
disagree on hit or miss within ``RANGE_M`` of the eye, apart from those within one pixel of the
float reference's horizon.
"""

import math
import tomllib
from dataclasses import dataclass

import numpy as np

from .fixed import trace_fixed
from .reference import trace_float
from .scene import DEFAULT_SCENE_TOML, parse_scene


__all__ = ["RANGE_M", "FOOTPRINT_BOUND", "Accuracy", "measure", "random_scenes"]


#: Within this distance from the eye every float hit must be a fixed hit.
RANGE_M = 20000.0
#: |P_fixed - P_float| must stay below this many footprints on every pixel both models hit.
FOOTPRINT_BOUND = 1 / 8


@dataclass(frozen=True)
class Accuracy:
    name: str
    pixels: int
    hits_float: int
    hits_fixed: int
    max_error: float          # footprints
    p999_error: float         # footprints
    farthest_hit_m: float     # the farthest fixed-model hit from the eye
    missed_in_range: int      # float hits within RANGE_M that the fixed model misses
    extra_hits: int           # fixed hits where the float reference sees nothing

    @property
    def ok(self):
        return self.max_error < FOOTPRINT_BOUND and self.missed_in_range == 0 \
            and self.extra_hits == 0


def _near_horizon(hit):
    """Pixels whose 3x3 neighbourhood holds both hits and misses of the float reference."""
    padded = np.pad(hit, 1, mode="edge")
    h, w = hit.shape
    near = np.zeros_like(hit)
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            near |= padded[dr:dr + h, dc:dc + w] != hit
    return near


def measure(scene, formats, name=None):
    ref = trace_float(scene)
    fix = trace_fixed(scene, formats)
    both = ref.hit & fix.hit
    footprint = ref.lam * scene.pixel_pitch_m
    error = np.linalg.norm(ref.point() - fix.point(), axis=-1)[both] / footprint[both]
    distance = np.linalg.norm(fix.point() - scene.eye_position(), axis=-1)
    ref_distance = np.linalg.norm(ref.point() - scene.eye_position(), axis=-1)
    in_range = ref.hit & (ref_distance < RANGE_M) & ~_near_horizon(ref.hit)
    return Accuracy(
        name=name or scene.source,
        pixels=ref.hit.size,
        hits_float=int(ref.hit.sum()),
        hits_fixed=int(fix.hit.sum()),
        max_error=float(error.max()) if error.size else 0.0,
        p999_error=float(np.percentile(error, 99.9)) if error.size else 0.0,
        farthest_hit_m=float(distance[fix.hit].max()) if fix.hit.any() else 0.0,
        missed_in_range=int((in_range & ~fix.hit).sum()),
        extra_hits=int((fix.hit & ~ref.hit).sum()))


def random_scenes(count, seed=2026, width=320, height=240):
    """``count`` seeded random scenes above one or two planes (horizontal or tilted up to 20
    degrees), eye and screen placed at random. Four in five fly 100-3000 m high in any attitude,
    the horizon often in view; every fifth is a close-up, 5-100 m high looking steeply down
    (pitch -65 to -90 degrees), where the footprints are millimetres."""
    rng = np.random.default_rng(seed)
    base = tomllib.loads(DEFAULT_SCENE_TOML)
    for i in range(count):
        doc = {key: dict(value) for key, value in base.items() if key != "surface"}
        close_up = i % 5 == 4
        position = [rng.uniform(-5000, 5000), 0.0, rng.uniform(-5000, 5000)]
        pitch = rng.uniform(-90, -65) if close_up else rng.uniform(-60, 30)
        doc["aircraft"] = dict(position_m=position, yaw_deg=rng.uniform(-180, 180),
                               pitch_deg=pitch, roll_deg=rng.uniform(-90, 90))
        eye = [rng.uniform(-2, 2), rng.uniform(-1, 2), rng.uniform(-1, 1)]
        doc["eye"] = dict(offset_m=eye)
        doc["screen"] = dict(width_px=width, height_px=height,
                             pixel_pitch_m=rng.uniform(0.0003, 0.001),
                             center_m=[eye[0] + rng.uniform(0.5, 2.0),
                                       eye[1] + rng.uniform(-0.05, 0.05),
                                       eye[2] + rng.uniform(-0.05, 0.05)])
        doc["timing"] = dict(h_total=width + 16, v_total=height + 4, pixel_clock_mhz=25.0)
        # Lift the aircraft so the eye is at that height above the highest point of the
        # ground directly below it, then place the surfaces relative to it.
        altitude = rng.uniform(5, 100) if close_up else rng.uniform(100, 3000)
        surfaces = []
        for _ in range(rng.integers(1, 3)):
            if rng.random() < 0.5:
                surfaces.append(dict(kind="horizontal", height_m=rng.uniform(-50, 50)))
            else:
                tilt, azimuth = math.radians(rng.uniform(1, 20)), rng.uniform(0, 2 * math.pi)
                normal = [math.sin(tilt) * math.cos(azimuth), math.cos(tilt),
                          math.sin(tilt) * math.sin(azimuth)]
                surfaces.append(dict(kind="plane", normal=normal, d_m=0.0))
        doc["surface"] = surfaces
        scene = parse_scene(doc, f"random[{i}]")
        eye_g = scene.eye_position() - np.asarray(scene.position_m)
        for s in surfaces:
            if s["kind"] == "plane":
                n = np.asarray(s["normal"])
                s["d_m"] = float(n[0] * position[0] + n[2] * position[2]) \
                    + rng.uniform(-50, 50) * n[1]
        # Height of the ground under the eye: the highest surface along the vertical.
        ground = max((s["height_m"] if s["kind"] == "horizontal" else
                      (s["d_m"] - s["normal"][0] * (position[0] + eye_g[0])
                       - s["normal"][2] * (position[2] + eye_g[2])) / s["normal"][1])
                     for s in surfaces)
        position[1] = ground + altitude - eye_g[1]
        yield parse_scene(doc, f"random[{i}]")

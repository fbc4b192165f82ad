"""Accuracy of the fixed-point model, in the measure a viewer sees, and the scenes it is tried on.

The rule (``golden.bound``): every point the fixed model reports as a hit, projected onto the
surface it names and reprojected through the exact eye, lands within 1/8 pixel of its pixel's
centre (``golden.screen``), and lies within 1/8 of lambda·pitch of that surface. Where that
cannot be guaranteed the pixel is "out of range". The older measure, |P_fixed - P_float| in
footprints lambda·pitch, is kept as a second figure: at grazing incidence it overstates what can
be seen by 1/sin(grazing angle).
"""

import math
import tomllib
from dataclasses import dataclass

import numpy as np

from .bound import RULE_FOOTPRINT, RULE_PX
from .fixed import trace_fixed
from .reference import trace_float
from .scene import DEFAULT_SCENE_TOML, SceneError, attitude_matrix, parse_scene
from .screen import footprint_errors, screen_errors


__all__ = ["REACH_HORIZON", "REACH_LAMBDA", "Accuracy", "measure", "random_scenes", "sweep_scenes",
           "object_scenes"]


#: On a sphere, every pixel whose ray meets it nearer than REACH_HORIZON of the horizon
#: distance must be answered; over a plane, every one nearer than REACH_LAMBDA of lambda's range
#: (the other half is the margin for the direction error of V_g at grazing incidence).
REACH_HORIZON = 0.95
REACH_LAMBDA = 0.5


@dataclass(frozen=True)
class Accuracy:
    name: str
    pixels: int
    hits_float: int
    hits_fixed: int
    out_of_range: int         # fixed pixels out of range
    lost: int                 # float hits within reach that the fixed model puts out of range
    missed: int               # float hits the fixed model calls sky, away from the horizon
    horizon_px: int           # the most that a column's count of sky pixels differs
    max_px: float             # screen measure: pixels
    max_surface: float        # distance from the surface, footprints
    max_footprint: float      # |P_fixed - P_float|, footprints, where both hit
    farthest_hit_m: float     # the farthest fixed-model hit from the eye
    misnamed: int             # fixed hits naming a surface, object or face that the float
                              # reference shows nowhere in their 3x3 neighbourhood
    reach: float              # the nearest exact hit left unanswered, as a fraction of its
                              # limit (inf: every exact hit is answered)
    limit: str                # "the horizon" or "lambda's range"
    limit_m: float            # that limit in metres, on the centre ray

    @property
    def ok(self):
        return self.max_px <= RULE_PX and self.max_surface <= RULE_FOOTPRINT \
            and self.missed == 0 and self.lost == 0 and self.horizon_px <= 1 \
            and self.misnamed == 0


def _near_horizon(hit):
    """Pixels whose 3x3 neighbourhood holds both hits and misses of the float reference."""
    padded = np.pad(hit, 1, mode="edge")
    h, w = hit.shape
    near = np.zeros_like(hit)
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            near |= padded[dr:dr + h, dc:dc + w] != hit
    return near


def _misnamed(fix, ref):
    """Fixed hits whose (surface, face) the float reference gives to none of the 3x3 pixels
    around them: within a pixel of an edge or a silhouette the answer may be either side's,
    but never one that is not there."""
    name = np.where(fix.hit, fix.surface.astype(np.int64) * 1024 + fix.face, -1)
    truth = np.pad(np.where(ref.hit, ref.surface.astype(np.int64) * 1024 + ref.face, -2), 1,
                   mode="edge")
    h, w = fix.hit.shape
    seen = np.zeros_like(fix.hit)
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            seen |= truth[dr:dr + h, dc:dc + w] == name
    return int((fix.hit & ~seen).sum())


def _max(values):
    return float(np.max(values)) if values.size else 0.0


def measure(scene, formats, name=None):
    ref = trace_float(scene)
    fix = trace_fixed(scene, formats)
    errors = screen_errors(scene, fix)
    eye = scene.eye_position()
    # Each exact hit's distance as a fraction of the limit within which it must be answered:
    # the horizon distance on a sphere, lambda's range over a plane.
    fraction = ref.lam / formats.lam.max_value
    required = np.where(ref.hit, REACH_LAMBDA, 0.0)
    limit = "lambda's range"
    centre = scene.view_vectors()[scene.height_px // 2, scene.width_px // 2]
    limit_m = formats.lam.max_value * float(np.linalg.norm(centre))
    ref_distance = np.linalg.norm(ref.point() - eye, axis=-1)
    for k, surface in enumerate(scene.surfaces):
        if not surface.is_plane:
            limit, limit_m = "the horizon", surface.sphere_geometry(eye).horizon
            on_sphere = ref.surface == k
            fraction = np.where(on_sphere, ref_distance / limit_m, fraction)
            required = np.where(on_sphere, REACH_HORIZON, required)
    unanswered = ref.hit & ~fix.hit
    distance = np.linalg.norm(fix.point() - eye, axis=-1)
    sky_fixed = (~fix.hit & ~fix.oor).sum(axis=0)
    sky_float = (~ref.hit).sum(axis=0)
    return Accuracy(
        name=name or scene.source,
        pixels=ref.hit.size,
        hits_float=int(ref.hit.sum()),
        hits_fixed=int(fix.hit.sum()),
        out_of_range=int(fix.oor.sum()),
        lost=int((ref.hit & (fraction < required) & fix.oor).sum()),
        missed=int((ref.hit & ~fix.hit & ~fix.oor & ~_near_horizon(ref.hit)).sum()),
        horizon_px=int(np.abs(sky_fixed - sky_float).max()),
        max_px=_max(errors.px[fix.hit]),
        max_surface=_max(errors.surface[fix.hit]),
        max_footprint=_max(footprint_errors(scene, fix, ref)[fix.hit & ref.hit]),
        farthest_hit_m=_max(distance[fix.hit]),
        misnamed=_misnamed(fix, ref),
        reach=float(fraction[unanswered].min()) if unanswered.any() else math.inf,
        limit=limit, limit_m=limit_m)


def _document(position, yaw, pitch, roll, surfaces, width, height, eye=(0.5, 1.2, -0.3),
              screen=(1.0, 0.0, 0.0), pitch_m=0.000625 * 640 / 320):
    doc = tomllib.loads(DEFAULT_SCENE_TOML)
    doc["aircraft"] = dict(position_m=list(position), yaw_deg=yaw, pitch_deg=pitch,
                           roll_deg=roll)
    doc["eye"] = dict(offset_m=list(eye))
    doc["screen"] = dict(width_px=width, height_px=height, pixel_pitch_m=pitch_m,
                         center_m=[e + s for e, s in zip(eye, screen)])
    doc["timing"] = dict(h_total=width + 16, v_total=height + 4, pixel_clock_mhz=25.0)
    doc["surface"] = surfaces
    return doc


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


def object_scenes(count, seed=12, width=160, height=120):
    """``count`` seeded random scenes of objects on flat ground, seen from 20-400 m up, looking
    at a point 300 m to 2.5 km ahead in any heading: a runway facet towards it, a box or two (a
    building) and a convex solid (a hill, planes at random slopes about a point, the ground its
    base) around it. Where the eye would be inside an object, the scene is drawn again."""
    rng = np.random.default_rng(seed)
    made = 0
    while made < count:
        yaw = rng.uniform(-180, 180)
        altitude = rng.uniform(20, 400)
        heading = attitude_matrix(yaw, 0.0, 0.0)[:, 0]
        side = np.cross(heading, [0.0, 1.0, 0.0])
        distance = rng.uniform(300, 2500)
        target = heading * distance

        def near(spread):
            return target + heading * rng.uniform(-spread, spread) * distance \
                + side * rng.uniform(-spread, spread) * distance * 0.2

        start = target - heading * rng.uniform(0.1, 0.5) * distance
        end = start + heading * rng.uniform(500, 3000)
        half = side * rng.uniform(15, 40)
        objects = [dict(kind="facet", vertices_m=[list(start - half), list(end - half),
                                                 list(end + half), list(start + half)])]
        for _ in range(rng.integers(1, 3)):
            size = [rng.uniform(5, 80), rng.uniform(5, 60), rng.uniform(5, 80)]
            centre = near(0.3)
            centre[1] = size[1] / 2
            objects.append(dict(kind="box", center_m=list(centre), size_m=size,
                                yaw_deg=rng.uniform(-90, 90)))
        hill = near(0.5)
        rise = rng.uniform(30, 300)
        planes = [[0.0, -1.0, 0.0, 0.0]]
        sides = int(rng.integers(4, 7))
        for k in range(sides):
            azimuth = 2 * math.pi * (k + rng.uniform(-0.2, 0.2)) / sides
            slope = rng.uniform(0.3, 1.5)
            n = np.array([math.cos(azimuth) * slope, 1.0, math.sin(azimuth) * slope])
            n /= np.linalg.norm(n)
            # Through the point `rise` above the hill's centre.
            planes.append([*n, float(n @ (hill + [0.0, rise, 0.0]))])
        objects.append(dict(kind="solid", planes=planes))
        pitch = -math.degrees(math.atan2(altitude, distance)) + rng.uniform(-3, 3)
        doc = _document((0.0, altitude, 0.0), yaw, pitch, rng.uniform(-20, 20),
                        [dict(kind="horizontal", height_m=0.0)], width, height)
        doc["object"] = objects
        try:
            scene = parse_scene(doc, f"objects[{made}]")
        except SceneError:
            continue
        made += 1
        yield scene


#: The earth's radius, in metres.
EARTH_RADIUS_M = 6371000.0


def sweep_scenes(width=160, height=121, seed=8):
    """The dense sweep of docs/accuracy.md, which the choice of formats never saw: altitudes of
    1-100 m over a plane and 5-12,000 m over the earth's sphere, each in three attitudes (the
    middle row of the odd-height screen aimed 1e-9, 1e-6 and 1e-3 rad below the horizon, so
    that rows above and below it graze the surface at every angle), plus seeded random attitudes
    at every range. The screen is the default one at half size; the eye is 1.3 m above the
    aircraft's centre, so the altitudes are the eye's."""
    rng = np.random.default_rng(seed)
    eye = (0.0, 0.0, 0.0)
    pitch_m = 0.000625 * 640 / width
    cases = [("plane", a) for a in (1.0, 3.0, 10.0, 30.0, 100.0)] + \
            [("sphere", a) for a in (5.0, 30.0, 300.0, 3000.0, 12000.0)]
    for kind, altitude in cases:
        if kind == "plane":
            surfaces = [dict(kind="horizontal", height_m=0.0)]
            dip = 0.0
        else:
            surfaces = [dict(kind="sphere", radius_m=EARTH_RADIUS_M)]
            dip = math.acos(EARTH_RADIUS_M / (EARTH_RADIUS_M + altitude))
        attitudes = [(0.0, -math.degrees(dip + below), 0.0) for below in (1e-9, 1e-6, 1e-3)]
        attitudes += [(rng.uniform(-180, 180), rng.uniform(-90, 10), rng.uniform(-180, 180))
                      for _ in range(3)]
        for j, (yaw, pitch, roll) in enumerate(attitudes):
            doc = _document((0.0, altitude, 0.0), yaw, pitch, roll, surfaces, width, height,
                            eye=eye, pitch_m=pitch_m)
            label = (f"{kind} {altitude:g} m, {('1e-9', '1e-6', '1e-3')[j]} rad below the "
                     f"horizon" if j < 3 else f"{kind} {altitude:g} m, random attitude {j - 2}")
            yield parse_scene(doc, label)

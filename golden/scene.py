"""Scenes: the aircraft, the eye, the screen, the video timing and the displayed surfaces.

A scene is read from TOML (the schema is in docs/scene.md) and checked completely before any
computation: every problem is reported as one :class:`SceneError` naming the field, the value and
what is allowed. The geometry conventions live here, in one place, and both the float reference
and the fixed-point model read them from the same :class:`Scene`.
"""

import copy
import functools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .formats import EYE_LIMIT_M, POSITION_LIMIT_M, VIEW_NORM_LIMIT_M, Formats
from .objects import (FACET_VERTEX_LIMIT, OBJECT_LIMIT, SLAB_LIMIT, ObjectError, box, facet,
                      solid, unit_plane)
from .shading import ShadingError
from .shading_table import Shading


__all__ = ["SceneError", "Timing", "Surface", "SphereGeometry", "sphere_geometry",
           "sphere_power", "Scene", "MODES",
           "DEFAULT_SCENE_TOML", "RADIUS_LIMITS_M", "MIN_ALTITUDE_M", "PLANE_CLEARANCE_M",
           "BUDGET_NS", "SCREEN_LIMIT_PX", "SURFACE_LIMIT", "PIXEL_CLOCK_LIMIT_MHZ",
           "SCENE_FILE_LIMIT_BYTES", "load_scene", "parse_scene", "check_scene", "default_scene",
           "resized", "Fields",
           "attitude_matrix"]


#: The paper's real-time budget: one pixel in at most 50 ns.
BUDGET_NS = 50.0
#: The largest screen side; the hardware's raster counters bound their totals separately.
SCREEN_LIMIT_PX = 4096
#: The most surfaces a scene lists. The hardware draws each with a surface unit of its own: the
#: limit keeps the processor built for any scene to a size that elaborates in seconds.
SURFACE_LIMIT = 16
#: The fastest pixel clock, 1 ns a pixel: far beyond the FPGAs the processor is built for, and
#: clear of the clocks whose half period the waveforms' picosecond timescale rounds to nothing.
PIXEL_CLOCK_LIMIT_MHZ = 1000.0
#: The largest scene file read; a scene is a few kilobytes of TOML, and the limit keeps a wrong
#: path (a device, a big binary) from being read whole into memory.
SCENE_FILE_LIMIT_BYTES = 1 << 20


class SceneError(ValueError):
    """A scene that cannot be drawn; the message names the field, the value and what is allowed."""


#: Standard video modes (VESA DMT and CEA-861): active size, totals, pixel clock, the sync
#: pulses as [start, stop) in columns and lines, counted from the first active pixel, and
#: whether each pulse is high (positive) on the wire.
MODES = {
    "640x480@60":   dict(width=640,  height=480,  h_total=800,  v_total=525,
                         pixel_clock_mhz=25.175, hsync=(656, 752),   vsync=(490, 492),
                         sync_high=(False, False)),
    "800x600@60":   dict(width=800,  height=600,  h_total=1056, v_total=628,
                         pixel_clock_mhz=40.0,   hsync=(840, 968),   vsync=(601, 605),
                         sync_high=(True, True)),
    "1024x768@60":  dict(width=1024, height=768,  h_total=1344, v_total=806,
                         pixel_clock_mhz=65.0,   hsync=(1048, 1184), vsync=(771, 777),
                         sync_high=(False, False)),
    "1280x720@60":  dict(width=1280, height=720,  h_total=1650, v_total=750,
                         pixel_clock_mhz=74.25,  hsync=(1390, 1430), vsync=(725, 730),
                         sync_high=(True, True)),
    "1920x1080@60": dict(width=1920, height=1080, h_total=2200, v_total=1125,
                         pixel_clock_mhz=148.5,  hsync=(2008, 2052), vsync=(1084, 1089),
                         sync_high=(True, True)),
    "1920x1080@30": dict(width=1920, height=1080, h_total=2200, v_total=1125,
                         pixel_clock_mhz=74.25,  hsync=(2008, 2052), vsync=(1084, 1089),
                         sync_high=(True, True)),
}

DEFAULT_SCENE_TOML = """\
# The built-in default scene: 640x480 at 60 Hz, 300 m over flat ground, nose 3 degrees down,
# banked 5 degrees to the right, the horizon in view.
[aircraft]
position_m = [0.0, 300.0, 0.0]
yaw_deg = 30.0
pitch_deg = -3.0
roll_deg = 5.0

[eye]
offset_m = [0.5, 1.2, -0.3]

[screen]
width_px = 640
height_px = 480
pixel_pitch_m = 0.000625
center_m = [1.5, 1.2, -0.3]

[timing]
mode = "640x480@60"

[[surface]]
kind = "horizontal"
height_m = 0.0
"""


@dataclass(frozen=True)
class Timing:
    """Video timing: active area first, then blanking; sync pulses as [start, stop)."""
    width: int
    height: int
    h_total: int
    v_total: int
    pixel_clock_mhz: float
    hsync: tuple
    vsync: tuple
    mode: str = None
    sync_high: tuple = (False, False)

    @property
    def period_ns(self):
        return 1000.0 / self.pixel_clock_mhz

    @property
    def frame_cycles(self):
        return self.h_total * self.v_total


#: Sphere radii, in metres: from a 1 km hill to well beyond the earth's 6,371 km.
RADIUS_LIMITS_M = (1000.0, 2.0 ** 26)


@dataclass(frozen=True)
class SphereGeometry:
    """A sphere seen from the eye: e = r_h - c, rho = |e|, the local vertical u = e/rho, the
    altitude a = rho - R, k = a(2R + a)/rho^2, F = a(2R + a)/rho, and the horizon distance
    sqrt(2Ra + a^2). lambda = F / (-(u·V) + sqrt((u·V)^2 - k|V|^2)) is the nearer intersection,
    where u·V < 0 and (u·V)^2 >= k|V|^2."""
    u: np.ndarray
    rho: float
    altitude: float
    k: float
    f: float
    horizon: float


@dataclass(frozen=True)
class Surface:
    """A displayed surface. Planes (``horizontal`` and ``plane``) are ``r·normal = d_m`` with a
    unit normal: the plane the scene wrote as n·r = d, both divided by |n|; a ``sphere`` of
    ``radius_m`` touches the plane XZ at the origin from below."""
    kind: str
    normal: tuple = None
    d_m: float = None
    radius_m: float = None

    @property
    def is_plane(self):
        return self.kind != "sphere"

    @property
    def center(self):
        """A sphere's centre, (0, -R, 0)."""
        return np.array([0.0, -self.radius_m, 0.0])

    def sphere_geometry(self, eye):
        """The :class:`SphereGeometry` of this sphere from ``eye``."""
        return sphere_geometry(self.radius_m, eye)


def sphere_power(radius, point):
    """|P - c|^2 - R^2 for the sphere of radius R with centre c = (0, -R, 0), formed as
    x^2 + y^2 + z^2 + 2Ry so that a point metres from a sphere of 6,371 km loses nothing to
    the cancellation of R^2; ``point`` has shape (..., 3)."""
    point = np.asarray(point, dtype=np.float64)
    return np.einsum("...i,...i", point, point) + 2.0 * radius * point[..., 1]


def sphere_geometry(radius, eye):
    """The :class:`SphereGeometry` of the sphere of ``radius`` (centre (0, -R, 0)) from
    ``eye``; a(2R + a) = rho^2 - R^2 is :func:`sphere_power`."""
    x, y, z = (float(c) for c in eye)
    e = np.array([x, y + radius, z])
    rho = float(np.linalg.norm(e))
    excess = float(sphere_power(radius, (x, y, z)))
    return SphereGeometry(e / rho, rho, excess / (rho + radius), excess / (rho * rho),
                          excess / rho, math.sqrt(max(excess, 0.0)))


@dataclass(frozen=True)
class Scene:
    position_m: tuple
    yaw_deg: float
    pitch_deg: float
    roll_deg: float
    eye_offset_m: tuple
    width_px: int
    height_px: int
    pixel_pitch_m: float
    screen_center_m: tuple
    timing: Timing
    surfaces: tuple
    source: str = "<default>"
    objects: tuple = ()
    shading: Shading = None

    def __post_init__(self):
        if self.shading is None:
            object.__setattr__(self, "shading", _default_shading())

    def attitude(self):
        """The rotation A = R_Y(yaw)·R_Z(pitch)·R_X(roll) of eq. 17, v-system to g-system."""
        return attitude_matrix(self.yaw_deg, self.pitch_deg, self.roll_deg)

    def eye_position(self):
        """r_h = r0 + A·h: the eye in the g-system (eqs. 16, 21)."""
        return np.asarray(self.position_m) + self.attitude() @ np.asarray(self.eye_offset_m)

    def view_constants(self):
        """(U_3, V_0, W_0, pitch): the view vector of pixel (r, c) is
        V_v = (U_3, V_0 - r·pitch, W_0 + c·pitch), the centre of pixel (0, 0) being at
        Y_3 = (height/2 - 0.5)·pitch, Z_3 = (0.5 - width/2)·pitch."""
        u_h, v_h, w_h = self.eye_offset_m
        o_u, o_v, o_w = self.screen_center_m
        p = self.pixel_pitch_m
        return (o_u - u_h,
                o_v - v_h + (self.height_px / 2 - 0.5) * p,
                o_w - w_h + (0.5 - self.width_px / 2) * p,
                p)

    def view_vectors(self, rows=None, cols=None):
        """V_v for every pixel, shape (height, width, 3), in metres, in the v-system."""
        u3, v0, w0, p = self.view_constants()
        rows = np.arange(self.height_px) if rows is None else rows
        cols = np.arange(self.width_px) if cols is None else cols
        vv = np.empty((len(rows), len(cols), 3))
        vv[..., 0] = u3
        vv[..., 1] = (v0 - rows * p)[:, None]
        vv[..., 2] = (w0 + cols * p)[None, :]
        return vv


def attitude_matrix(yaw_deg, pitch_deg, roll_deg):
    """A = R_Y(psi)·R_Z(theta)·R_X(gamma), right-handed active rotations (eq. 17)."""
    psi, theta, gamma = (math.radians(a) for a in (yaw_deg, pitch_deg, roll_deg))
    cy, sy = math.cos(psi), math.sin(psi)
    cz, sz = math.cos(theta), math.sin(theta)
    cx, sx = math.cos(gamma), math.sin(gamma)
    r_y = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    r_z = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    r_x = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return r_y @ r_z @ r_x


# Checking fields.

def _fmt(value):
    return repr(value)


class Fields:
    """One TOML table being read: every read is checked, and what was not read is unknown."""

    def __init__(self, table, path):
        self.path = path
        if not isinstance(table, dict):
            raise SceneError(f"{path} = {_fmt(table)}: must be a table")
        self.table = table
        self.read = set()

    def name(self, key):
        return f"{self.path}.{key}" if self.path else key

    def has(self, key):
        return key in self.table

    def raw(self, key, allowed):
        self.read.add(key)
        if key not in self.table:
            raise SceneError(f"{self.name(key)} is missing: {allowed}")
        return self.table[key]

    def number(self, key, allowed="must be a finite number", low=None, high=None,
               low_open=False):
        value = self.raw(key, allowed)
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise SceneError(f"{self.name(key)} = {_fmt(value)}: {allowed}")
        if (low is not None and (value < low or (low_open and value == low))) \
                or (high is not None and value > high):
            raise SceneError(f"{self.name(key)} = {_fmt(value)}: {allowed}")
        return float(value)

    def integer(self, key, allowed, low=1, high=None):
        value = self.raw(key, allowed)
        if isinstance(value, bool) or not isinstance(value, int) or value < low \
                or (high is not None and value > high):
            raise SceneError(f"{self.name(key)} = {_fmt(value)}: {allowed}")
        return value

    def vector(self, key, allowed, limit=None):
        value = self.raw(key, allowed)
        if not isinstance(value, list) or len(value) != 3 or any(
                isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x)
                or (limit is not None and abs(x) > limit) for x in value):
            raise SceneError(f"{self.name(key)} = {_fmt(value)}: {allowed}")
        return tuple(float(x) for x in value)

    def interval(self, key, allowed, low, high):
        value = self.raw(key, allowed)
        if not isinstance(value, list) or len(value) != 2 or any(
                isinstance(x, bool) or not isinstance(x, int) for x in value) \
                or not low <= value[0] < value[1] <= high:
            raise SceneError(f"{self.name(key)} = {_fmt(value)}: {allowed}")
        return tuple(value)

    def string(self, key, choices):
        allowed = f"must be one of {', '.join(repr(c) for c in choices)}"
        value = self.raw(key, allowed)
        if value not in choices:
            raise SceneError(f"{self.name(key)} = {_fmt(value)}: {allowed}")
        return value

    def done(self, allowed_keys=None):
        unknown = sorted(set(self.table) - self.read)
        if unknown:
            known = ", ".join(sorted(allowed_keys if allowed_keys is not None else self.read))
            raise SceneError(f"{self.name(unknown[0])} = {_fmt(self.table[unknown[0]])}: "
                             f"unknown field; {self.path or 'a scene'} has {known}")


_POSITION = f"must be 3 finite numbers in metres, each within ±{POSITION_LIMIT_M:g}"


def parse_scene(document, source="<scene>"):
    """Build a :class:`Scene` from a parsed TOML document (a dict), checking every field."""
    top = Fields(document, "")
    sections = ("aircraft", "eye", "screen", "timing", "surface", "object", "shading")
    for key in sections[:-3]:
        top.raw(key, "the section is required")

    aircraft = Fields(document["aircraft"], "aircraft")
    position = aircraft.vector("position_m", _POSITION, POSITION_LIMIT_M)
    yaw = aircraft.number("yaw_deg", "must be a finite number of degrees in [-360, 360]",
                          -360, 360)
    pitch = aircraft.number("pitch_deg", "must be a finite number of degrees in [-90, 90]",
                            -90, 90)
    roll = aircraft.number("roll_deg", "must be a finite number of degrees in [-180, 180]",
                           -180, 180)
    aircraft.done()

    eye = Fields(document["eye"], "eye")
    offset = eye.vector("offset_m", f"must be 3 finite numbers in metres, each within "
                                    f"±{EYE_LIMIT_M:g}", EYE_LIMIT_M)
    eye.done()

    screen = Fields(document["screen"], "screen")
    size = f"must be a positive integer number of pixels, at most {SCREEN_LIMIT_PX}"
    width = screen.integer("width_px", size, high=SCREEN_LIMIT_PX)
    height = screen.integer("height_px", size, high=SCREEN_LIMIT_PX)
    pixel_pitch = screen.number("pixel_pitch_m", f"must be a positive finite number of metres, "
                                                 f"less than {VIEW_NORM_LIMIT_M:g}",
                                0.0, VIEW_NORM_LIMIT_M, low_open=True)
    center = screen.vector("center_m", f"must be 3 finite numbers in metres, each within "
                                       f"±{EYE_LIMIT_M:g}", EYE_LIMIT_M)
    screen.done()
    if center[0] - offset[0] <= 0:
        raise SceneError(f"screen.center_m = {list(center)!r}: its first coordinate "
                         f"U_3 + U_h must exceed the eye's U_h = {offset[0]!r}; "
                         f"the eye is behind or on the screen")

    timing = _parse_timing(Fields(document["timing"], "timing"), width, height)

    surfaces = top.raw("surface", "at least one [[surface]] is required")
    if not isinstance(surfaces, list) or not surfaces:
        raise SceneError(f"surface = {_fmt(surfaces)}: at least one [[surface]] table is "
                         f"required")
    if len(surfaces) > SURFACE_LIMIT:
        raise SceneError(f"surface: {len(surfaces)} [[surface]] tables: a scene has at most "
                         f"{SURFACE_LIMIT}, each drawn by a surface unit of its own")
    surfaces = tuple(_parse_surface(Fields(s, f"surface[{i}]")) for i, s in enumerate(surfaces))
    objects = top.raw("object", "") if top.has("object") else []
    if not isinstance(objects, list):
        raise SceneError(f"object = {_fmt(objects)}: must be [[object]] tables")
    if len(objects) > OBJECT_LIMIT:
        raise SceneError(f"object: {len(objects)} [[object]] tables: a scene has at most "
                         f"{OBJECT_LIMIT}, each drawn by an object unit of its own")
    objects = tuple(_parse_object(Fields(o, f"object[{i}]")) for i, o in enumerate(objects))
    shading = None
    if top.has("shading"):
        fields = Fields(top.raw("shading", ""), "shading")
        base = Path(source).parent if not source.startswith("<") else Path(".")
        try:
            shading = Shading.parse(fields, base)
        except ShadingError as e:
            raise SceneError(str(e)) from None
        fields.done(("texture", "builtin_runway", "texel_m", "haze_m", "sky_horizon",
                     "sky_zenith", "haze"))
    top.done(sections)

    scene = Scene(position, yaw, pitch, roll, offset, width, height, pixel_pitch, center,
                  timing, surfaces, source, objects, shading)
    check_scene(scene)
    return scene


def check_scene(scene):
    """The checks of a whole scene, beyond its fields': for a scene built from another (a
    flight path's frames)."""
    _check_view_vectors(scene)
    check_pitch(scene, Formats())
    _check_eye_off_the_surfaces(scene)
    _check_eye_outside_the_objects(scene)


def check_pitch(scene, formats):
    """Refuse a pixel pitch too fine for the view-vector format: its rounding, stepped across
    the screen, must stay below 1/16 of a pixel."""
    steps = max(scene.width_px, scene.height_px)
    finest = steps * formats.view.lsb * 4
    if scene.pixel_pitch_m < finest:
        raise SceneError(f"screen.pixel_pitch_m = {scene.pixel_pitch_m!r}: the view-vector format "
                         f"{formats.view} rounds it by up to {formats.view.lsb / 2:.3g} m, which "
                         f"across {steps} pixels must stay below 1/16 of a pixel; the pitch must "
                         f"be at least {finest:.3g} m")


def _parse_timing(fields, width, height):
    if fields.has("mode"):
        mode = fields.string("mode", tuple(MODES))
        fields.done(["mode"])
        params = MODES[mode]
        if (params["width"], params["height"]) != (width, height):
            raise SceneError(f"timing.mode = {mode!r}: its active area is "
                             f"{params['width']}x{params['height']}, but the screen is "
                             f"{width}x{height}; choose a mode of that size or give h_total, "
                             f"v_total and pixel_clock_mhz")
        return Timing(mode=mode, **params)
    h_total = fields.integer("h_total", f"must be an integer greater than screen.width_px = "
                                        f"{width} (at least one blanking pixel per line) and at "
                                        f"most {2 * SCREEN_LIMIT_PX}, or give timing.mode",
                             width + 1, 2 * SCREEN_LIMIT_PX)
    v_total = fields.integer("v_total", f"must be an integer greater than screen.height_px = "
                                        f"{height} (at least one blanking line) and at most "
                                        f"{2 * SCREEN_LIMIT_PX}, or give timing.mode",
                             height + 1, 2 * SCREEN_LIMIT_PX)
    clock = fields.number("pixel_clock_mhz", "must be a finite number of MHz")
    if clock > PIXEL_CLOCK_LIMIT_MHZ:
        raise SceneError(f"timing.pixel_clock_mhz = {clock!r}: must be at most "
                         f"{PIXEL_CLOCK_LIMIT_MHZ:g} MHz, a period of at least "
                         f"{1000.0 / PIXEL_CLOCK_LIMIT_MHZ:g} ns")
    if clock <= 0 or 1000.0 / clock > BUDGET_NS:
        period = f"{1000.0 / clock:.4g} ns" if clock > 0 else "no period"
        raise SceneError(f"timing.pixel_clock_mhz = {clock!r}: gives {period} per pixel; "
                         f"the budget is at most {BUDGET_NS:g} ns, so at least "
                         f"{1000.0 / BUDGET_NS:g} MHz")
    hsync = (fields.interval("hsync_px", f"must be [start, stop] columns with "
                                         f"{width} <= start < stop <= {h_total}", width, h_total)
             if fields.has("hsync_px") else (width, width + max(1, (h_total - width) // 2)))
    vsync = (fields.interval("vsync_lines", f"must be [start, stop] lines with "
                                            f"{height} <= start < stop <= {v_total}",
                             height, v_total)
             if fields.has("vsync_lines") else (height, height + 1))
    sync_high = []
    for name in ("hsync_positive", "vsync_positive"):
        value = fields.raw(name, "") if fields.has(name) else False
        if not isinstance(value, bool):
            raise SceneError(f"{fields.name(name)} = {_fmt(value)}: must be true (the pulse is "
                             f"high on the wire) or false (low, the default)")
        sync_high.append(value)
    fields.done(["h_total", "v_total", "pixel_clock_mhz", "hsync_px", "vsync_lines",
                 "hsync_positive", "vsync_positive"])
    return Timing(width, height, h_total, v_total, clock, hsync, vsync,
                  sync_high=tuple(sync_high))


def _parse_surface(fields):
    kind = fields.string("kind", ("horizontal", "plane", "sphere"))
    limit = f"must be a finite number of metres within ±{POSITION_LIMIT_M:g}"
    if kind == "horizontal":
        height = fields.number("height_m", limit, -POSITION_LIMIT_M, POSITION_LIMIT_M)
        fields.done(["kind", "height_m"])
        return Surface(kind, (0.0, 1.0, 0.0), height)
    if kind == "plane":
        normal = fields.vector("normal", "must be 3 finite numbers, not all zero")
        if not any(normal):
            raise SceneError(f"{fields.name('normal')} = {list(normal)!r}: must be 3 finite "
                             f"numbers, not all zero")
        d = fields.number("d_m", f"must be a finite number of metres, with |d_m|/|normal| "
                                 f"within ±{POSITION_LIMIT_M:g}")
        fields.done(["kind", "normal", "d_m"])
        unit, offset = unit_plane(normal, d)
        if abs(offset) > POSITION_LIMIT_M:
            raise SceneError(f"{fields.name('d_m')} = {_fmt(fields.table['d_m'])}: the plane "
                             f"n·r = d_m is {abs(offset):.6g} m from the origin; it must be "
                             f"within {POSITION_LIMIT_M:g} m")
        return Surface(kind, tuple(float(x) for x in unit), offset)
    low, high = RADIUS_LIMITS_M
    radius = fields.number("radius_m", f"must be a finite number of metres in "
                                       f"[{low:g}, {high:g}]", low, high)
    fields.done(["kind", "radius_m"])
    return Surface(kind, radius_m=radius)


def _parse_object(fields):
    kind = fields.string("kind", ("box", "solid", "facet"))
    try:
        if kind == "box":
            center = fields.vector("center_m", _POSITION, POSITION_LIMIT_M)
            size = fields.vector("size_m", f"must be 3 extents in metres, each at most "
                                           f"{POSITION_LIMIT_M:g}", POSITION_LIMIT_M)
            yaw = fields.number("yaw_deg", "must be a finite number of degrees in [-360, 360]",
                                -360, 360) if fields.has("yaw_deg") else 0.0
            fields.done(["kind", "center_m", "size_m", "yaw_deg"])
            result = box(center, size, yaw)
        elif kind == "solid":
            allowed = (f"must be a list of planes [n_x, n_y, n_z, d_m], each the half-space "
                       f"n·r <= d_m, finite numbers with |d_m|/|n| within "
                       f"±{POSITION_LIMIT_M:g}")
            planes = fields.raw("planes", allowed)
            if not isinstance(planes, list) or any(
                    not isinstance(p, list) or len(p) != 4
                    or any(isinstance(x, bool) or not isinstance(x, (int, float))
                           or not math.isfinite(x) for x in p) for p in planes) \
                    or len(planes) > 2 * SLAB_LIMIT:
                raise SceneError(f"{fields.name('planes')} = {_fmt(planes)}: {allowed}, at most "
                                 f"{2 * SLAB_LIMIT}")
            fields.done(["kind", "planes"])
            result = solid([(p[:3], p[3]) for p in planes])
        else:
            allowed = (f"must be a list of 3 to {FACET_VERTEX_LIMIT} vertices, each 3 finite "
                       f"numbers in metres within ±{POSITION_LIMIT_M:g}")
            vertices = fields.raw("vertices_m", allowed)
            if not isinstance(vertices, list) or any(
                    not isinstance(v, list) or len(v) != 3
                    or any(isinstance(x, bool) or not isinstance(x, (int, float))
                           or not math.isfinite(x) or abs(x) > POSITION_LIMIT_M for x in v)
                    for v in vertices):
                raise SceneError(f"{fields.name('vertices_m')} = {_fmt(vertices)}: {allowed}")
            fields.done(["kind", "vertices_m"])
            result = facet(vertices)
    except ObjectError as e:
        key, *index = e.field.replace("]", "").split("[")
        value = fields.table.get(key)
        for i in index:
            value = value[int(i)]
        raise SceneError(f"{fields.name(e.field)} = {_fmt(value)}: {e}") from None
    far = max(float(np.max(np.abs(c))) for c in result.vertices)
    if far > POSITION_LIMIT_M:
        field = {"box": "center_m", "solid": "planes", "facet": "vertices_m"}[kind]
        raise SceneError(f"{fields.name(field)} = {_fmt(fields.table[field])}: a corner of the "
                         f"{kind} is {far:.6g} m from the origin along an axis; every corner "
                         f"must lie within ±{POSITION_LIMIT_M:g} m")
    return result


def _check_view_vectors(scene):
    u3, v0, w0, p = scene.view_constants()
    corners = [(u3, v, w) for v in (v0, v0 - (scene.height_px - 1) * p)
               for w in (w0, w0 + (scene.width_px - 1) * p)]
    longest = max(math.sqrt(sum(x * x for x in c)) for c in corners)
    if longest >= VIEW_NORM_LIMIT_M:
        raise SceneError(f"screen.pixel_pitch_m = {p!r}: with this screen and eye the longest "
                         f"view vector is {longest:.4g} m; it must be shorter than "
                         f"{VIEW_NORM_LIMIT_M:g} m for the view-vector format")


#: The eye must be at least this high above a sphere, in metres.
MIN_ALTITUDE_M = 0.5
#: The eye must be at least this far from a plane, in metres: on it, every ray meets the plane
#: at the eye, and F = n·r_h - d rounds to 0, which no divider answers. A plane nearer than
#: that, but not so near, is drawn out of range where lambda is below lambda_min.
PLANE_CLEARANCE_M = 1e-3


def _check_eye_off_the_surfaces(scene):
    eye = scene.eye_position()
    for i, surface in enumerate(scene.surfaces):
        if surface.is_plane:
            distance = abs(float(np.dot(surface.normal, eye)) - surface.d_m)
            if distance < PLANE_CLEARANCE_M:
                field = "height_m" if surface.kind == "horizontal" else "d_m"
                raise SceneError(f"surface[{i}].{field} = {surface.d_m!r}: the eye, at "
                                 f"{[round(float(c), 3) for c in eye]!r} m, is "
                                 f"{distance:.4g} m from this plane; it must be at least "
                                 f"{PLANE_CLEARANCE_M:g} m from it")
            continue
        altitude = surface.sphere_geometry(eye).altitude
        if altitude < MIN_ALTITUDE_M:
            raise SceneError(f"surface[{i}].radius_m = {surface.radius_m!r}: the eye, at "
                             f"{[round(float(c), 3) for c in eye]!r} m, is {altitude:.4g} m "
                             f"above this sphere (centre (0, -R, 0)); it must be at least "
                             f"{MIN_ALTITUDE_M:g} m above it, not inside or on it")


def _check_eye_outside_the_objects(scene):
    eye = scene.eye_position()
    for i, obj in enumerate(scene.objects):
        distance = float(obj.outside(eye))
        if distance < PLANE_CLEARANCE_M:
            raise SceneError(f"object[{i}]: the eye, at {[round(float(c), 3) for c in eye]!r} m, "
                             f"is {'inside' if distance < 0 else 'on'} this {obj.kind} "
                             f"({abs(distance):.4g} m {'inside' if distance < 0 else 'outside'} "
                             f"its nearest face); it must be at least {PLANE_CLEARANCE_M:g} m "
                             f"outside it")


def load_scene(path):
    """Read and check a scene file; None gives the built-in default scene."""
    if path is None:
        return default_scene()
    try:
        with open(path, "rb") as f:
            data = f.read(SCENE_FILE_LIMIT_BYTES + 1)
        if len(data) > SCENE_FILE_LIMIT_BYTES:
            raise SceneError(f"{path}: larger than {SCENE_FILE_LIMIT_BYTES} bytes: a scene "
                             f"file is a few kilobytes of TOML")
        document = tomllib.loads(data.decode())
    except OSError as e:
        raise SceneError(f"{path}: cannot read the scene file: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SceneError(f"{path}: not UTF-8 text (byte {e.object[e.start]:#04x} at offset "
                         f"{e.start}); a scene file is TOML, which is UTF-8") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: not valid TOML: {e}") from None
    if not document:
        raise SceneError(f"{path}: an empty scene, no fields: a scene has aircraft, eye, "
                         f"screen, surface and timing")
    try:
        return parse_scene(document, str(path))
    except SceneError as e:
        raise SceneError(f"{path}: {e}") from None


@functools.cache
def _default_shading():
    return Shading.default()


def default_scene():
    return parse_scene(tomllib.loads(DEFAULT_SCENE_TOML), "<default>")


def resized(document, width, height, mode=None, h_blank=16, v_blank=4):
    """A copy of the scene ``document`` (a dict, as from TOML) on a ``width`` x ``height``
    screen with the same field of view, its pixel pitch scaled by the old width over the new;
    with the named timing ``mode``, or else ``h_blank`` columns and ``v_blank`` lines of
    blanking at 25 MHz."""
    document = copy.deepcopy(document)
    screen = document["screen"]
    screen["pixel_pitch_m"] *= screen["width_px"] / width
    screen.update(width_px=width, height_px=height)
    document["timing"] = dict(mode=mode) if mode else dict(
        h_total=width + h_blank, v_total=height + v_blank, pixel_clock_mhz=25.0)
    return document

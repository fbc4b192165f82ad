"""Flight paths: the aircraft's position and attitude over time, from a CSV or TOML file.

A CSV file has a header row naming the columns ``t_s, x_m, y_m, z_m, yaw_deg, pitch_deg,
roll_deg`` (in any order; ``#`` starts a comment line), then one row per point. A TOML file has
one ``[[point]]`` table per point with ``t_s``, ``position_m = [x, y, z]``, ``yaw_deg``,
``pitch_deg`` and ``roll_deg``. Times are in seconds and strictly increasing, at least two
points; between points the position and the angles are interpolated linearly, each angle the
short way round. Every value is checked as a scene's is, with one line naming the point, the
field, the value and what is allowed.
"""

import csv
import io
import math
import tomllib
from dataclasses import dataclass, replace

import numpy as np

from .formats import POSITION_LIMIT_M
from .scene import SceneError, check_scene


__all__ = ["PATH_FIELDS", "PATH_POINT_LIMIT", "Pose", "FlightPath", "load_path"]


#: The columns of a CSV path.
PATH_FIELDS = ("t_s", "x_m", "y_m", "z_m", "yaw_deg", "pitch_deg", "roll_deg")
#: The most points a path holds: a path is a few hundred waypoints, and the limit keeps a wrong
#: file (a log of millions of samples) from being read whole.
PATH_POINT_LIMIT = 100000
_ANGLES = {"yaw_deg": 360.0, "pitch_deg": 90.0, "roll_deg": 180.0}


@dataclass(frozen=True)
class Pose:
    """The aircraft at one time: position (m), yaw, pitch and roll (degrees), as a scene's."""
    t_s: float
    position_m: tuple
    yaw_deg: float
    pitch_deg: float
    roll_deg: float


@dataclass(frozen=True)
class FlightPath:
    """Poses at strictly increasing times."""
    poses: tuple
    source: str = "<path>"

    @property
    def duration_s(self):
        return self.poses[-1].t_s - self.poses[0].t_s

    def at(self, t_s):
        """The pose at ``t_s``, interpolated; held at the ends."""
        times = [p.t_s for p in self.poses]
        i = int(np.clip(np.searchsorted(times, t_s, side="right") - 1, 0, len(times) - 2))
        a, b = self.poses[i], self.poses[i + 1]
        u = min(1.0, max(0.0, (t_s - a.t_s) / (b.t_s - a.t_s)))

        def angle(x, y):
            turn = (y - x + 180.0) % 360.0 - 180.0
            return (x + u * turn + 180.0) % 360.0 - 180.0
        position = tuple(float(p + u * (q - p)) for p, q in zip(a.position_m, b.position_m))
        pitch = a.pitch_deg + u * (b.pitch_deg - a.pitch_deg)
        return Pose(t_s, position, angle(a.yaw_deg, b.yaw_deg), pitch,
                    angle(a.roll_deg, b.roll_deg))

    def scenes(self, scene, frames):
        """``frames`` scenes, ``scene`` flown along the path at evenly spaced times from its
        start to its end."""
        start = self.poses[0].t_s
        out = []
        for i in range(frames):
            pose = self.at(start + self.duration_s * i / max(1, frames - 1))
            frame = replace(scene, position_m=pose.position_m, yaw_deg=pose.yaw_deg,
                            pitch_deg=pose.pitch_deg, roll_deg=pose.roll_deg,
                            source=f"{self.source} at {pose.t_s:g} s")
            try:
                check_scene(frame)
            except SceneError as e:
                raise SceneError(f"{frame.source}: {e}") from None
            out.append(frame)
        return out


def _number(raw, where, field, low=None, high=None, allowed="must be a finite number"):
    value = raw
    if isinstance(raw, str):
        try:
            value = float(raw)
        except ValueError:
            value = None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or (low is not None and value < low) or \
            (high is not None and value > high):
        raise SceneError(f"{where}: {field} = {raw!r}: {allowed}")
    return float(value)


def _pose(row, where):
    t = _number(row["t_s"], where, "t_s", allowed="must be a finite number of seconds")
    position = tuple(_number(row[name], where, name, -POSITION_LIMIT_M, POSITION_LIMIT_M,
                             f"must be a finite number of metres within "
                             f"±{POSITION_LIMIT_M:g}") for name in ("x_m", "y_m", "z_m"))
    angles = [_number(row[name], where, name, -limit, limit,
                      f"must be a finite number of degrees in [-{limit:g}, {limit:g}]")
              for name, limit in _ANGLES.items()]
    return Pose(t, position, *angles)


def _rows_csv(text, source):
    lines = [line for line in text.splitlines() if line.strip() and
             not line.lstrip().startswith("#")]
    reader = csv.DictReader(io.StringIO("\n".join(lines)), skipinitialspace=True)
    header = [name.strip() for name in reader.fieldnames or ()]
    missing = [name for name in PATH_FIELDS if name not in header]
    unknown = [name for name in header if name not in PATH_FIELDS]
    if missing or unknown:
        raise SceneError(f"{source}: the header {', '.join(header) or '(none)'} "
                         f"{'lacks ' + ', '.join(missing) if missing else 'has ' + unknown[0]}"
                         f"; a CSV path has the columns {', '.join(PATH_FIELDS)}")
    rows = []
    for n, row in enumerate(reader, 2):
        if None in row or any(v is None for v in row.values()):
            count = sum(v is not None for k, v in row.items() if k is not None) + \
                len(row.get(None, ()))
            raise SceneError(f"{source}: row {n}: {count} values for {len(PATH_FIELDS)} "
                             f"columns")
        rows.append(({k.strip(): v for k, v in row.items()}, f"{source}: row {n}"))
    return rows


def _rows_toml(text, source):
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{source}: not valid TOML: {e}") from None
    points = document.get("point")
    if set(document) != {"point"} or not isinstance(points, list):
        raise SceneError(f"{source}: a TOML path is [[point]] tables only, each with t_s, "
                         f"position_m, yaw_deg, pitch_deg and roll_deg")
    rows = []
    known = ("t_s", "position_m", "yaw_deg", "pitch_deg", "roll_deg")
    for i, point in enumerate(points):
        where = f"{source}: point[{i}]"
        if not isinstance(point, dict):
            raise SceneError(f"{where}: must be a table")
        for name in known:
            if name not in point:
                raise SceneError(f"{where}: {name} is missing; a point has "
                                 f"{', '.join(known)}")
        unknown = sorted(set(point) - set(known))
        if unknown:
            raise SceneError(f"{where}: {unknown[0]} = {point[unknown[0]]!r}: unknown field; a "
                             f"point has {', '.join(known)}")
        position = point["position_m"]
        if not isinstance(position, list) or len(position) != 3:
            raise SceneError(f"{where}: position_m = {position!r}: must be 3 numbers, x, y and "
                             f"z in metres")
        row = {"t_s": point["t_s"], "yaw_deg": point["yaw_deg"],
               "pitch_deg": point["pitch_deg"], "roll_deg": point["roll_deg"],
               **dict(zip(("x_m", "y_m", "z_m"), position))}
        rows.append((row, where))
    return rows


def load_path(path):
    """Read and check a flight path (.csv or .toml)."""
    source = str(path)
    suffix = source.rsplit(".", 1)[-1].lower() if "." in source else ""
    if suffix not in ("csv", "toml"):
        raise SceneError(f"{source}: a flight path is a .csv or .toml file")
    try:
        with open(path, "rb") as f:
            data = f.read(64 * PATH_POINT_LIMIT + 1)
        text = data.decode()
    except OSError as e:
        raise SceneError(f"{source}: cannot read the flight path: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SceneError(f"{source}: not UTF-8 text (offset {e.start})") from None
    if len(data) > 64 * PATH_POINT_LIMIT:
        raise SceneError(f"{source}: larger than {64 * PATH_POINT_LIMIT} bytes; a path holds "
                         f"at most {PATH_POINT_LIMIT} points")
    rows = _rows_csv(text, source) if suffix == "csv" else _rows_toml(text, source)
    poses = [_pose(row, where) for row, where in rows]
    if len(poses) < 2:
        raise SceneError(f"{source}: {len(poses)} points; a path needs at least 2")
    if len(poses) > PATH_POINT_LIMIT:
        raise SceneError(f"{source}: {len(poses)} points; a path holds at most "
                         f"{PATH_POINT_LIMIT}")
    for (_, where), a, b in zip(rows[1:], poses, poses[1:]):
        if b.t_s <= a.t_s:
            raise SceneError(f"{where}: t_s = {b.t_s:g}: times must increase, and the point "
                             f"before is at {a.t_s:g} s")
    return FlightPath(tuple(poses), source)

"""A kinematic flight model, for flying a scene from the keyboard.

Each step takes the controls held during it: pitch, roll, yaw and throttle, each -1, 0 or +1.
- The attitude moves at the control's rate (``Limits``), within the pitch and roll limits.
- The bank turns the heading as a coordinated turn does: yaw rate = -g·tan(roll) / speed, in
  the scene's convention, where a positive roll lowers the right wing (+z, the screen's
  columns) and a positive yaw turns the nose to the left. The rudder adds its own rate.
- The throttle changes the speed, within its limits.
- The aircraft flies along its nose: speed·dt a step, climbing where the nose is up.

The scene's surfaces are a floor and its objects walls, for the eye, which the scene checks
(``golden.scene.check_scene``):
- The eye keeps to the side of each surface it starts on, at least ``clearance_m`` from it.
  A step that would bring it closer slides along the surface instead: the part of the motion
  towards it is dropped, and a nose below a horizontal floor rises to level at the pitch
  rate, whatever the controls.
- A step whose path would pass within ``clearance_m`` of an object is not flown: the aircraft
  stops there, its speed 0, as at a wall, until the controls turn it away.
- The position stays within ``golden.scene.POSITION_LIMIT_M``.
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from .scene import POSITION_LIMIT_M, SceneError, attitude_matrix, check_scene


__all__ = ["Limits", "LIMITS", "Controls", "KEYS", "Flight", "controls_for", "fly",
           "fly_keys", "wrap_deg"]

#: The acceleration of gravity, m/s^2, for the coordinated turn.
G_MPS2 = 9.80665


@dataclass(frozen=True)
class Limits:
    """The flight model's rates (degrees or m/s per second) and limits."""
    pitch_rate_dps: float = 20.0
    roll_rate_dps: float = 45.0
    yaw_rate_dps: float = 15.0
    pitch_limit_deg: float = 30.0
    roll_limit_deg: float = 60.0
    acceleration_mps2: float = 10.0
    speed_range_mps: tuple = (0.0, 150.0)
    #: The speed at and below which the bank turns the heading as at this speed.
    turn_speed_mps: float = 20.0
    clearance_m: float = 2.0


LIMITS = Limits()


@dataclass(frozen=True)
class Controls:
    """The controls held during a step, each -1, 0 or +1: ``pitch`` +1 raises the nose,
    ``roll`` +1 lowers the right wing, ``yaw`` +1 turns the nose left, ``throttle`` +1
    speeds up."""
    pitch: int = 0
    roll: int = 0
    yaw: int = 0
    throttle: int = 0


#: The keys and what each holds: (control, direction).
KEYS = {"w": ("pitch", -1), "s": ("pitch", +1), "a": ("roll", -1), "d": ("roll", +1),
        "q": ("yaw", +1), "e": ("yaw", -1), "r": ("throttle", +1), "f": ("throttle", -1)}


def controls_for(keys):
    """The :class:`Controls` of the keys held (an iterable of characters, case ignored; keys
    not in :data:`KEYS` are ignored, and two opposite keys cancel)."""
    held = {"pitch": 0, "roll": 0, "yaw": 0, "throttle": 0}
    for key in {k.lower() for k in keys}:
        if key in KEYS:
            control, direction = KEYS[key]
            held[control] += direction
    return Controls(**held)


@dataclass(frozen=True)
class Flight:
    """The aircraft: its pose is ``scene``'s, and its speed ``speed_mps``."""
    scene: object
    speed_mps: float = 50.0


def fly(flight, controls, dt_s, limits=LIMITS):
    """The :class:`Flight` ``dt_s`` seconds after ``flight`` with ``controls`` held."""
    scene = flight.scene
    pitch = _clamp(scene.pitch_deg + controls.pitch * limits.pitch_rate_dps * dt_s,
                   limits.pitch_limit_deg)
    roll = _clamp(scene.roll_deg + controls.roll * limits.roll_rate_dps * dt_s,
                  limits.roll_limit_deg)
    low, high = limits.speed_range_mps
    speed = min(high, max(low, flight.speed_mps +
                          controls.throttle * limits.acceleration_mps2 * dt_s))
    turn = -math.degrees(G_MPS2 * math.tan(math.radians(roll)) /
                         max(speed, limits.turn_speed_mps))
    yaw = wrap_deg(scene.yaw_deg + (turn + controls.yaw * limits.yaw_rate_dps) * dt_s)
    nose = attitude_matrix(yaw, pitch, 0.0) @ np.array([1.0, 0.0, 0.0])
    step = speed * dt_s * nose
    eye = _posed(scene, scene.position_m, yaw, pitch, roll).eye_position()
    for surface in scene.surfaces:
        normal, distance = _away(surface, eye)
        towards = float(step @ normal)
        if towards < 0 and distance + towards < limits.clearance_m:
            step = step - towards * normal
            if surface.kind == "horizontal" and pitch < 0:
                pitch = min(0.0, scene.pitch_deg + limits.pitch_rate_dps * dt_s)
    position = np.clip(np.asarray(scene.position_m) + step, -POSITION_LIMIT_M, POSITION_LIMIT_M)
    moved = _posed(scene, tuple(float(c) for c in position), yaw, pitch, roll)
    if _clear(scene.eye_position(), moved, limits.clearance_m):
        return Flight(moved, speed)
    # Stopped: turned where it stands, if that is clear.
    turned = _posed(scene, scene.position_m, yaw, pitch, roll)
    return Flight(turned if _clear(scene.eye_position(), turned, 0.0) else scene, 0.0)


def fly_keys(flight, held, dt_s, limits=LIMITS):
    """The scenes of a flight from ``flight``, one a step of ``dt_s``: step k holds the keys
    ``held[k]`` (:func:`controls_for`); the first scene is ``flight``'s."""
    scenes = [flight.scene]
    for keys in held:
        flight = fly(flight, controls_for(keys), dt_s, limits)
        scenes.append(flight.scene)
    return scenes


def _posed(scene, position, yaw, pitch, roll):
    return replace(scene, position_m=position, yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll)


def _away(surface, eye):
    """The unit normal of ``surface`` at ``eye`` pointing to the eye's side, and the eye's
    distance from it."""
    if surface.is_plane:
        normal = np.asarray(surface.normal, dtype=np.float64)
        signed = float(normal @ eye) - surface.d_m
        return (normal if signed >= 0 else -normal), abs(signed)
    radial = eye - surface.center
    length = float(np.linalg.norm(radial))
    return radial / length, length - surface.radius_m


def _clear(start, scene, clearance):
    """Whether the eye's path from ``start`` to ``scene``'s eye keeps ``clearance`` from every
    object (each convex: the segment clipped by its faces, each moved out by ``clearance``),
    and the scene's checks accept ``scene``."""
    end = scene.eye_position()
    direction = end - start
    for obj in scene.objects:
        low, high = 0.0, 1.0
        for _, normal, d in obj.faces():
            # The part of the path with normal·(start + t·direction) <= d + clearance.
            a, b = float(normal @ direction), d + clearance - float(normal @ start)
            if a > 0:
                high = min(high, b / a)
            elif a < 0:
                low = max(low, b / a)
            elif b < 0:
                high = -1.0
        if low <= high:
            return False
    try:
        check_scene(scene)
    except SceneError:
        return False
    return True


def _clamp(angle, limit):
    return min(limit, max(-limit, angle))


def wrap_deg(angle_deg):
    """The same angle in [-180, 180)."""
    return (angle_deg + 180.0) % 360.0 - 180.0

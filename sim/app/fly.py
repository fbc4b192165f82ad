"""``cpproc fly``: a fly-through, every frame drawn by the hardware model and checked."""

import math

from PIL import Image

from golden.flight import wrap_deg
from golden.scene import POSITION_LIMIT_M, Scene, SceneError, attitude_matrix

from .progress import Progress
from .render import render


__all__ = ["ANIMATION_FPS", "flight_path", "write_animation"]

#: The frame rate of the animations, and of a flight recorded from the keyboard.
ANIMATION_FPS = 15


def flight_path(scene, frames, step_m=40.0, climb_m=150.0, bank_deg=30.0, turn_deg=45.0):
    """``frames`` scenes along a path from ``scene``: flying forward ``step_m`` per frame,
    climbing ``climb_m`` in all, rolling into a ``bank_deg`` bank and out again while the heading
    turns by ``turn_deg``."""
    scenes = []
    x, y, z = scene.position_m
    for i in range(frames):
        t = i / max(1, frames - 1)
        yaw = scene.yaw_deg + turn_deg * t
        roll = scene.roll_deg + bank_deg * math.sin(math.pi * t)
        if i:
            # Forward along the nose's direction in the ground plane.
            nose = attitude_matrix(yaw, 0.0, 0.0) @ (1.0, 0.0, 0.0)
            x += step_m * nose[0]
            z += step_m * nose[2]
        position = (x, y + climb_m * t, z)
        if max(abs(c) for c in position) > POSITION_LIMIT_M:
            raise SceneError(f"fly: frame {i} would put the aircraft at {position!r}, beyond "
                             f"±{POSITION_LIMIT_M:g} m; use fewer frames")
        scenes.append(Scene(position, wrap_deg(yaw), scene.pitch_deg, wrap_deg(roll),
                            scene.eye_offset_m, scene.width_px, scene.height_px,
                            scene.pixel_pitch_m, scene.screen_center_m, scene.timing,
                            scene.surfaces, f"{scene.source} frame {i}", scene.objects,
                            scene.shading))
    return scenes


def write_animation(result, scenes, path, fps=ANIMATION_FPS):
    """An animated GIF of a run's frames: the hardware's own colours where it has a colour
    stage, else drawn by the host from the decoded frames."""
    if result.images:
        images = [Image.fromarray(image, "RGB") for image in result.images]
    else:
        progress = Progress("rendering")
        images = []
        for frame, scene in zip(result.frames, scenes):
            images.append(Image.fromarray(render(frame, scene), "RGB"))
            progress(len(images), len(result.frames))
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps),
                   loop=0)

"""Pictures of a traced frame: the ground as a checkerboard addressed by (X, Z), objects in a
colour of their kind lit by a sun from the face they name (a runway checkered by its own (X,
Z), finer), everything hazed with distance, the sky a colour of its own, pixels out of range in
the haze colour; and the map of where two frames disagree."""

import numpy as np
from PIL import Image


__all__ = ["render", "render_diff", "save_png"]

SKY = np.array([110, 160, 220], dtype=np.float64)
HAZE = np.array([190, 205, 220], dtype=np.float64)
#: Light and dark squares per surface index; further surfaces reuse the last pair.
GROUND = [(np.array([120, 170, 80]), np.array([60, 110, 40])),
          (np.array([200, 170, 120]), np.array([140, 110, 70])),
          (np.array([170, 170, 170]), np.array([100, 100, 100]))]
#: Objects by kind, the light and dark of a checker (a facet's) or one colour.
OBJECTS = {"facet": (np.array([95, 95, 100]), np.array([75, 75, 80])),
           "box": (np.array([205, 130, 95]),) * 2,
           "solid": (np.array([105, 135, 75]),) * 2}
CHECKER_M = 50.0
FACET_CHECKER_M = 10.0
HAZE_M = 20000.0
#: Towards the sun, for the objects' faces: a lit side and a shaded side.
SUN = np.array([-0.6, 0.7, 0.35]) / np.linalg.norm([-0.6, 0.7, 0.35])


def _checker(x, z, size):
    return ((np.floor(x / size) + np.floor(z / size)) % 2).astype(bool)


def render(frame, scene):
    """RGB image (height, width, 3) uint8 of ``frame``, traced from ``scene``."""
    image = np.broadcast_to(SKY, frame.shape + (3,)).copy()
    colour = np.zeros(frame.shape + (3,))
    for k in range(len(scene.surfaces)):
        on = frame.hit & (frame.surface == k)
        light, dark = GROUND[min(k, len(GROUND) - 1)]
        colour[on] = np.where(_checker(frame.x[on], frame.z[on], CHECKER_M)[:, None], dark,
                              light)
    for j, obj in enumerate(scene.objects):
        light, dark = OBJECTS[obj.kind]
        for index, normal, _ in obj.faces():
            on = frame.hit & (frame.surface == len(scene.surfaces) + j) & (frame.face == index)
            shade = 0.55 + 0.45 * max(0.0, float(normal @ SUN))
            colour[on] = shade * np.where(
                _checker(frame.x[on], frame.z[on], FACET_CHECKER_M)[:, None], dark, light)
    hit = frame.hit
    colour = colour[hit]
    distance = np.linalg.norm(frame.point()[hit] - scene.eye_position(), axis=-1)
    fog = (1.0 - np.exp(-distance / HAZE_M))[:, None]
    image[hit] = colour * (1 - fog) + HAZE * fog
    image[frame.oor] = HAZE
    return image.astype(np.uint8)


def render_diff(mismatch):
    """White where ``mismatch`` (bool, height x width) is set, black elsewhere."""
    return np.where(mismatch[..., None], 255, 0).astype(np.uint8).repeat(3, axis=-1)


def save_png(image, path):
    """``image`` (height x width x 3 uint8) as a PNG at zlib's fastest level: a 640x480 frame
    encodes in 14 ms and 198 kB where the default level took 53 ms for 152 kB."""
    Image.fromarray(image, "RGB").save(path, compress_level=1)

"""Pictures of a traced frame: the ground as a checkerboard addressed by (X, Z), shaded by
distance, the sky a colour of its own, pixels out of range in the haze colour; and the map of where two frames disagree."""

import numpy as np
from PIL import Image


__all__ = ["render", "render_diff", "save_png"]

SKY = np.array([110, 160, 220], dtype=np.float64)
HAZE = np.array([190, 205, 220], dtype=np.float64)
#: Light and dark squares per surface index; further surfaces reuse the last pair.
GROUND = [(np.array([120, 170, 80]), np.array([60, 110, 40])),
          (np.array([200, 170, 120]), np.array([140, 110, 70])),
          (np.array([170, 170, 170]), np.array([100, 100, 100]))]
CHECKER_M = 50.0
HAZE_M = 20000.0


def render(frame, eye):
    """RGB image (height, width, 3) uint8 of ``frame``; ``eye`` is r_h, for the distance."""
    image = np.broadcast_to(SKY, frame.shape + (3,)).copy()
    hit = frame.hit
    x, z = frame.x[hit], frame.z[hit]
    dark = ((np.floor(x / CHECKER_M) + np.floor(z / CHECKER_M)) % 2).astype(bool)
    index = np.minimum(frame.surface[hit], len(GROUND) - 1)
    light_colours = np.stack([GROUND[i][0] for i in range(len(GROUND))])
    dark_colours = np.stack([GROUND[i][1] for i in range(len(GROUND))])
    colour = np.where(dark[:, None], dark_colours[index], light_colours[index])
    distance = np.linalg.norm(frame.point()[hit] - np.asarray(eye), axis=-1)
    fog = (1.0 - np.exp(-distance / HAZE_M))[:, None]
    image[hit] = colour * (1 - fog) + HAZE * fog
    image[frame.oor] = HAZE
    return image.astype(np.uint8)


def render_diff(mismatch):
    """White where ``mismatch`` (bool, height x width) is set, black elsewhere."""
    return np.where(mismatch[..., None], 255, 0).astype(np.uint8).repeat(3, axis=-1)


def save_png(image, path):
    Image.fromarray(image, "RGB").save(path)

"""The built-in look of a scene: the default texture's artwork and the objects' paint.

None of it is hardware: the texture is an image like any PNG a scene names (``golden.shading``
holds it as the hardware does), and an object's faces are coloured in float here, rounded into
their registers by ``golden.colour_registers`` and used as they are by the float picture,
``golden.render``.
"""

import numpy as np


__all__ = ["default_texture_image", "OBJECT_COLOURS", "SUN", "face_colours"]


#: Objects by kind, and towards the sun: a face's colour is its kind's, lit by its normal.
OBJECT_COLOURS = {"facet": (95, 95, 100), "box": (205, 130, 95), "solid": (105, 135, 75)}
SUN = np.array([-0.6, 0.7, 0.35]) / np.linalg.norm([-0.6, 0.7, 0.35])


def default_texture_image(size=256, runway=True):
    """The built-in texture: fields in stripes of crops between roads, and with ``runway`` a
    runway along X through the origin with its centreline, edge lines and threshold bars (texel
    (0, 0) is the origin's; with 4 m texels, 44 m wide and 800 m long, repeated every 1024 m as
    the texture tiles)."""
    i = np.arange(size)
    col, row = np.meshgrid(i, i)
    # Fields: a 4 x 4 grid of blocks, each with its own crop and furrow direction.
    block = size // 4
    field = (row // block) * 4 + (col // block)
    crops = np.array([[96, 140, 60], [150, 140, 80], [70, 110, 50], [130, 160, 70],
                      [160, 120, 80], [90, 130, 70], [120, 150, 60], [110, 100, 60]])
    rgb = crops[(field * 5) % len(crops)].astype(np.int64)
    furrows = np.where(field % 2 == 0, col, row)
    furrow = (furrows // max(1, size // 128)) % 2
    rgb = rgb - 25 * furrow[..., None]
    # Roads on the blocks' edges, 2 texels wide.
    road = ((row % block) < 2) | ((col % block) < 2)
    rgb[road] = (120, 118, 112)
    if not runway:
        return np.clip(rgb, 0, 255).astype(np.uint8)
    # The runway: 11 texels wide centred on row 0 (wrapping), columns -100..99.
    half_w, half_l = size * 11 // 512, size * 100 // 256
    across = (row + size // 2) % size - size // 2
    along = (col + size // 2) % size - size // 2
    runway = (np.abs(across) <= half_w) & (along >= -half_l) & (along < half_l)
    rgb[runway] = (70, 70, 74)
    white = (255, 255, 250)
    rgb[runway & (np.abs(across) == half_w)] = white
    rgb[runway & (across == 0) & ((along // 6) % 2 == 0) & (np.abs(along) < half_l - 12)] = white
    bars = runway & (np.abs(across) < half_w - 1) & (across % 2 == 0) & \
        ((along < -half_l + 6) | (along >= half_l - 6))
    rgb[bars] = white
    return np.clip(rgb, 0, 255).astype(np.uint8)


def face_colours(obj):
    """(index, (r, g, b)) of each face of a ``golden.objects.Solid``: its kind's colour lit
    by the sun, in float."""
    base = np.asarray(OBJECT_COLOURS[obj.kind], dtype=np.float64)
    return [(index, base * (0.55 + 0.45 * max(0.0, float(normal @ SUN))))
            for index, normal, _ in obj.faces()]

"""The scene's ``[shading]`` table (``docs/scene.md``): its values, and their reading from the
scene's TOML and a texture's PNG, every value checked."""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .artwork import default_texture_image
from .shading import TEXEL_EXPONENTS, ShadingError, Texture


__all__ = ["Shading"]


def _colour(value, field):
    if not isinstance(value, list) or len(value) != 3 or any(
            isinstance(c, bool) or not isinstance(c, int) or not 0 <= c <= 255 for c in value):
        raise ShadingError(f"{field} = {value!r}: must be 3 integers, red, green and blue, each "
                           f"0 to 255")
    return tuple(value)


@dataclass(frozen=True)
class Shading:
    """How the scene is coloured: the ``[shading]`` table (``docs/scene.md``)."""
    texture: Texture
    haze_m: float = 12000.0
    sky_horizon: tuple = (175, 200, 230)
    sky_zenith: tuple = (60, 100, 180)
    haze: tuple = (195, 205, 215)

    @classmethod
    def default(cls):
        return cls(Texture(default_texture_image(), 2))

    @classmethod
    def parse(cls, fields, base):
        """From a scene's ``[shading]`` table (``golden.scene.Fields``); ``base`` the directory
        that a relative texture path is taken from."""
        texel = fields.number("texel_m", f"must be a power of two from "
                                         f"{2.0 ** TEXEL_EXPONENTS[0]:g} to "
                                         f"{2.0 ** TEXEL_EXPONENTS[-1]:g} metres",
                              2.0 ** TEXEL_EXPONENTS[0], 2.0 ** TEXEL_EXPONENTS[-1]) \
            if fields.has("texel_m") else 4.0
        exp = math.frexp(texel)[1] - 1
        if texel != 2.0 ** exp:
            raise ShadingError(f"{fields.name('texel_m')} = {texel!r}: must be a power of two "
                               f"from {2.0 ** TEXEL_EXPONENTS[0]:g} to "
                               f"{2.0 ** TEXEL_EXPONENTS[-1]:g} metres (the hardware shifts "
                               f"X and Z by it)")
        if fields.has("builtin_runway"):
            runway = fields.raw("builtin_runway", "")
            if not isinstance(runway, bool):
                raise ShadingError(f"{fields.name('builtin_runway')} = {runway!r}: must be true "
                                   f"(the built-in texture's runway, the default) or false "
                                   f"(its fields and roads alone)")
            if fields.has("texture"):
                raise ShadingError(f"{fields.name('builtin_runway')} = "
                                   f"{'true' if runway else 'false'}: only for the built-in "
                                   f"texture, not with texture = {fields.raw('texture', '')!r}")
        else:
            runway = True
        if fields.has("texture"):
            path = fields.raw("texture", "must be the path of a PNG image")
            if not isinstance(path, str) or not path:
                raise ShadingError(f"{fields.name('texture')} = {path!r}: must be the path of a "
                                   f"PNG image")
            texture = Texture(_read_png(Path(base) / path, fields.name("texture")), exp,
                              str(path))
        else:
            texture = Texture(default_texture_image(runway=runway), exp,
                              "<built-in>" if runway else "<built-in, no runway>")
        haze_m = fields.number("haze_m", "must be 0 (no haze) or a finite number of metres "
                                         "from 1 to 1e6", 0.0, 1e6) \
            if fields.has("haze_m") else cls.haze_m
        if 0 < haze_m < 1:
            raise ShadingError(f"{fields.name('haze_m')} = {haze_m!r}: must be 0 (no haze) or a "
                               f"finite number of metres from 1 to 1e6")
        colours = {name: _colour(fields.raw(name, ""), fields.name(name)) if fields.has(name)
                   else getattr(cls, name) for name in ("sky_horizon", "sky_zenith", "haze")}
        return cls(texture, haze_m, **colours)


def _read_png(path, field):
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(path) as image:
            if image.format != "PNG":
                raise ShadingError(f"{field} = {str(path)!r}: a {image.format} image; it must "
                                   f"be a PNG")
            return np.asarray(image.convert("RGB"))
    except FileNotFoundError:
        raise ShadingError(f"{field} = {str(path)!r}: no such file") from None
    except UnidentifiedImageError:
        raise ShadingError(f"{field} = {str(path)!r}: not an image; it must be a PNG") from None
    except OSError as e:
        raise ShadingError(f"{field} = {str(path)!r}: cannot read it: {e.strerror or e}") \
            from None

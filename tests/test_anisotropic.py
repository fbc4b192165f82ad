"""The float anisotropic filter of golden.anisotropic on hand-worked footprints: an axis-aligned
1 x 8 one, one at 45 degrees, a magnified one, and the footprint's Jacobian on the screen."""

import numpy as np
import pytest

from golden.anisotropic import anisotropic_float, bilinear_float, filtered_float
from golden.psnr import filtering_psnr
from golden.shading import Texture
from tests.conftest import small_scene


def _texture(values):
    """A 16 x 16 texture whose texel (i, j) is values(i, j) in all three channels."""
    i, j = np.meshgrid(np.arange(16), np.arange(16))
    image = np.repeat(np.asarray(values(i, j), dtype=np.uint8)[..., None], 3, axis=-1)
    return Texture(image, 0)


def test_one_by_eight_along_x_is_the_mean_of_eight_texels():
    # Texels 10·i along X. A footprint 8 texels along X and 1 across, at a texel's corner
    # (x = 8, z = 5): 8 taps, each a texel long, at level 0, at x = 4.5, 5.5, ..., 11.5: the
    # centres of texels 4 to 11, so each is that texel exactly. Their mean is 10·7.5.
    texture = _texture(lambda i, j: 10 * i)
    jacobian = np.array([[[8.0, 0.0], [0.0, 1.0]]])
    colour = filtered_float(texture, np.array([8.0]), np.array([5.5]), jacobian, 8)
    np.testing.assert_allclose(colour, [[75.0] * 3])
    # The same footprint with the steps the other way round (the row the longer): the same.
    swapped = np.array([[[0.0, 8.0], [1.0, 0.0]]])
    np.testing.assert_allclose(filtered_float(texture, np.array([8.0]), np.array([5.5]),
                                              swapped, 8), colour)
    # With 4 taps: pieces 2 texels long, at level 1, whose texel (i', j') is the mean of
    # level 0's 2i' and 2i' + 1, 10·(2i' + 1/2). Taps at x = 5, 7, 9, 11: level 1's texel
    # centres 2.5, 3.5, 4.5, 5.5, texels 2 to 5, whose mean is 10·(2·3.5 + 1/2).
    colour = filtered_float(texture, np.array([8.0]), np.array([5.5]), jacobian, 4)
    np.testing.assert_allclose(colour, [[75.0] * 3])


def test_taps_follow_a_footprint_at_45_degrees():
    # The major axis u = (a, a), a = 8/sqrt(2), 8 texels long; w = (-b, b), b = 1/sqrt(2),
    # across it: det = 2ab = 8 and the minor axis 8/8 = 1. So 8 taps a texel apart along
    # (1, 1), at level 0, from the texel centre (8.5, 6.5). Each tap's point has equal
    # fractions in x and z, and its four texels have i - j within 1 of the centre's, 2: on a
    # band 200 where |i - j - 2| <= 1, every tap reads 200.
    a, b = 8 / np.sqrt(2), 1 / np.sqrt(2)
    jacobian = np.array([[[a, -b], [a, b]]])
    x, z = np.array([8.5]), np.array([6.5])
    band = _texture(lambda i, j: np.where(np.abs((i - j) % 16 - 2) <= 1, 200, 40))
    np.testing.assert_allclose(filtered_float(band, x, z, jacobian, 8), [[200.0] * 3])
    # The band turned across the axis, |i + j - 14| <= 1, holds the centre, and the taps
    # leave it: their mean is below 200, and above 40.
    across = _texture(lambda i, j: np.where(np.abs(i + j - 14) <= 1, 200, 40))
    colour = filtered_float(across, x, z, jacobian, 8)[0, 0]
    assert 40 < colour < 200 - 40


def test_a_magnified_footprint_keeps_the_texels_edges():
    # Texel i = 4 is 0 and i = 5 is 200 (and all others 0). A square footprint of 1/4 texel
    # at x = 5 - 1/16, 1/16 before the edge between them: the box [x - 1/8, x + 1/8] lies
    # 1/16 + 1/8 = 3/16 in texel 4 and 1/16 in texel 5, so 1/4 of it is 200: 50.
    texture = _texture(lambda i, j: np.where(i == 5, 200, 0))
    jacobian = np.array([[[0.25, 0.0], [0.0, 0.25]]])
    colour = filtered_float(texture, np.array([5 - 1 / 16]), np.array([3.5]), jacobian, 8)
    np.testing.assert_allclose(colour, [[50.0] * 3])
    # Plain bilinear there (no box): 7/16 of the way from texel 4's centre to texel 5's.
    plain = bilinear_float(texture.levels[0], np.array([5 - 1 / 16]), np.array([3.5]))
    np.testing.assert_allclose(plain, [[200 * 7 / 16] * 3])


def test_on_a_scene_it_beats_point_sampling():
    # The design on a small frame of the default scene, haze off: more than 6 dB over point
    # sampling against the supersampled reference.
    scene = small_scene(64, 48)
    figures, _ = filtering_psnr(scene, anisotropic_float(scene, 8), samples=8)
    assert figures["gain_db"] > 6
    assert all(b["gain_db"] is None or b["gain_db"] > 0 for b in figures["bins"])

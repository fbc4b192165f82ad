"""The float picture: the colours that the colour stage approximates, in float64, on the float
reference's rays (``golden.reference``)."""

import numpy as np

from .artwork import face_colours


__all__ = ["render_float"]


def render_float(scene, samples=1, band_rays=1 << 18):
    """The float reference's picture of ``scene``: samples x samples rays through each pixel,
    each ray's colour the nearest texel of level 0 (an object's face its colour, in float),
    hazed by exactly 1 - exp(-distance / haze_m), the sky by sin(elevation); their mean,
    (height, width, 3) float64 in [0, 255]. One sample is point sampling; 8 x 8 is the
    measure of the filtered frames."""
    from .reference import trace_rays
    shading, texture = scene.shading, scene.shading.texture
    level0 = texture.levels[0].astype(np.float64)
    n = texture.size
    offsets = ((np.arange(samples) + 0.5) / samples - 0.5) * scene.pixel_pitch_m
    attitude = scene.attitude()
    image = np.empty((scene.height_px, scene.width_px, 3))
    band = max(1, band_rays // (scene.width_px * samples * samples))
    for first in range(0, scene.height_px, band):
        rows = np.arange(first, min(scene.height_px, first + band))
        vv = scene.view_vectors(rows)[:, :, None, None, :] + np.stack(np.broadcast_arrays(
            0.0, -offsets[:, None], offsets[None, :]), axis=-1)
        view = vv @ attitude.T
        frame = trace_rays(scene, view)
        colour = np.zeros(view.shape)
        on = frame.hit & (frame.surface < len(scene.surfaces))
        i = np.floor(frame.x[on] / texture.texel_m).astype(np.int64) % n
        j = np.floor(frame.z[on] / texture.texel_m).astype(np.int64) % n
        colour[on] = level0[j, i]
        for k, obj in enumerate(scene.objects):
            for face, rgb in face_colours(obj):
                colour[frame.hit & (frame.surface == len(scene.surfaces) + k) &
                       (frame.face == face)] = rgb
        norm = np.linalg.norm(view, axis=-1)
        if shading.haze_m > 0:
            distance = np.where(frame.hit, frame.lam, 0.0) * norm
            h = (1 - np.exp(-distance / shading.haze_m))[..., None]
            colour = colour + (np.asarray(shading.haze) - colour) * h
        w = np.clip(view[..., 1] / norm, 0.0, 1.0)[..., None]
        sky = np.asarray(shading.sky_horizon) + \
            (np.asarray(shading.sky_zenith) - np.asarray(shading.sky_horizon)) * w
        colour = np.where(frame.hit[..., None], colour, sky)
        image[rows] = colour.mean(axis=(2, 3))
    return image

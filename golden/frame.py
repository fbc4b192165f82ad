"""A traced frame: what every model and every backend produces, in the same arrays."""

from dataclasses import dataclass

import numpy as np


__all__ = ["Frame", "nearest_hit"]


@dataclass
class Frame:
    """Per-pixel results, each of shape (height, width).

    ``x``, ``y``, ``z`` are the point P in metres and ``lam`` the ray parameter, NaN on a miss;
    ``hit`` is a bool; ``oor`` is "out of range", a ray that meets a surface where the
    accuracy rule cannot be guaranteed (never set by the float reference); ``surface`` the index
    into the scene's surfaces and then its objects (object j is ``len(surfaces) + j``), of the
    nearest met on a hit or out of range, -1 on sky; ``face`` the face of that object (2·slab +
    side, ``golden.objects``), 0 on a surface, -1 on sky.
    """
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    lam: np.ndarray
    hit: np.ndarray
    surface: np.ndarray
    oor: np.ndarray = None
    face: np.ndarray = None

    FIELDS = ("x", "y", "z", "lam", "hit", "surface", "oor", "face")

    def __post_init__(self):
        if self.oor is None:
            self.oor = np.zeros_like(self.hit, dtype=bool)
        if self.face is None:
            self.face = np.where(np.asarray(self.surface) >= 0, 0, -1).astype(np.int16)

    @property
    def shape(self):
        return self.hit.shape

    def point(self):
        return np.stack([self.x, self.y, self.z], axis=-1)

    def save(self, path):
        np.savez(path, **{name: getattr(self, name) for name in self.FIELDS})

    @classmethod
    def load(cls, path):
        with np.load(path) as data:
            return cls(**{name: data[name] for name in cls.FIELDS})


def nearest_hit(lam):
    """Eq. 3 over surfaces: ``lam`` has shape (K, ...), NaN where surface k is not hit.

    Returns the nearest lambda (NaN where nothing is hit) and its surface index (-1 there); on a
    tie the lower index wins.
    """
    masked = np.where(np.isnan(lam), np.inf, lam)
    index = np.argmin(masked, axis=0)
    best = np.take_along_axis(masked, index[None], axis=0)[0]
    hit = np.isfinite(best)
    return np.where(hit, best, np.nan), np.where(hit, index, -1).astype(np.int16)

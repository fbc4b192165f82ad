"""The nearest hit, bit for bit: the golden model of ``hdl.nearest.NearestHit``.

Over the answers of K surface units and then O object units, per pixel:

1. The nearest (eq. 3): the smallest q among the units that meet, an overflow counting as
   larger than every quotient; the objects first, so that on a tie an object wins over a
   surface (a runway on the ground), and among objects or surfaces the lowest index.
2. The pixel is a *hit* if the nearest neither overflows nor is uncertain and q >= q_min
   (lambda_min, ``golden.bound``); it is *out of range* (``oor``) if some unit meets but the
   nearest is not a hit; otherwise it is sky.

On a hit and out of range the nearest is named by its index where it is a surface and by
``object``, j + 1, where it is object j (else 0), and its face is given (0 for a surface); on sky
all are zero, and q is zero unless the pixel is a hit.
"""

import numpy as np


__all__ = ["nearest", "nearest_hit"]


def nearest(qs, meets, overflows, order=None):
    """Eq. 3 over K units (first axis): (index, any met) of the nearest, an overflow counting
    as larger than every quotient; on a tie the unit earlier in ``order`` (default: the lowest
    index) wins."""
    keys = np.where(np.asarray(overflows), 1 << 62, np.asarray(qs))
    meets = np.asarray(meets)
    order = list(range(len(keys))) if order is None else list(order)
    first = order[0]
    best_key, best_meets = keys[first], meets[first]
    best_index = np.full(best_key.shape, first, dtype=np.int16)
    for k in order[1:]:
        take = meets[k] & (~best_meets | (keys[k] < best_key))
        best_key = np.where(take, keys[k], best_key)
        best_index = np.where(take, k, best_index).astype(np.int16)
        best_meets = best_meets | meets[k]
    return best_index, best_meets


def nearest_hit(q, meets, overflow, certain, face, q_min, *, surfaces):
    """The pixel's answer from the units', as ``hdl.nearest.NearestHit`` gives it.

    Parameters
    ----------
    q, meets, overflow, certain, face : array (K + O, ...)
        Per unit (the first axis: the K surfaces, then the O objects), as the units give them:
        q is 0 unless the unit meets without overflow; face is 0 for a surface.
    q_min : int
        The smallest q of a hit (``FrameRegisters.lam_min``).
    surfaces : int
        K.

    Returns
    -------
    dict of arrays (...)
        ``NearestHit``'s outputs: "hit", "oor", "best_q", "index" (int16), "object",
        "best_face".
    """
    q, overflow, certain, face = (np.asarray(x) for x in (q, overflow, certain, face))
    index, met = nearest(q, meets, overflow,
                         order=[*range(surfaces, len(q)), *range(surfaces)])

    def pick(values):
        return np.take_along_axis(values, index[None].astype(np.int64), axis=0)[0]

    best_q = pick(q)
    hit = met & ~pick(overflow) & pick(certain) & (best_q >= q_min)
    return {"hit": hit, "oor": met & ~hit, "best_q": np.where(hit, best_q, 0),
            "index": np.where(met & (index < surfaces), index, 0).astype(np.int16),
            "object": np.where(met & (index >= surfaces), index - surfaces + 1, 0),
            "best_face": np.where(met, pick(face), 0)}

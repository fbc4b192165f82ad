"""The processor's output stream: one packed ``out`` word per cycle, and its fields."""

import numpy as np


__all__ = ["words_per_cycle", "pack_ints", "unpack"]


def words_per_cycle(layout):
    return (layout.size + 63) // 64


def pack_ints(values, layout):
    """Python ints (the packed ``out`` of each cycle) as an (N, words) uint64 array."""
    words = words_per_cycle(layout)
    mask = (1 << 64) - 1
    return np.array([[(v >> (64 * k)) & mask for k in range(words)] for v in values],
                    dtype=np.uint64).reshape(-1, words)


def _bits(words, offset, width):
    """Bits [offset, offset + width) of each row of ``words``, width <= 63, as int64."""
    out = np.zeros(len(words), dtype=np.uint64)
    got = 0
    while got < width:
        k, shift = divmod(offset + got, 64)
        take = min(64 - shift, width - got)
        chunk = (words[:, k] >> np.uint64(shift)) & np.uint64((1 << take) - 1)
        out |= chunk << np.uint64(got)
        got += take
    return out.astype(np.int64)


def unpack(words, layout):
    """Fields of the processor's output layout from an (N, words) uint64 array: a dict of int64
    arrays ``de, hsync, vsync, frame_start, hit, oor, surface, lam, x, y, z``."""
    fields = {}
    tag = layout["tag"]
    for name in ("de", "hsync", "vsync", "frame_start"):
        fields[name] = _bits(words, tag.offset + tag.shape[name].offset, 1)
    for name in ("hit", "oor", "surface", "lam"):
        fields[name] = _bits(words, layout[name].offset, layout[name].width)
    p = layout["p"]
    width = p.shape.elem_shape.width
    for i, name in enumerate("xyz"):
        raw = _bits(words, p.offset + i * width, width)
        fields[name] = raw - ((raw >> (width - 1)) & 1) * (1 << width)
    return fields

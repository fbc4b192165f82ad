"""The processor's output stream: one packed ``out`` word per cycle, and its fields."""

from collections.abc import Mapping

import numpy as np
from amaranth.hdl import Shape

from golden.fixed import PIXEL_FIELDS
from golden.frames import SYNC_FIELDS
from golden.shading import COLOUR_FIELDS


__all__ = ["words_per_cycle", "pack_ints", "Stream", "pixel_fields", "unpack"]


def words_per_cycle(layout):
    return (layout.size + 63) // 64


def pack_ints(values, layout):
    """Python ints (the packed ``out`` of each cycle) as an (N, words) uint64 array."""
    words = words_per_cycle(layout)
    mask = (1 << 64) - 1
    return np.array([[(v >> (64 * k)) & mask for k in range(words)] for v in values],
                    dtype=np.uint64).reshape(-1, words)


def _field(words, offset, width, signed):
    """Bits [offset, offset + width) of ``words``, an (N, words) uint64 array, as int64,
    sign-extended if ``signed``; ``width`` <= 63. The field is moved to the top of a 64-bit
    word and shifted down again: arithmetically where it is signed, logically where not."""
    k, shift = divmod(offset, 64)
    down = np.uint64(64 - width)
    if shift + width <= 64:
        top = words[:, k] << np.uint64(64 - shift - width)
    else:
        top = (words[:, k] >> np.uint64(shift)) << down
        top |= words[:, k + 1] << np.uint64(128 - shift - width)
    if signed:
        return top.view(np.int64) >> np.int64(64 - width)
    top >>= down
    return top.view(np.int64)


class Stream(Mapping):
    """The fields of the processor's output layout over an (N, words) uint64 array: a mapping
    of int64 arrays, ``golden.frames.SYNC_FIELDS`` and :attr:`pixel_fields`, each
    unpacked when first asked for. ``rows(cycles)`` is the stream of some cycles only: a
    comparison needs the pixel fields at the active pixels alone."""

    def __init__(self, words, layout):
        self._words = words
        self._layout = layout
        tag = layout["tag"]
        self._fields = {name: (tag.offset + tag.shape[name].offset, 1, False)
                        for name in SYNC_FIELDS}
        for name in ("hit", "oor", "surface", "object", "face", "lam"):
            self._fields[name] = (layout[name].offset, layout[name].width, False)
        p = layout["p"]
        width = p.shape.elem_shape.width
        for i, name in enumerate("xyz"):
            self._fields[name] = (p.offset + i * width, width, True)
        if "rgb" in layout.members:
            for i, name in enumerate(COLOUR_FIELDS):
                self._fields[name] = (layout["rgb"].offset + 8 * i, 8, False)
        if "tmds" in layout.members:
            tmds = layout["tmds"]
            width = Shape.cast(tmds.shape.elem_shape).width
            for i in range(tmds.shape.length):
                self._fields[f"tmds{i}"] = (tmds.offset + width * i, width, False)
        self._cache = {}
        self._rows = None

    @property
    def pixel_fields(self):
        """``golden.fixed.PIXEL_FIELDS``, and ``golden.shading.COLOUR_FIELDS`` with a colour
        stage."""
        return pixel_fields(self._layout)

    def __getitem__(self, name):
        if name not in self._cache:
            self._cache[name] = _field(self._words, *self._fields[name])
        return self._cache[name]

    def rows(self, cycles):
        # At one clock a pixel the comparison and the frames ask for the same cycles, the
        # active pixels': the second is given the first's stream, and what it unpacked.
        cycles = np.asarray(cycles)
        if self._rows is None or not np.array_equal(self._rows[0], cycles):
            self._rows = cycles, Stream(self._words[cycles], self._layout)
        return self._rows[1]

    def __iter__(self):
        return iter(self._fields)

    def __len__(self):
        return len(self._fields)


def pixel_fields(layout):
    """The pixel fields of a processor's output ``layout``."""
    return PIXEL_FIELDS + (COLOUR_FIELDS if "rgb" in layout.members else ())


def unpack(words, layout):
    """The fields of ``words``, a :class:`Stream`."""
    return Stream(words, layout)

"""The hardware's output stream against the bit-exact golden model, cycle for cycle."""

from dataclasses import dataclass

import numpy as np

from golden.fixed import PIXEL_FIELDS, trace_fixed_raw
from golden.frames import SYNC_FIELDS, frame_cycles, pixel_cycles, sync_signals
from golden.shading import COLOUR_FIELDS
from golden.tmds import encode

from .stream import Stream


__all__ = ["Expected", "expected_stream", "Comparison", "compare", "frames_from_stream"]


@dataclass
class Expected:
    """What the processor must output: ``sync``, each sync field on every cycle; ``pixels``,
    each pixel field of every frame checked, (frames, height, width); ``cycles``, the output
    cycle of each of those pixels, (frames, height, width); ``starts``, the output cycle of
    pixel (0, 0) of every frame, those the run ends before they are drawn in full included;
    ``timing``, the video timing; ``clocks_per_pixel``, the cycles each pixel is held for
    from its output cycle; ``lanes``, with a DVI output, each TMDS lane's symbol (``tmds0`` to
    ``tmds2``) on every cycle from ``lanes_from``, the encoder's latency."""
    sync: dict
    pixels: dict
    cycles: np.ndarray
    starts: np.ndarray
    timing: object
    clocks_per_pixel: int = 1
    lanes: dict = None
    lanes_from: int = 0

    def held(self):
        """Every cycle at which the output holds an active pixel, each pixel's
        ``clocks_per_pixel`` cycles in turn: the cycles to check, flat."""
        n = self.clocks_per_pixel
        return (self.cycles[..., None] + np.arange(n)).reshape(-1)

    def position(self, cycle):
        """(frame, row, col) of the raster position, blanking included, that the output shows
        at ``cycle``; all -1 between frames."""
        frame = int(np.searchsorted(self.starts, cycle, side="right")) - 1
        n = self.clocks_per_pixel
        if frame < 0 or cycle >= self.starts[frame] + frame_cycles(self.timing, n):
            return -1, -1, -1
        return (frame, *divmod(int(cycle - self.starts[frame]) // n, self.timing.h_total))


def expected_stream(program, formats, latency, progress=None, texture=None,
                    video_latency=None, taps=0):
    """:class:`Expected` for ``program`` on a processor of ``latency`` cycles, with a colour
    stage holding ``texture`` if it is given, filtering with ``taps`` anisotropic taps, and a
    DVI output of ``video_latency`` cycles if that is: the raster's sync signals on every cycle, the golden model's frames, each drawn
    with the register set in force in it (``golden.frames``), and the TMDS lanes.
    ``progress(done, total)`` is called after each frame."""
    timing, n = program.timing, program.clocks_per_pixel
    starts = np.array(program.frame_starts(), dtype=np.int64)
    sync = sync_signals(timing, starts + latency, program.cycles, n)
    rows, cols = np.arange(timing.height), np.arange(timing.width)
    cycles = starts[:, None, None] + latency + pixel_cycles(timing, rows, cols, n)[None]
    # A frame the run ends before it is drawn in full is not checked.
    complete = cycles[:, -1, -1] + n <= program.cycles
    shape = (int(complete.sum()), timing.height, timing.width)
    fields = PIXEL_FIELDS + (COLOUR_FIELDS if texture is not None else ())
    pixels = {name: np.empty(shape, dtype=np.int64) for name in fields}
    for frame, regs in enumerate(program.frames()[:shape[0]]):
        raw = trace_fixed_raw(regs, formats, rows, cols, texture, taps)
        for name in fields:
            pixels[name][frame] = raw[name]
        if progress is not None:
            progress(frame + 1, shape[0])
    expected = Expected(sync, pixels, cycles[complete], starts + latency, timing, n)
    if video_latency is not None:
        # The pulses take the timing's polarity when a set is in force: from reset with a
        # reset set, else from the first frame's.
        high_from = 0 if program.reset_set is not None else \
            int(starts[0]) if len(starts) else program.cycles
        expected.lanes = _expected_lanes(expected, program.cycles, high_from, video_latency)
        expected.lanes_from = video_latency
    return expected


def _expected_lanes(expected, cycles, high_from, video_latency):
    """``golden.tmds.encode`` of the output's colour and sync on every cycle, the sync pulses
    at the timing's polarity from cycle ``high_from`` on (the reset bank's zeros, low pulses,
    before), ``video_latency`` cycles later. An active pixel held for several clocks
    is encoded once, and its symbols held as long."""
    n = expected.clocks_per_pixel
    rgb = np.zeros((cycles, 3), dtype=np.int64)
    for i, name in enumerate(COLOUR_FIELDS):
        rgb[expected.held(), i] = np.repeat(expected.pixels[name].reshape(-1), n)
    high = np.zeros((cycles, 2), dtype=bool)
    high[high_from:] = expected.timing.sync_high
    pins = [~(expected.sync[name] ^ high[:, i]) for i, name in enumerate(("hsync", "vsync"))]
    de = expected.sync["de"]
    # The cycles encoded: every one of blanking, the first of each pixel's.
    encoded = ~de
    length = frame_cycles(expected.timing, n)
    for start in expected.starts:
        encoded[start:start + length:n] = True
    at = np.flatnonzero(encoded)
    lanes = encode(rgb[at], de[at], *(pin[at] for pin in pins))[np.cumsum(encoded) - 1]
    shifted = np.zeros_like(lanes)
    shifted[video_latency:] = lanes[:cycles - video_latency]
    return {f"tmds{i}": shifted[:, i] for i in range(lanes.shape[1])}


@dataclass
class Comparison:
    pixels_checked: int
    mismatches: int                 # differing (cycle, field) pairs
    mismatch_map: list              # per frame, (height, width) bool: pixels with a difference
    first: list                     # the first differences, as dicts

    @property
    def ok(self):
        return self.mismatches == 0


def _rows(got, cycles, fields):
    """The pixel ``fields`` of ``got`` at ``cycles``: a :class:`Stream` unpacks only those."""
    if isinstance(got, Stream):
        return got.rows(cycles)
    return {name: np.asarray(got[name])[cycles] for name in fields}


def compare(got, program, formats, latency, limit=20, progress=None, expected=None,
            texture=None, video_latency=None, taps=0):
    """Every sync field on every cycle, every pixel field on every active pixel, every TMDS
    lane on every cycle after its latency. ``expected`` is ``expected_stream``'s answer for the
    same arguments, if the caller has computed it."""
    if expected is None:
        expected = expected_stream(program, formats, latency, progress, texture, video_latency,
                                   taps)
    cycles = program.cycles
    n = expected.clocks_per_pixel
    active = expected.held()
    differs = {}                    # field -> cycles at which it differs
    bad = np.zeros(active.size, dtype=bool)
    for name in SYNC_FIELDS:
        differ = np.asarray(got[name][:cycles]) != expected.sync[name]
        differs[name] = np.flatnonzero(differ)
        bad |= differ[active]
    at_active = _rows(got, active, expected.pixels)
    for name in expected.pixels:
        differ = at_active[name] != np.repeat(expected.pixels[name].reshape(-1), n)
        differs[name] = active[differ]
        bad |= differ
    for name, want in (expected.lanes or {}).items():
        differ = np.asarray(got[name][:cycles]) != want
        differs[name] = np.flatnonzero(differ[expected.lanes_from:]) + expected.lanes_from
    diffs = sorted((int(t), name) for name, at in differs.items() for t in at[:limit])
    first = []
    for t, name in diffs[:limit]:
        frame, row, col = expected.position(t)
        want = expected.sync[name][t] if name in SYNC_FIELDS else \
            expected.lanes[name][t] if name in (expected.lanes or {}) else \
            expected.pixels[name][frame, row, col]
        first.append(dict(cycle=t, frame=int(frame), row=int(row), col=int(col), field=name,
                          got=int(got[name][t]), expected=int(want)))
    mismatches = sum(at.size for at in differs.values())
    maps = list(bad.reshape(*expected.cycles.shape, n).any(axis=-1))
    return Comparison(int(expected.cycles.size), mismatches, maps, first)


def frames_from_stream(got, timing, clocks_per_pixel=1):
    """The frames as the hardware drew them, from its own output alone (a :class:`Stream`):
    from the first cycle of each ``frame_start``, the next height·width active pixels in raster
    order, each the first of its ``clocks_per_pixel`` cycles. Incomplete frames are dropped.
    Returns a list of dicts of (height, width) integer arrays, one per pixel field."""
    n = clocks_per_pixel
    de = np.flatnonzero(got["de"])
    first = np.asarray(got["frame_start"] & got["de"], dtype=bool)
    starts = np.flatnonzero(first & ~np.concatenate(([False], first[:-1])))
    pixels = timing.height * timing.width
    frames = []
    for start in starts:
        index = de[np.searchsorted(de, start):][:pixels * n:n]
        if len(index) < pixels:
            break
        rows = got.rows(index)
        frames.append({name: rows[name].reshape(timing.height, timing.width)
                       for name in got.pixel_fields})
    return frames

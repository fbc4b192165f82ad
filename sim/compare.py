"""The hardware's output stream against the bit-exact golden model, cycle for cycle."""

from dataclasses import dataclass

import numpy as np

from golden.fixed import PIXEL_FIELDS, trace_fixed_raw


__all__ = ["SYNC_FIELDS", "PIXEL_FIELDS", "expected_stream", "Comparison", "compare",
           "frames_from_stream"]

SYNC_FIELDS = ("de", "hsync", "vsync", "frame_start")


def raster_position(program, latency, cycles):
    """For each output cycle: (frame, row, col) of the pixel the output shows, -1 before the
    first pixel reaches the output."""
    timing = program.timing
    s = np.arange(cycles, dtype=np.int64) - latency - program.first_frame_cycle
    running = s >= 0
    s = np.where(running, s, 0)
    frame, pos = np.divmod(s, timing.frame_cycles)
    row, col = np.divmod(pos, timing.h_total)
    return (np.where(running, frame, -1), np.where(running, row, -1),
            np.where(running, col, -1))


def expected_stream(program, formats, latency, progress=None):
    """What the processor must output at every cycle of ``program``: the sync signals on every
    cycle, and on active pixels the golden model's fields. ``progress.step()`` is called after
    each frame."""
    timing = program.timing
    frame, row, col = raster_position(program, latency, program.cycles)
    running = frame >= 0
    de = running & (row < timing.height) & (col < timing.width)
    out = {
        "de": de.astype(np.int64),
        "hsync": (running & (col >= timing.hsync[0]) & (col < timing.hsync[1])).astype(np.int64),
        "vsync": (running & (row >= timing.vsync[0]) & (row < timing.vsync[1])).astype(np.int64),
        "frame_start": (running & (row == 0) & (col == 0)).astype(np.int64),
    }
    for name in PIXEL_FIELDS:
        out[name] = np.zeros(program.cycles, dtype=np.int64)
    rows, cols = np.arange(timing.height), np.arange(timing.width)
    for n, regs in enumerate(program.frames):
        raw = trace_fixed_raw(regs, formats, rows, cols)
        here = de & (frame == n)
        for name in PIXEL_FIELDS:
            out[name][here] = raw[name][row[here], col[here]]
        if progress is not None:
            progress.step()
    return out, (frame, row, col)


@dataclass
class Comparison:
    pixels_checked: int
    cycles_checked: int
    mismatches: int                 # differing (cycle, field) pairs
    mismatch_map: list              # per frame, (height, width) bool: pixels with a difference
    first: list                     # the first differences, as dicts

    @property
    def ok(self):
        return self.mismatches == 0


def compare(got, program, formats, latency, limit=20, progress=None, expected=None):
    """Every sync field on every cycle, every pixel field on every active pixel. ``expected``
    is ``expected_stream``'s answer for the same arguments, if the caller has computed it."""
    if expected is None:
        expected = expected_stream(program, formats, latency, progress)
    want, (frame, row, col) = expected
    timing = program.timing
    cycles = program.cycles
    de = want["de"].astype(bool)
    differs = {}
    for name in SYNC_FIELDS + PIXEL_FIELDS:
        differ = got[name][:cycles] != want[name]
        differs[name] = differ & de if name in PIXEL_FIELDS else differ
    bad = np.logical_or.reduce(list(differs.values()))
    diffs = sorted((int(t), name) for name, differ in differs.items()
                   for t in np.flatnonzero(differ)[:limit])
    first = [dict(cycle=t, frame=int(frame[t]), row=int(row[t]), col=int(col[t]), field=name,
                  got=int(got[name][t]), expected=int(want[name][t]))
             for t, name in diffs[:limit]]
    mismatches = sum(int(np.count_nonzero(differ)) for differ in differs.values())
    maps = []
    for n in range(len(program.frames)):
        m = np.zeros((timing.height, timing.width), dtype=bool)
        here = bad & de & (frame == n)
        m[row[here], col[here]] = True
        maps.append(m)
    return Comparison(int(de.sum()), cycles, mismatches, maps, first)


def frames_from_stream(got, timing):
    """The frames as the hardware drew them, from its own output alone: after each
    ``frame_start``, the next height·width active pixels in raster order. Incomplete frames are
    dropped. Returns a list of dicts of (height, width) integer arrays."""
    de = np.flatnonzero(got["de"])
    starts = np.flatnonzero(got["frame_start"] & got["de"])
    pixels = timing.height * timing.width
    frames = []
    for start in starts:
        index = de[np.searchsorted(de, start):][:pixels]
        if len(index) < pixels:
            break
        frames.append({name: got[name][index].reshape(timing.height, timing.width)
                       for name in PIXEL_FIELDS})
    return frames

"""What the processor draws, and when: the raster's frames, their sync signals, and the
register set in force in each frame.

Cycle t is the state after t clock edges; an input set in cycle t is taken at the edge that
ends it.

**The raster.** After reset it waits at pixel (0, 0). ``START_CYCLES`` cycles after the first
cycle ``run`` is high, it shows pixel (0, 0) of a frame, and then one pixel per clock. A frame
of ``timing.frame_cycles`` cycles ends with its last position; if ``run`` is high in that cycle,
the next frame follows at once, otherwise the raster waits at (0, 0) again, showing no active
pixel and no sync pulse, until ``run`` is high once more.

**The register sets.** The host writes registers into a shadow bank, then commits: a write
to ``RegisterMap.commit_address``. A commit copies the whole shadow bank, every write before
it included, into a pending bank. At each swap (the last cycle of every frame, and the cycle
before the first frame after ``run`` rises) the pending bank, if a commit has filled it since
the last swap, becomes the active bank that draws the next frame. So a frame shows exactly one
committed set, never a half-written one, and the set it shows is the last one committed
``COMMIT_LEAD`` or more cycles before the frame's pixel (0, 0) reaches the raster: several
commits in one frame leave only the last; a commit with nothing written since the previous one
commits the same set again; writes after a commit wait for the next commit. Reset empties all
three banks.
"""

import bisect

import numpy as np


__all__ = ["SYNC_FIELDS", "TIMING_REGISTERS", "timing_registers", "START_CYCLES", "COMMIT_LEAD",
           "frame_starts", "sync_signals", "frame_sets"]

#: The raster's signals that travel with every pixel: an active pixel, the horizontal and
#: vertical sync pulses, and the first pixel of a frame.
SYNC_FIELDS = ("de", "hsync", "vsync", "frame_start")

#: The registers that give the raster its video timing, in address order.
TIMING_REGISTERS = ("width", "height", "h_total", "v_total",
                    "hsync_start", "hsync_stop", "vsync_start", "vsync_stop")


def timing_registers(timing):
    """{name: value} of ``TIMING_REGISTERS`` for a ``golden.scene.Timing``."""
    return dict(zip(TIMING_REGISTERS, (timing.width, timing.height, timing.h_total,
                                       timing.v_total, *timing.hsync, *timing.vsync)))


#: Cycles from the first cycle ``run`` is high to pixel (0, 0) at the raster.
START_CYCLES = 3

#: A commit given to the write port in cycle t is in force in a frame whose pixel (0, 0)
#: reaches the raster in cycle t + COMMIT_LEAD or later: the port's decode takes one edge, the
#: pending bank's copy another, and the swap into the active bank happens at the edge before
#: the frame's first pixel.
COMMIT_LEAD = 3


def frame_starts(timing, run):
    """The cycles at which the raster shows pixel (0, 0) of each frame, until the end of
    ``run``, the level of the ``run`` input in every cycle (a bool array)."""
    run = np.asarray(run, dtype=bool)
    cycles = len(run)
    high = np.flatnonzero(run)
    starts = []
    t = 0
    while True:
        i = np.searchsorted(high, t)
        if i == len(high):
            return starts
        start = int(high[i]) + START_CYCLES
        while start < cycles:
            starts.append(start)
            last = start + timing.frame_cycles - 1
            if last >= cycles:
                return starts
            if not run[last]:
                break
            start = last + 1
        else:
            return starts
        t = last + 1


def sync_signals(timing, starts, cycles):
    """Each of ``SYNC_FIELDS`` at the raster in every one of ``cycles`` cycles, for frames
    starting at ``starts``: {name: bool array}."""
    sync = {name: np.zeros(cycles, dtype=bool) for name in SYNC_FIELDS}
    position = np.arange(timing.frame_cycles)
    row, col = np.divmod(position, timing.h_total)
    frame = {
        "de": (row < timing.height) & (col < timing.width),
        "hsync": (col >= timing.hsync[0]) & (col < timing.hsync[1]),
        "vsync": (row >= timing.vsync[0]) & (row < timing.vsync[1]),
        "frame_start": position == 0,
    }
    for start in starts:
        n = min(timing.frame_cycles, cycles - start)
        for name in SYNC_FIELDS:
            sync[name][start:start + n] = frame[name][:n]
    return sync


def frame_sets(commits, starts):
    """For each frame start, the index into ``commits`` (the write-port cycles of the commits,
    in order) of the set in force in that frame, or None before the first commit's."""
    sets = []
    for start in starts:
        i = bisect.bisect_right(commits, start - COMMIT_LEAD)
        sets.append(i - 1 if i else None)
    return sets

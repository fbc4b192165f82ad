from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.frames import SYNC_FIELDS, TIMING_REGISTERS


__all__ = ["RasterTag", "Raster", "MIN_H_TOTAL"]


#: What travels with every pixel down the pipeline: ``golden.frames.SYNC_FIELDS``.
RasterTag = data.StructLayout({name: 1 for name in SYNC_FIELDS})

#: The shortest line the counters run: the frame's end is decided two cycles ahead.
MIN_H_TOTAL = 3


class Raster(wiring.Component):
    """The raster generator: column and line counters over the whole video timing.

    After reset the counters wait at (0, 0) until ``run`` is high; ``golden.frames.START_CYCLES``
    cycles after the first cycle it is, they show the first frame's pixel (0, 0), and from then
    on they advance one pixel every ``clocks_per_pixel`` clocks, ``phase`` counting the clocks
    of each pixel from 0. A frame whose last cycle finds ``run`` low is the last:
    the counters wait at (0, 0) again until ``run`` is high (``golden.frames``). ``frame_end``
    is high on the last cycle before each frame, and on the last of a frame that stops the
    raster, so the register bank swapped then is in force from the next frame's first pixel. It
    enables every flip-flop of the active register bank, across the die, so it comes straight
    from a flip-flop whose input is another, decided two cycles ahead: no logic shares its
    cycle with that route (on ECP5-85k the loop through the raster's logic was the critical
    path, 7.8 ns, 5.9 of it routing). The timing is read from the active frame registers, so a
    new video timing takes effect at a frame boundary; ``h_total`` must be at least
    ``MIN_H_TOTAL``.

    Latency 0: ``col``, ``row`` and ``tag`` are the counters' registered state and functions of it.

    Parameters
    ----------
    counter_bits : int
    clocks_per_pixel : int
        N, the clocks each position is shown for (default 1).

    Members
    -------
    run : In(1)
    width, height, h_total, v_total, hsync_start, hsync_stop, vsync_start, vsync_stop :
        In(counter_bits), the timing (``golden.frames.TIMING_REGISTERS``).
    col, row : Out(counter_bits)
    first_col, first_row : Out(1)
    tag : Out(RasterTag)
    frame_end : Out(1)
    phase : Out(range(clocks_per_pixel))
        The clock of the pixel at the counters, 0 to N - 1; 0 while the raster waits.
    """

    def __init__(self, *, counter_bits, clocks_per_pixel=1):
        self._bits = counter_bits
        self._n = clocks_per_pixel
        timing = {name: In(counter_bits) for name in TIMING_REGISTERS}
        super().__init__({
            "run": In(1),
            **timing,
            "col": Out(counter_bits),
            "row": Out(counter_bits),
            "first_col": Out(1),
            "first_row": Out(1),
            "tag": Out(RasterTag),
            "frame_end": Out(1),
            "phase": Out(range(clocks_per_pixel)),
        })

    def elaborate(self, platform):
        m = Module()
        running = Signal()
        last_col = Signal()
        last_row = Signal()
        # The counters' last positions, registered: no subtraction between the frame registers
        # and the counters' comparators. They follow a new timing one cycle late, at pixel
        # (0, 0) of its frame, where every timing the host may load (and the zeros of reset)
        # compare the same, false: h_total >= MIN_H_TOTAL, and h_total = 3 with v_total = 1
        # leaves too little blanking to drain the pipeline.
        h_last, h_ahead, v_last = (Signal(self._bits, name=name)
                                   for name in ("h_last", "h_ahead", "v_last"))
        m.d.sync += [h_last.eq(self.h_total - 1), v_last.eq(self.v_total - 1)]
        # High on the cycle before frame_end: decided at the frame's third cycle from last, the
        # position h_total - 3 at N = 1, the last clock of h_total - 2 at N = 2, and the clock
        # N - 3 of the last position at N >= 3.
        n = self._n
        ahead = Signal()
        m.d.sync += h_ahead.eq(self.h_total - {1: 3, 2: 2}.get(n, 1))
        at_ahead = self.col == h_ahead
        if n > 1:
            at_ahead &= self.phase == (-3) % n
        m.d.comb += [
            last_col.eq(self.col == h_last),
            last_row.eq(self.row == v_last),
            self.first_col.eq(self.col == 0),
            self.first_row.eq(self.row == 0),
            self.tag.de.eq(running & (self.col < self.width) & (self.row < self.height)),
            self.tag.hsync.eq(running & (self.col >= self.hsync_start)
                              & (self.col < self.hsync_stop)),
            self.tag.vsync.eq(running & (self.row >= self.vsync_start)
                              & (self.row < self.vsync_stop)),
            self.tag.frame_start.eq(running & self.first_col & self.first_row),
        ]
        # Before the first frame, run starts it: ahead for one cycle, frame_end for the next,
        # then running. After, ahead is set two cycles before the raster's last cycle.
        m.d.sync += self.frame_end.eq(ahead)
        with m.If(running):
            m.d.sync += ahead.eq(at_ahead & last_row)
            with m.If(self.frame_end):
                m.d.sync += running.eq(self.run)
        with m.Else():
            m.d.sync += [
                ahead.eq(self.run & ~ahead & ~self.frame_end),
                running.eq(self.frame_end),
            ]
        # The counters step on a pixel's last clock.
        step = Signal()
        if n == 1:
            m.d.comb += step.eq(running)
        else:
            m.d.comb += step.eq(running & (self.phase == n - 1))
            with m.If(running):
                m.d.sync += self.phase.eq(Mux(self.phase == n - 1, 0, self.phase + 1))
        with m.If(step):
            with m.If(last_col):
                m.d.sync += self.col.eq(0)
                with m.If(last_row):
                    m.d.sync += self.row.eq(0)
                with m.Else():
                    m.d.sync += self.row.eq(self.row + 1)
            with m.Else():
                m.d.sync += self.col.eq(self.col + 1)
        return m

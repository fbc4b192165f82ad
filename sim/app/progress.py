"""Progress on stderr for long runs: a bar, silent when stderr is not a terminal, and the stages
of a tool flow with their time so far."""

import sys
import time


__all__ = ["Progress", "Stages"]


class Progress:
    """A callback ``progress(done, total)`` that draws the bar labelled ``label``."""

    def __init__(self, label, stream=None):
        self._label = label
        self._stream = sys.stderr if stream is None else stream
        self._shown = self._stream.isatty()
        self._start = time.perf_counter()

    def __call__(self, done, total):
        if not self._shown:
            return
        width = 30
        filled = width * done // max(1, total)
        elapsed = time.perf_counter() - self._start
        self._stream.write(f"\r{self._label} [{'#' * filled}{'.' * (width - filled)}] "
                           f"{done}/{total} {elapsed:5.1f} s\x1b[K")
        if done >= total:
            self._stream.write("\n")
        self._stream.flush()


class Stages:
    """A callback ``progress(stage, seconds)`` (``sim.fpga.tools.Runner``'s) that tells the
    stage running and its time so far: on a terminal one line, rewritten; otherwise, for a
    log, a line as each stage starts and one each minute it runs."""

    def __init__(self, stream=None):
        self._stream = sys.stderr if stream is None else stream
        self._terminal = self._stream.isatty()
        self._stage, self._minutes = None, 0

    def __call__(self, stage, seconds):
        if self._terminal:
            self._stream.write(f"\r{stage}: {seconds:.0f} s\x1b[K")
        elif stage != self._stage:
            self._stream.write(f"{stage}: started\n")
        elif seconds // 60 > self._minutes:
            self._stream.write(f"{stage}: {seconds // 60:.0f} min\n")
        if stage != self._stage:
            self._stage, self._minutes = stage, 0
        self._minutes = max(self._minutes, int(seconds // 60))
        self._stream.flush()

    def done(self):
        """End the terminal's line."""
        if self._terminal and self._stage is not None:
            self._stream.write("\n")
            self._stream.flush()

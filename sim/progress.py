"""A progress bar on the terminal for long runs; silent when stderr is not a terminal."""

import sys
import time


__all__ = ["Progress"]


class Progress:
    def __init__(self, total, label, stream=None):
        self._total = max(1, total)
        self._label = label
        self._stream = sys.stderr if stream is None else stream
        self._shown = self._stream.isatty()
        self._start = time.perf_counter()
        self.done = 0

    def step(self, n=1, note=""):
        self.done += n
        if self._shown:
            width = 30
            filled = width * self.done // self._total
            elapsed = time.perf_counter() - self._start
            self._stream.write(f"\r{self._label} [{'#' * filled}{'.' * (width - filled)}] "
                               f"{self.done}/{self._total} {elapsed:5.1f} s {note}\x1b[K")
            if self.done >= self._total:
                self._stream.write("\n")
            self._stream.flush()

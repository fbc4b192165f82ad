"""A progress bar on the terminal for long runs; silent when stderr is not a terminal."""

import sys
import time


__all__ = ["Progress"]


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

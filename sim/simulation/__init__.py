"""The simulation library: the Amaranth and Verilator backends, the output stream, and the
comparison with the golden model, pixel for pixel and cycle for cycle. No command line, no
terminal output: progress is a callback."""

from .compare import Comparison, Expected, compare, expected_stream, frames_from_stream
from .run import BACKENDS, DEFAULT_BACKEND, SimResult, simulate, simulate_program
from .stream import Stream, unpack


__all__ = ["BACKENDS", "DEFAULT_BACKEND", "SimResult", "simulate", "simulate_program",
           "Comparison", "Expected", "compare", "expected_stream", "frames_from_stream",
           "Stream", "unpack"]

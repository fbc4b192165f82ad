"""Run frames on a simulator backend and compare them with the golden model."""

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from golden.fixed import decode
from golden.scene import BUDGET_NS
from golden.shading import COLOUR_FIELDS

from ..host import program_for
from .compare import compare, expected_stream, frames_from_stream
from .stream import unpack


__all__ = ["BACKENDS", "DEFAULT_BACKEND", "SimResult", "simulate", "simulate_program"]


def _amaranth(processor, program, **kwargs):
    from .amaranth_backend import run_amaranth
    return run_amaranth(processor, program, **kwargs)


def _verilator(processor, program, **kwargs):
    from .verilator_backend import run_verilator
    return run_verilator(processor, program, **kwargs)


#: Backend name -> function(processor, program, reset_at=, vcd=, vcd_window=) -> (words,
#: seconds).
BACKENDS = {"amaranth": _amaranth, "verilator": _verilator}
DEFAULT_BACKEND = "verilator"


@dataclass
class SimResult:
    report: dict
    comparison: object
    frames: list          # decoded golden.frame.Frame per frame the hardware completed
    stream: dict          # unpacked output fields per cycle
    images: list          # with a colour stage, the RGB (height, width, 3) uint8 of each frame


def simulate(processor, scenes, backend=DEFAULT_BACKEND, vcd=None, vcd_window=None,
             progress=None):
    """Draw ``scenes`` (one frame each, ``sim.host.program_for``) on ``backend`` and compare
    with the golden model: :func:`simulate_program` of that program. ``processor`` is the
    design's configuration, a ``hdl.processor.ProcessorConfig`` or ``hdl.link.SerialConfig``;
    the backend builds the hardware from it when it is not cached."""
    return simulate_program(processor, program_for(processor, scenes), backend, vcd,
                            vcd_window, progress)


def simulate_program(processor, program, backend=DEFAULT_BACKEND, vcd=None, vcd_window=None,
                     progress=None, drive=None):
    """Replay the host's ``program`` on ``backend`` and compare with the golden model.

    The golden model computes its frames while the backend runs, in a thread of its own: the
    Verilator backend waits on its harness, a process of its own, so the two share no core.
    ``progress(done, total)`` is called as the golden model finishes each frame. ``drive`` is
    the program the backend replays instead, if it differs: a serial core's rx pin
    (``sim.host.serial_program``), whose register-port ``program`` the golden model draws."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        running = pool.submit(BACKENDS[backend], processor, drive or program, vcd=vcd,
                              vcd_window=vcd_window)
        start = time.perf_counter()
        expected = expected_stream(program, processor.formats, processor.latency,
                                   progress=progress, texture=processor.texture,
                                   video_latency=processor.video_latency, taps=processor.taps)
        golden_seconds = time.perf_counter() - start
        words, seconds = running.result()
    start = time.perf_counter()
    stream = unpack(words, processor.output_layout)
    comparison = compare(stream, program, processor.formats, processor.latency,
                         expected=expected)
    compare_seconds = time.perf_counter() - start
    drawn = frames_from_stream(stream, program.timing, program.clocks_per_pixel)
    frames = [decode(raw, processor.formats, len(program.sets[0].kinds)) for raw in drawn]
    images = [np.stack([raw[name] for name in COLOUR_FIELDS], axis=-1).astype(np.uint8)
              for raw in drawn] if processor.texture is not None else []
    timing = program.timing
    report = {
        "backend": backend,
        "frames": len(expected.cycles),
        "width": timing.width,
        "height": timing.height,
        "pixels_checked": comparison.pixels_checked,
        "mismatches": comparison.mismatches,
        "cycles": program.cycles,
        "clocks_per_pixel": program.clocks_per_pixel,
        "latency_cycles": processor.latency,
        "latency_ns": processor.latency * timing.period_ns / program.clocks_per_pixel,
        "pixel_period_ns": timing.period_ns,
        "clock_period_ns": timing.period_ns / program.clocks_per_pixel,
        "budget_ns": BUDGET_NS,
        "sim_seconds": seconds,
        "cycles_per_second": program.cycles / seconds if seconds > 0 else None,
        "golden_seconds": golden_seconds,
        "compare_seconds": compare_seconds,
        "first_mismatches": comparison.first,
    }
    return SimResult(report, comparison, frames, stream, images)

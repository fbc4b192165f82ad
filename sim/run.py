"""``cpproc sim``: run frames on a simulator backend, compare them with the golden model, and
write the frame, the difference map and the report."""

import json
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from golden.fixed import decode
from golden.scene import BUDGET_NS

from .compare import compare, expected_stream, frames_from_stream
from .host import program_for
from .progress import Progress
from .render import render, render_diff, save_png
from .stream import unpack


__all__ = ["BACKENDS", "SimResult", "simulate", "write_outputs"]


def _amaranth(processor, program, **kwargs):
    from .amaranth_backend import run_amaranth
    return run_amaranth(processor, program, **kwargs)


def _verilator(processor, program, **kwargs):
    from .verilator_backend import run_verilator
    return run_verilator(processor, program, **kwargs)


#: Backend name -> function(processor, program, vcd=, vcd_window=) -> (words, seconds).
BACKENDS = {"amaranth": _amaranth, "verilator": _verilator}
DEFAULT_BACKEND = "verilator"


@dataclass
class SimResult:
    report: dict
    comparison: object
    frames: list          # decoded golden.frame.Frame per frame the hardware completed
    stream: dict          # unpacked output fields per cycle


def simulate(processor, scenes, backend="amaranth", vcd=None, vcd_window=None):
    """Draw ``scenes`` (one frame each) on ``backend`` and compare with the golden model.

    The golden model computes its frames while the backend runs, in a thread of its own: the
    Verilator backend waits on its harness, a process of its own, so the two share no core."""
    program = program_for(processor, scenes)
    with ThreadPoolExecutor(max_workers=1) as pool:
        running = pool.submit(BACKENDS[backend], processor, program, vcd=vcd,
                              vcd_window=vcd_window)
        start = time.perf_counter()
        expected = expected_stream(program, processor.formats, processor.latency,
                                   progress=Progress(len(scenes), "golden model"))
        golden_seconds = time.perf_counter() - start
        words, seconds = running.result()
    start = time.perf_counter()
    stream = unpack(words, processor.out.shape())
    comparison = compare(stream, program, processor.formats, processor.latency,
                         expected=expected)
    compare_seconds = time.perf_counter() - start
    frames = [decode(raw, processor.formats)
              for raw in frames_from_stream(stream, program.timing)]
    timing = program.timing
    report = {
        "backend": backend,
        "frames": len(scenes),
        "width": timing.width,
        "height": timing.height,
        "pixels_checked": comparison.pixels_checked,
        "mismatches": comparison.mismatches,
        "cycles": program.cycles,
        "latency_cycles": processor.latency,
        "latency_ns": processor.latency * timing.period_ns,
        "clock_period_ns": timing.period_ns,
        "budget_ns": BUDGET_NS,
        "sim_seconds": seconds,
        "cycles_per_second": program.cycles / seconds if seconds > 0 else None,
        "golden_seconds": golden_seconds,
        "compare_seconds": compare_seconds,
        "first_mismatches": comparison.first,
    }
    return SimResult(report, comparison, frames, stream)


def write_outputs(result, scene, out_dir):
    """DIR/frame.npz and frame.png (the last frame the hardware completed, if it completed
    one; stale ones are removed), diff.png and report.json. Returns the names written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name in ("frame.npz", "frame.png"):
        (out_dir / name).unlink(missing_ok=True)
    if result.frames:
        frame = result.frames[-1]
        frame.save(out_dir / "frame.npz")
        save_png(render(frame, scene.eye_position()), out_dir / "frame.png")
        written += ["frame.npz", "frame.png"]
    mismatch = np.any(result.comparison.mismatch_map, axis=0)
    save_png(render_diff(mismatch), out_dir / "diff.png")
    (out_dir / "report.json").write_text(json.dumps(result.report, indent=2) + "\n")
    return written + ["diff.png", "report.json"]


def summary(report):
    r = report
    verdict = "PASS" if r["mismatches"] == 0 else "FAIL"
    lines = [
        f"{verdict}: {r['pixels_checked']} pixels in {r['frames']} frame(s) of "
        f"{r['width']}x{r['height']} checked against the golden model, "
        f"{r['mismatches']} mismatches",
        f"latency {r['latency_cycles']} cycles = {r['latency_ns']:.1f} ns; pixel period "
        f"{r['clock_period_ns']:.2f} ns of the {r['budget_ns']:g} ns budget",
        f"{r['cycles']} cycles simulated by {r['backend']} in {r['sim_seconds']:.2f} s "
        f"({r['cycles_per_second']:,.0f} cycles/s); golden model computed beside it in "
        f"{r['golden_seconds']:.2f} s, compared in {r['compare_seconds']:.2f} s",
    ]
    for m in r["first_mismatches"][:10]:
        lines.append(f"  mismatch at cycle {m['cycle']} (frame {m['frame']}, row {m['row']}, "
                     f"col {m['col']}): {m['field']} = {m['got']}, expected {m['expected']}")
    return "\n".join(lines)

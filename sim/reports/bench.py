"""``make bench``: measure speed and write docs/benchmarks.md.

Each benchmark returns rows of (measure, value, target, verdict). Times are the best of several
runs, so that a busy moment of the machine does not count against the design.
"""

import argparse
import contextlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from golden.fixed import trace_fixed
from golden.formats import Formats
from golden.reference import trace_float
from golden.scene import default_scene

from ..machine import machine


def best_time(fn, repeat=5):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def verdict(value, target, lower_is_better=True):
    ok = value <= target if lower_is_better else value >= target
    if ok:
        return "met"
    ratio = value / target if lower_is_better else target / value
    return f"missed by {ratio:.2f}x"


def bench_golden():
    scene = default_scene()
    formats = Formats()
    pixels = scene.width_px * scene.height_px
    t_float = best_time(lambda: trace_float(scene))
    t_fixed = best_time(lambda: trace_fixed(scene, formats))
    return [
        ("float reference, 640x480 frame", f"{t_float * 1000:.1f} ms "
                                           f"({pixels / t_float / 1e6:.1f} Mpixel/s)", "", ""),
        ("fixed-point model, 640x480 frame", f"{t_fixed * 1000:.1f} ms "
                                             f"({pixels / t_fixed / 1e6:.1f} Mpixel/s)",
         "< 200 ms", verdict(t_fixed, 0.2)),
    ]


def _scene(width, height, mode=None):
    """The default scene's geometry on another raster: the pitch scaled so the field of view
    stays the same; a named mode, or a small frame with a little blanking."""
    import tomllib
    from golden.scene import DEFAULT_SCENE_TOML, parse_scene, resized
    doc = resized(tomllib.loads(DEFAULT_SCENE_TOML), width, height, mode)
    return parse_scene(doc, f"<{width}x{height}>")


def bench_backends():
    """Cycles per second of both backends on the same design."""
    from hdl.processor import ProcessorConfig
    from ..host import program_for
    from ..simulation.amaranth_backend import run_amaranth
    from ..simulation.verilator_backend import run_verilator
    processor = ProcessorConfig()
    small = program_for(processor, [_scene(64, 48)] * 2)
    full = program_for(processor, [_scene(640, 480, "640x480@60")])
    amaranth = small.cycles / run_amaranth(processor, small)[1]
    run_verilator(processor, full)                   # builds, if it is not cached
    verilator = full.cycles / min(run_verilator(processor, full)[1] for _ in range(5))
    return [
        (f"amaranth backend, 2 frames of 64x48 ({small.cycles:,} cycles)",
         f"{amaranth:,.0f} cycles/s", "", ""),
        (f"verilator backend, a 640x480 frame ({full.cycles:,} cycles), with the capture",
         f"{verilator:,.0f} cycles/s", ">= 5,000,000 cycles/s", verdict(verilator, 5e6, False)),
        ("ratio verilator / amaranth", f"{verilator / amaranth:,.0f}x", "", ""),
    ]


def _cpproc_sim(out):
    """Seconds for ``cpproc sim`` of the default scene as a separate process, start to exit."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sim.app.cli", "sim", "--out", str(out)], check=True,
                   capture_output=True, cwd=Path(__file__).resolve().parents[2])
    return time.perf_counter() - start


def bench_command():
    """``cpproc sim`` on the default scene, the way a user runs it: cold (the Verilator build
    included, its cache entry moved aside for the run) and warm (the build cached)."""
    import shutil
    from hdl.processor import ProcessorConfig
    from ..simulation.verilator_backend import BUILD_ROOT, build_key
    entry = BUILD_ROOT / build_key(ProcessorConfig())
    with tempfile.TemporaryDirectory() as tmp:
        aside = Path(tmp) / "aside"
        if entry.exists():
            shutil.move(entry, aside)
        try:
            cold = _cpproc_sim(Path(tmp) / "cold")
        finally:
            if aside.exists():
                shutil.rmtree(entry, ignore_errors=True)
                shutil.move(aside, entry)
        warm = min(_cpproc_sim(Path(tmp) / "warm") for _ in range(5))
    return [("cpproc sim, default scene, cold (Verilog, Verilator build, run, check)",
             f"{cold:.1f} s", "", ""),
            ("cpproc sim, default scene, warm (build cached)", f"{warm:.2f} s", "< 1.0 s",
             verdict(warm, 1.0))]


@contextlib.contextmanager
def _cache_of_its_own():
    """The Verilator backend builds into an empty cache of its own while inside."""
    from ..simulation import verilator_backend
    with tempfile.TemporaryDirectory() as cache:
        saved = verilator_backend.BUILD_ROOT
        verilator_backend.BUILD_ROOT = Path(cache)
        try:
            yield
        finally:
            verilator_backend.BUILD_ROOT = saved


def _cold_build(processor):
    """Seconds to build ``processor``'s harness: Verilog, verilate, compile."""
    from ..simulation import verilator_backend
    start = time.perf_counter()
    verilator_backend.verilator_build(processor)
    return time.perf_counter() - start


def bench_end_to_end():
    """``cpproc sim`` without the build: simulation and capture, then the comparison."""
    from hdl.processor import ProcessorConfig
    from ..simulation import simulate
    processor = ProcessorConfig()
    rows = []
    for (width, height, mode), target in (((640, 480, "640x480@60"), 0.2),
                                          ((1920, 1080, "1920x1080@60"), 1.0)):
        scene = _scene(width, height, mode)
        simulate(processor, [scene], backend="verilator")
        runs = []
        for _ in range(3):
            start = time.perf_counter()
            result = simulate(processor, [scene], backend="verilator")
            runs.append((time.perf_counter() - start, result.report))
        wall, r = min(runs, key=lambda run: run[0])
        assert r["mismatches"] == 0
        rows += [
            (f"{width}x{height}: simulation and capture ({r['cycles']:,} cycles)",
             f"{r['sim_seconds']:.3f} s", f"< {target:g} s", verdict(r["sim_seconds"], target)),
            (f"{width}x{height}: golden model, beside the simulation",
             f"{r['golden_seconds']:.3f} s", "", ""),
            (f"{width}x{height}: comparison of the two", f"{r['compare_seconds']:.3f} s", "", ""),
            (f"{width}x{height}: all three, wall time", f"{wall:.3f} s", "", ""),
        ]
    with _cache_of_its_own():
        build = _cold_build(processor)
    rows.append(("Verilator build (Verilog generation, verilate, C++ compile), cold",
                 f"{build:.1f} s", "", ""))
    return rows


def bench_fly(frames=60):
    """``cpproc fly`` of 640x480 frames, every one checked, as a separate process: its frames
    per second, start to exit, the animation included."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "sim.app.cli", "fly", "--frames", str(frames),
                        "--out", str(Path(tmp) / "fly.gif")], check=True, capture_output=True,
                       cwd=Path(__file__).resolve().parents[2])
        seconds = time.perf_counter() - start
    return [(f"cpproc fly --frames {frames}, 640x480, every frame checked", f"{seconds:.1f} s",
             "", ""),
            ("  frames per second", f"{frames / seconds:.1f}", "", "")]


def bench_objects():
    """The airfield (scenes/airfield.toml) on the processor ``cpproc sim`` builds for it: the
    ground's two surface units and four object units of 3, 3, 3 and 5 slabs."""
    from golden.scene import load_scene
    from hdl.processor import ProcessorConfig
    from ..host import program_for
    from ..simulation.verilator_backend import run_verilator
    scene = load_scene(Path(__file__).resolve().parents[2] / "scenes" / "airfield.toml")
    processor = ProcessorConfig(Formats(), surfaces=2, objects=4, slabs=(3, 3, 3, 5),
                                object_horizontal=True)
    t_fixed = best_time(lambda: trace_fixed(scene, Formats()))
    program = program_for(processor, [scene])
    with _cache_of_its_own():
        build = _cold_build(processor)
        rate = program.cycles / min(run_verilator(processor, program)[1] for _ in range(3))
    return [("fixed-point model, the airfield's 640x480 frame", f"{t_fixed * 1000:.1f} ms", "",
             ""),
            (f"verilator backend, the airfield's frame ({program.cycles:,} cycles)",
             f"{rate:,.0f} cycles/s", "", ""),
            ("Verilator build of the airfield's processor, cold", f"{build:.1f} s", "", "")]


BENCHMARKS = [("Golden models", bench_golden), ("Simulator backends", bench_backends),
              ("Objects: the airfield", bench_objects),
              ("cpproc sim, end to end", bench_end_to_end),
              ("cpproc sim as a user runs it", bench_command),
              ("cpproc fly as a user runs it", bench_fly)]


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sim.reports.bench", description=__doc__)
    parser.add_argument("--out", default="docs/benchmarks.md", help="Markdown file to write")
    args = parser.parse_args(argv)
    lines = ["# Benchmarks", "", f"Written by `make bench` on {time.strftime('%Y-%m-%d')}.",
             f"Machine: {machine()}.", ""]
    for title, bench in BENCHMARKS:
        print(f"{title} ...", file=sys.stderr)
        lines += [f"## {title}", "", "| measure | value | target | verdict |",
                  "|---|---|---|---|"]
        lines += [f"| {' | '.join(row)} |" for row in bench()]
        lines.append("")
    lines.append("Why the Verilator backend misses its target, and what was tried: "
                 "docs/ARCHITECTURE.md, *Simulation speed*.")
    text = "\n".join(lines)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

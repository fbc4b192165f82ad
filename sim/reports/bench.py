"""``make bench``: measure speed and write docs/benchmarks.md.

Every measure of hardware is of a processor as ``cpproc`` builds it
(``hdl.processor.processor_for``), named in the document's first table with its configuration
and latency. Each benchmark yields rows of (measure, value, target, verdict), and the name and
elapsed time of each goes to stderr as it is measured. Times are the best of several runs, so
that a busy moment of the machine does not count against the design; a cold ``cpproc sim``,
a ``cpproc fly`` and a cold build, which take tens of seconds or more, are timed once.
"""

import argparse
import contextlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from golden.fixed import trace_fixed, trace_fixed_raw
from golden.reference import trace_float
from golden.scene import default_scene, load_scene

from ..machine import machine


ROOT = Path(__file__).resolve().parents[2]
#: The scenes whose golden models are timed: the default scene, then scenes/NAME.toml.
GOLDEN_SCENES = ("default", "approach", "airfield", "valley", "cruise")
#: The serial core's bridge, as tests/test_serial.py drives it.
SERIAL = dict(divisor=4, timeout=200, max_writes=64)
#: Frames of ``cpproc fly``'s runs, and the processors (:func:`designs`) they are run on.
FLY_FRAMES = 60
FLY_DESIGNS = ("default", "airfield")
#: The clocks a pixel of the processors measured beside those of one: the N the ULX3S-85F's
#: build of the airfield takes (``sim.fpga.fit``).
CLOCKS_PER_PIXEL = 4


def best_time(fn, repeat=5):
    """The shortest of ``repeat`` calls of ``fn``, in seconds."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def verdict(value, target, lower_is_better=True):
    """"met", or by what factor ``value`` misses ``target``."""
    ok = value <= target if lower_is_better else value >= target
    if ok:
        return "met"
    ratio = value / target if lower_is_better else target / value
    return f"missed by {ratio:.2f}x"


def scene_named(name):
    """The built-in default scene for ``"default"``, else scenes/NAME.toml."""
    return default_scene() if name == "default" else load_scene(ROOT / "scenes" / f"{name}.toml")


def _scene_path(name):
    """``cpproc``'s SCENE argument for the scene ``name``: none for the default scene."""
    return [] if name == "default" else [str(ROOT / "scenes" / f"{name}.toml")]


@dataclass(frozen=True)
class Design:
    """A processor measured.

    Members
    -------
    name : str
        Its name in the tables.
    scene_name : str
        The scene it is built for and draws (:func:`scene_named`).
    scene : golden.scene.Scene
    config : hdl.processor.ProcessorConfig or hdl.link.SerialConfig
    """
    name: str
    scene_name: str
    scene: object
    config: object

    @property
    def serial(self):
        """Whether it is a serial core, its registers sent to its rx pin."""
        return "rx" in self.config.signature.members


def designs():
    """The processors measured: the default scene's, with its colour stage and with DVI too;
    the airfield's, with its object units; cruise's, with its sphere unit; the serial core
    around the default scene's processor with DVI; and the default scene's and the airfield's
    at :data:`CLOCKS_PER_PIXEL` clocks a pixel."""
    from hdl.link import SerialConfig
    from hdl.processor import processor_for
    default, airfield, cruise = (scene_named(n) for n in ("default", "airfield", "cruise"))
    dvi = processor_for(default, video="dvi")
    n = CLOCKS_PER_PIXEL
    return [Design("default", "default", default, processor_for(default)),
            Design("default, DVI", "default", default, dvi),
            Design("airfield", "airfield", airfield, processor_for(airfield)),
            Design("cruise", "cruise", cruise, processor_for(cruise)),
            Design("serial core", "default", default, SerialConfig(dvi, **SERIAL)),
            Design(f"default, N = {n}", "default", default,
                   processor_for(default, clocks_per_pixel=n)),
            Design(f"airfield, N = {n}", "airfield", airfield,
                   processor_for(airfield, clocks_per_pixel=n))]


def design_named(designs, name):
    """The design of ``designs`` called ``name``."""
    return next(design for design in designs if design.name == name)


def describe(design):
    """A row of the table of processors: name, scene, configuration, latency."""
    config = design.config
    colour = "" if config.texture is None else \
        f", colour stage with the texture `{config.texture.source}`"
    latency = f"{config.latency} cycles"
    if config.video_latency is not None:
        latency += f", TMDS {config.video_latency} more"
    return (design.name, design.scene_name, f"`{config!r}`{colour}", latency)


def bench_processors(designs):
    """The table of the processors the other tables name."""
    yield from (describe(design) for design in designs)


def _golden_models(scene):
    """(model, the frame with its colours, its geometry alone) of ``scene``: the float
    reference and the fixed-point model, each a function drawing one frame. With its colours
    the fixed-point model is what ``cpproc sim`` checks the hardware against, the colour stage
    of ``processor_for(scene)`` included; alone, ``cpproc golden``'s."""
    from golden.render import render_float
    from hdl.processor import processor_for
    from ..host import frame_registers_for
    processor = processor_for(scene)
    rows, cols = np.arange(scene.height_px), np.arange(scene.width_px)

    def fixed():
        regs = frame_registers_for(processor, scene)
        trace_fixed_raw(regs, processor.formats, rows, cols, processor.texture, processor.taps)

    return [("float reference", lambda: render_float(scene), lambda: trace_float(scene)),
            ("fixed-point model", fixed, lambda: trace_fixed(scene, processor.formats))]


def bench_golden(designs):
    """The golden models, a frame of each scene."""
    targets = {"default": 0.2, "airfield": 0.3}
    for name in GOLDEN_SCENES:
        scene = scene_named(name)
        pixels = scene.width_px * scene.height_px
        for model, coloured, geometry in _golden_models(scene):
            seconds, alone = best_time(coloured), best_time(geometry)
            target = targets.get(name) if model == "fixed-point model" else None
            yield (f"{model}, {name}, a {scene.width_px}x{scene.height_px} frame with its "
                   f"colours",
                   f"{seconds * 1000:.1f} ms ({pixels / seconds / 1e6:.2f} Mpixel/s); "
                   f"geometry alone {alone * 1000:.1f} ms",
                   "" if target is None else f"< {target * 1000:g} ms",
                   "" if target is None else verdict(seconds, target))


def _scene(width, height, mode=None):
    """The default scene's geometry on another raster: the pitch scaled so the field of view
    stays the same; a named mode, or a small frame with a little blanking."""
    import tomllib
    from golden.scene import DEFAULT_SCENE_TOML, parse_scene, resized
    doc = resized(tomllib.loads(DEFAULT_SCENE_TOML), width, height, mode)
    return parse_scene(doc, f"<{width}x{height}>")


def _program(design):
    """The program of a frame of ``design``'s scene: its register port's, or a serial core's
    rx pin's."""
    from ..host import program_for, serial_program
    if design.serial:
        return serial_program(design.config, [design.scene]).rx
    return program_for(design.config, [design.scene])


def bench_backends(designs):
    """Both backends on the default scene's processor, and the Verilator backend on each
    processor: cycles and active pixels a second, the capture of every cycle's output
    included, the build not."""
    from ..host import program_for
    from ..simulation.amaranth_backend import run_amaranth
    from ..simulation.verilator_backend import run_verilator, verilator_build
    default = design_named(designs, "default").config
    small = program_for(default, [_scene(64, 48)] * 2)
    amaranth = small.cycles / run_amaranth(default, small)[1]
    yield (f"amaranth backend, default, 2 frames of 64x48 ({small.cycles:,} cycles)",
           f"{amaranth:,.0f} cycles/s", "", "")
    targets = {"default": 2e6, "airfield": 0.5e6}
    # At N clocks a pixel, the target is the same scene's pixels a second at one.
    pixel_rates = {}
    for design in designs:
        program = _program(design)
        verilator_build(design.config)
        seconds = min(run_verilator(design.config, program)[1] for _ in range(5))
        rate = program.cycles / seconds
        pixels = program.timing.width * program.timing.height / seconds
        measure = (f"verilator backend, {design.name}, a {program.timing.width}x"
                   f"{program.timing.height} frame ({program.cycles:,} cycles)",
                   f"{rate:,.0f} cycles/s, {pixels:,.0f} pixels/s")
        if design.config.clocks_per_pixel > 1:
            at_one = pixel_rates[design.scene_name]
            yield (*measure, f">= {at_one:,.0f} pixels/s (N = 1)",
                   verdict(pixels, at_one, lower_is_better=False))
            continue
        pixel_rates.setdefault(design.scene_name, pixels)
        target = targets.get(design.name)
        yield (*measure, "" if target is None else f">= {target:,.0f} cycles/s",
               "" if target is None else verdict(rate, target, lower_is_better=False))
        if design.name == "default":
            yield ("ratio verilator / amaranth, default", f"{rate / amaranth:,.0f}x", "", "")


def bench_end_to_end(designs):
    """``cpproc sim``'s work on the default scene's processor without the build: simulation
    and capture, the golden model beside it, then the comparison."""
    from ..simulation import simulate
    processor = design_named(designs, "default").config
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
        yield (f"{width}x{height}: simulation and capture ({r['cycles']:,} cycles)",
               f"{r['sim_seconds']:.3f} s", f"< {target:g} s", verdict(r["sim_seconds"], target))
        yield (f"{width}x{height}: golden model, beside the simulation",
               f"{r['golden_seconds']:.3f} s", "", "")
        yield (f"{width}x{height}: comparison of the two", f"{r['compare_seconds']:.3f} s", "",
               "")
        yield f"{width}x{height}: all three, wall time", f"{wall:.3f} s", "", ""


def _cpproc(*arguments):
    """Seconds for ``cpproc ARGUMENTS`` as a separate process, start to exit, with Python's
    bytecode cache on, as a user's is: PYTHONDONTWRITEBYTECODE, which some CI images set, would
    have it compile every module from source on every run (0.1 s of a warm ``cpproc sim``)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "sim.app.cli", *arguments],
                            capture_output=True, text=True, cwd=ROOT, env=env)
    seconds = time.perf_counter() - start
    if result.returncode != 0:
        raise RuntimeError(f"cpproc {' '.join(arguments)} failed (exit status "
                           f"{result.returncode}):\n{result.stdout}{result.stderr}")
    return seconds


@contextlib.contextmanager
def moved_aside(*paths):
    """Each of ``paths`` that exists moved away while inside, and put back after, whatever
    was made in its place meanwhile removed."""
    with tempfile.TemporaryDirectory() as tmp:
        aside = [(path, Path(tmp) / str(i)) for i, path in enumerate(paths)]
        moved = []
        try:
            for path, place in aside:
                if path.exists():
                    shutil.move(path, place)
                    moved.append((path, place))
            yield
        finally:
            for path, place in moved:
                shutil.rmtree(path, ignore_errors=True)
                shutil.move(place, path)


def bench_command(designs):
    """``cpproc sim`` on the default scene, the way a user runs it: cold (its Verilator build
    and the PSNR's cached reference moved aside for the run, so both are made) and warm (both
    cached)."""
    from ..app.outputs import REFERENCE_CACHE
    from ..simulation.verilator_backend import BUILD_ROOT, build_key
    entry = BUILD_ROOT / build_key(design_named(designs, "default").config)
    with tempfile.TemporaryDirectory() as tmp:
        with moved_aside(entry, REFERENCE_CACHE):
            cold = _cpproc("sim", "--out", str(Path(tmp) / "cold"))
        yield ("cpproc sim, default, cold (Verilog, Verilator build, run, check, the PSNR's "
               "reference)", f"{cold:.1f} s", "", "")
        # The best of five: a first run that fills a cache the cold one's put back lacked
        # does not count.
        warm = min(_cpproc("sim", "--out", str(Path(tmp) / "warm")) for _ in range(5))
        yield ("cpproc sim, default, warm (build and reference cached)", f"{warm:.2f} s",
               "< 1.0 s", verdict(warm, 1.0))


def bench_fly(designs):
    """``cpproc fly`` of the default scene and of the airfield, every frame checked, as a
    separate process, start to exit, the animation included; the Verilator build cached."""
    from ..simulation.verilator_backend import verilator_build
    with tempfile.TemporaryDirectory() as tmp:
        for design in (design_named(designs, name) for name in FLY_DESIGNS):
            verilator_build(design.config)
            seconds = _cpproc("fly", *_scene_path(design.scene_name), "--frames",
                              str(FLY_FRAMES), "--out", str(Path(tmp) / "fly.gif"))
            size = f"{design.scene.width_px}x{design.scene.height_px}"
            yield (f"cpproc fly --frames {FLY_FRAMES}, {design.name}, {size}",
                   f"{seconds:.1f} s, {FLY_FRAMES / seconds:.2f} frames/s", "", "")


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


def bench_builds(designs):
    """Each processor's Verilator build from nothing, in a cache of its own: Verilog
    generation, verilate, C++ compile."""
    from ..simulation import verilator_backend
    for design in designs:
        with _cache_of_its_own():
            start = time.perf_counter()
            verilator_backend.verilator_build(design.config)
            seconds = time.perf_counter() - start
        yield f"Verilator build, {design.name}, cold", f"{seconds:.1f} s", "", ""


#: (title, header, benchmark): each benchmark takes the :func:`designs` and yields rows.
BENCHMARKS = [
    ("Processors measured", ("processor", "scene", "configuration", "latency"),
     bench_processors),
    ("Golden models", None, bench_golden),
    ("Simulator backends", None, bench_backends),
    ("cpproc sim, end to end, default", None, bench_end_to_end),
    ("cpproc sim as a user runs it", None, bench_command),
    ("cpproc fly as a user runs it", None, bench_fly),
    ("Verilator builds", None, bench_builds),
]
HEADER = ("measure", "value", "target", "verdict")


def table(header, rows):
    """Markdown lines of a table of ``rows`` under ``header``."""
    return [f"| {' | '.join(header)} |", f"|{'---|' * len(header)}",
            *(f"| {' | '.join(row)} |" for row in rows)]


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sim.reports.bench", description=__doc__)
    parser.add_argument("--out", default="docs/benchmarks.md", help="Markdown file to write")
    args = parser.parse_args(argv)
    lines = ["# Benchmarks", "", f"Written by `make bench` on {time.strftime('%Y-%m-%d')}.",
             f"Machine: {machine()}.", ""]
    measured = designs()
    for title, header, bench in BENCHMARKS:
        print(f"{title} ...", file=sys.stderr)
        start = last = time.perf_counter()
        rows = []
        for row in bench(measured):
            now = time.perf_counter()
            print(f"  {row[0]}: {row[1]} ({now - last:.1f} s)", file=sys.stderr)
            rows.append(row)
            last = now
        print(f"{title}: {time.perf_counter() - start:.1f} s", file=sys.stderr)
        lines += [f"## {title}", "", *table(header or HEADER, rows), ""]
    lines.append("What limits the Verilator backend's speed, and what was tried: "
                 "docs/ARCHITECTURE.md, *Simulation speed*.")
    text = "\n".join(lines)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

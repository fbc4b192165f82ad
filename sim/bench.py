"""``make bench``: measure speed and write docs/benchmarks.md.

Each benchmark returns rows of (measure, value, target, verdict). Times are the best of several
runs, so that a busy moment of the machine does not count against the design.
"""

import argparse
import os
import platform
import sys
import time
from pathlib import Path

from golden.fixed import trace_fixed
from golden.formats import Formats
from golden.reference import trace_float
from golden.scene import default_scene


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


BENCHMARKS = [("Golden models", bench_golden)]


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}")


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sim.bench", description=__doc__)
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
    text = "\n".join(lines)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``make synth``: every target, every specialized form and a sweep of the formats, placed and
routed, written to docs/synthesis.md, docs/widths.md and docs/widths.png.

Run as ``python -m sim.fpga.sweep``; two flows run at a time, one per core.
"""

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path

from golden.accuracy import measure, random_scenes
from golden.bound import RULE_PX
from golden.formats import Formats
from golden.scene import default_scene
from hdl.processor import ProcessorConfig

from ..machine import machine
from .synth import BUDGET_MHZ, TARGETS, synthesize


#: Specialized forms of the paper's claim, all on ECP5-85k.
FORMS = {
    "canonical": {},
    "first column per frame": dict(rotation="first_column"),
    "incremental": dict(rotation="incremental"),
    "horizontal units (G = V_y)": dict(horizontal=2),
    "incremental + horizontal units": dict(rotation="incremental", horizontal=2),
    "a sphere unit and a plane unit": dict(spheres=1),
}

#: Objects on the ground (ECP5-85k): one ground plane unit, then object units; the slab counts
#: give the cost of a slab, two faces, and the last is the example configuration of issue 12.
OBJECTS = {
    "the ground alone": dict(surfaces=1),
    "+ an object of 1 slab": dict(surfaces=1, objects=1, slabs=1),
    "+ an object of 2 slabs": dict(surfaces=1, objects=1, slabs=2),
    "+ a box (3 slabs, the top horizontal)": dict(surfaces=1, objects=1, slabs=3,
                                                 object_horizontal=True),
    "+ 2 boxes and a runway (3 x 3 slabs, horizontal)": dict(surfaces=1, objects=3, slabs=3,
                                                            object_horizontal=True),
}


def sweep_points():
    """Points of the formats sweep: the defaults, bits off each fraction, and coarser and finer
    overall, as Formats keyword arguments by name."""
    base = asdict(Formats())
    points = {"default": base}
    for name, delta in (("coef_frac", -2), ("view_frac", -2), ("vg_frac", -2),
                        ("pos_frac", -4)):
        points[f"{name} {base[name] + delta}"] = {**base, name: base[name] + delta}
    # V_g cannot be finer: lambda·V_g already takes the 63 bits the golden model holds exactly.
    points["finer (24/29/22/24)"] = {**base, "coef_frac": 24, "view_frac": 29, "g_frac": 24}
    for kwargs in points.values():
        Formats(**kwargs)           # an impossible point fails here, before any flow runs
    return points


def worst_error(formats):
    scenes = [default_scene()] + list(random_scenes(50))
    rows = [measure(s, formats) for s in scenes]
    return max(r.max_px for r in rows), all(r.ok for r in rows)


def _run(job):
    """One flow, in a process of its own: Amaranth's conversion is not made for threads."""
    key, target, processor_kwargs, formats_kwargs, out, pixel_clock = job
    processor = ProcessorConfig(Formats(**formats_kwargs), **processor_kwargs).build()
    # The targets' reports where `cpproc synth` puts them; the others beside them.
    directory = out / (key[1] if key[0] == "target" else
                       "-".join(key).replace(" ", "_").replace("/", "_").replace("=", ""))
    print(f"synthesizing {key[1]} ({target}) ...", file=sys.stderr, flush=True)
    report = synthesize(processor, target, TARGETS[target].default_freq_mhz, directory,
                        pixel_clock_mhz=pixel_clock)
    print(f"  {key[1]}: Fmax {report['fmax_mhz']}, {report['seconds']['total']:.0f} s",
          file=sys.stderr, flush=True)
    return key, report


def _row(report):
    c = report["cells"]
    fmax = f"{report['fmax_mhz']:.1f}" if report["fmax_mhz"] else "-"
    if report.get("mapper", "abc9") != "abc9" and report["target"].startswith("ecp5"):
        fmax += " (abc)"
    fits = "yes" if report["fits"] else "no: " + (", ".join(
        f"{o['resource']} {o['used']}/{o['available']}" for o in report["overused"])
        or f"not placed ({report['error']})")
    return c, fmax, fits


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sim.fpga.sweep", description=__doc__)
    parser.add_argument("--out", default="build/synth", help="build directory")
    parser.add_argument("--docs", default="docs", help="where the Markdown and plot go")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    out = Path(args.out)
    pixel_clock = default_scene().timing.pixel_clock_mhz
    started = time.time()

    # (kind, name) -> (target, Processor keyword arguments, Formats keyword arguments)
    jobs = {("target", target): (target, {}, {}) for target in TARGETS}
    for name, kwargs in FORMS.items():
        if kwargs:
            jobs[("form", name)] = ("ecp5-85k", kwargs, {})
    for name, kwargs in OBJECTS.items():
        jobs[("objects", name)] = ("ecp5-85k", kwargs, {})
    points = sweep_points()
    widths = {("width", name): ("ecp5-85k", {}, kwargs) for name, kwargs in points.items()
              if name != "default"}
    docs = Path(args.docs)
    # docs/synthesis.md first, then the formats sweep for docs/widths.md.
    with ProcessPoolExecutor(args.jobs) as pool:
        reports = dict(pool.map(_run, [(key, *job, out, pixel_clock)
                                       for key, job in jobs.items()]))
        _write_synthesis(reports, docs, pixel_clock)
        print(f"wrote {docs / 'synthesis.md'}", file=sys.stderr, flush=True)
        reports.update(pool.map(_run, [(key, *job, out, pixel_clock)
                                       for key, job in widths.items()]))
    reports[("width", "default")] = reports[("target", "ecp5-85k")]
    _write_widths(reports, points, docs)
    print(f"wrote {docs / 'widths.md'}, {docs / 'widths.png'} in "
          f"{(time.time() - started) / 60:.0f} minutes")
    return budget_kept(reports[("target", "ecp5-85k")], out / "ecp5-85k")


def budget_kept(report, directory):
    """0 where the paper's processor on the ECP5-85k fits and closes the 50 ns budget, else 1
    with the reason on stderr: ``make synth`` is where that is checked (the suite checks the
    flows on a counter)."""
    if report["fits"] and report["fmax_mhz"] is not None and report["fmax_mhz"] >= BUDGET_MHZ:
        return 0
    print(f"make synth: the paper's processor on the ECP5-85k "
          + (f"reaches {report['fmax_mhz']} MHz, below the {BUDGET_MHZ:g} MHz of the 50 ns "
             f"budget" if report["fits"] else "does not fit") + f" ({directory}/summary.md)",
          file=sys.stderr)
    return 1


def _flow_minutes(reports):
    return sum(r["seconds"]["total"] for r in reports.values()) / 60


def _write_synthesis(reports, docs, pixel_clock):
    reports = dict(reports)
    reports[("form", "canonical")] = reports[("target", "ecp5-85k")]
    lines = ["# Synthesis", "", f"Written by `make synth` on {time.strftime('%Y-%m-%d')}, "
             f"from flows of {_flow_minutes(reports):.0f} minutes in all (two at a time, a "
             f"flow on unchanged RTLIL reused from build/synth) on {machine()}. Default formats, "
             f"K = 2 surface units, every port registered; ECP5 placed out of context. "
             f"The scene's pixel clock is the default scene's {pixel_clock:g} MHz; the budget "
             f"is {BUDGET_MHZ:g} MHz (50 ns).", "",
             "## Targets", "",
             "| target | fits | LUTs | flip-flops | carry cells | multipliers | block RAM | "
             "Fmax (MHz) | over pixel clock | over 20 MHz |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for target in TARGETS:
        r = reports[("target", target)]
        c, fmax, fits = _row(r)
        m = r["margins"]
        lines.append(f"| {target} | {fits} | {c['luts']} | {c['flip_flops']} | {c['carry']} | "
                     f"{c['multipliers']} | {c['block_ram']} | {fmax} | "
                     f"{m['pixel_clock']['ratio']:.2f}x | {m['budget']['ratio']:.2f}x |"
                     if m else
                     f"| {target} | {fits} | {c['luts']} | {c['flip_flops']} | {c['carry']} | "
                     f"{c['multipliers']} | {c['block_ram']} | - | - | - |")
    path = reports[("target", "ecp5-85k")]["critical_path"]
    if path:
        lines += ["", f"Critical path on ECP5-85k: {path['delay_ns']:.2f} ns from `{path['from']}` "
                      f"to `{path['to']}`, through {', '.join(path['units'])}."]
    lines += ["", "## The paper's claim: canonical against specialized forms (ECP5-85k)", "",
              "| form | multipliers | LUTs | flip-flops | carry cells | Fmax (MHz) | latency |",
              "|---|---|---|---|---|---|---|"]
    for name, kwargs in FORMS.items():
        r = reports[("form", name)]
        c, fmax, _ = _row(r)
        lines.append(f"| {name} | {c['multipliers']} | {c['luts']} | {c['flip_flops']} | "
                     f"{c['carry']} | {fmax} | {ProcessorConfig(**kwargs).latency} |")
    lines += _objects_section({name: reports[("objects", name)] for name in OBJECTS})
    (docs / "synthesis.md").write_text("\n".join(lines) + "\n")


def _write_widths(reports, points, docs):
    rows = ["# Widths against accuracy", "",
            f"Written by `make synth`. Each point is the default formats with the fractions "
            f"shown changed; error is the worst screen error, in pixels after projection onto "
            f"the surface, over the default scene and the 50 random scenes of "
            f"`cpproc accuracy --random 50` (rule {RULE_PX:g}), and 'rule kept' says whether "
            f"every scene kept the whole rule and its reach. Resources and Fmax on ECP5-85k.",
            "",
            "| point | coef | view | vg | g | pos | lam | worst error | rule kept | "
            "multipliers | LUTs | flip-flops | Fmax (MHz) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    plot = []
    for name, kwargs in points.items():
        formats = Formats(**kwargs)
        error, ok = worst_error(formats)
        r = reports[("width", name)]
        c, fmax, _ = _row(r)
        rows.append(f"| {name} | {formats.coef_frac} | {formats.view_frac} | {formats.vg_frac} | "
                    f"{formats.g_frac} | {formats.pos_frac} | {formats.lam_frac} | {error:.4f} | "
                    f"{'yes' if ok else 'NO'} | {c['multipliers']} | {c['luts']} | "
                    f"{c['flip_flops']} | {fmax} |")
        plot.append((name, error, c["luts"] + c["flip_flops"], r["fmax_mhz"] or 0))
    rows += ["", "![error against size](widths.png)"]
    (docs / "widths.md").write_text("\n".join(rows) + "\n")
    _plot(plot, docs / "widths.png")


def _objects_section(reports):
    """The objects' table, and the cost of a slab (two faces) from the two one-object rows."""
    lines = ["", "## Objects on the ground (ECP5-85k)", "",
             "One plane unit for the ground, then object units (`hdl/solid.py`); each slab is a "
             "dot product (none for a horizontal slab 0) and two dividers. \"(abc)\": yosys's "
             "ABC9 flow stopped on an internal assertion with this design, and the flow mapped "
             "it with the classic ABC instead (the report's `mapper`).", "",
             "| configuration | fits | multipliers | LUTs | flip-flops | carry cells | "
             "Fmax (MHz) | latency |", "|---|---|---|---|---|---|---|---|"]
    for name, r in reports.items():
        c, fmax, fits = _row(r)
        lines.append(f"| {name} | {fits} | {c['multipliers']} | {c['luts']} | "
                     f"{c['flip_flops']} | {c['carry']} | {fmax} | "
                     f"{ProcessorConfig(**OBJECTS[name]).latency} |")
    one, two = (reports[name] for name in ("+ an object of 1 slab", "+ an object of 2 slabs"))
    per = {key: (two["cells"][key] - one["cells"][key]) / 2
           for key in ("multipliers", "luts", "flip_flops")}
    if one.get("mapper", "abc9") == two.get("mapper", "abc9"):
        luts = f"{per['luts']:g} LUTs, "
    else:
        luts = ("LUTs not comparable here (one of the two rows was mapped by the classic ABC, "
                "the other by ABC9), ")
    lines += ["", f"Per added face (half the difference between the objects of 2 slabs and of "
                  f"1): {per['multipliers']:g} multipliers, {luts}{per['flip_flops']:g} "
                  f"flip-flops. A face's divider is most of its flip-flops; its slab's dot "
                  f"product, shared by the two faces, its multipliers."]
    return lines


def _plot(points, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=100)
    for name, error, size, fmax in points:
        ax.scatter(size, error, color="tab:blue")
        ax.annotate(f"{name} ({fmax:.0f} MHz)", (size, error), fontsize=7,
                    xytext=(4, 3), textcoords="offset points")
    ax.axhline(RULE_PX, color="gray", linestyle="--", label=f"rule: {RULE_PX:g} px")
    ax.set_yscale("log")
    ax.set_xlabel("LUTs + flip-flops on ECP5-85k")
    ax.set_ylabel("worst screen error (pixels)")
    ax.set_title("cpproc: formats against accuracy")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


if __name__ == "__main__":
    sys.exit(main())

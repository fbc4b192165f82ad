"""``make pictures``: the frames the README shows, drawn by the hardware in Verilator (at
:data:`CLOCKS` clocks a pixel, with as many anisotropic taps) and checked against the golden
model, and the colour stage's filtering measured on every example scene (docs/colour.md § The
measure), written into docs/ and the README.

    python -m sim.reports.pictures --docs docs --readme README.md

The filtering is measured as the issue of anisotropic filtering asks: each scene with its haze
off, against :data:`SAMPLES` x :data:`SAMPLES` rays a pixel. The golden model's anisotropic
filter (``golden.footprint``), which is the hardware's bit for bit, is measured beside it at
each of :data:`DESIGN_TAPS` taps.
"""

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from PIL import Image

from golden.fixed import colour_fixed
from golden.formats import Formats
from golden.psnr import bin_names, filtering_psnr, footprint_texels
from golden.render import point_sampled
from golden.scene import load_scene

from hdl.processor import processor_for

from ..app.outputs import REFERENCE_CACHE, db_text, ratio_text
from ..app.progress import Progress
from ..simulation import simulate


#: The scenes measured: the default and every example.
SCENES = (None, "scenes/approach.toml", "scenes/airfield.toml", "scenes/valley.toml",
          "scenes/cruise.toml")
#: The scene of docs/airfield.png.
AIRFIELD = "scenes/airfield.toml"
#: The reference's rays a pixel's side.
SAMPLES = 16
#: The clocks a pixel of the hardware that draws the pictures: the 85F's airfield's, and so
#: 4 anisotropic taps.
CLOCKS = 4
#: The taps of the anisotropic filter (golden.footprint) that are measured.
DESIGN_TAPS = (2, 4, 8)
#: The zoom of the far ground: a window of ZOOM_WINDOW pixels (width, height), magnified ZOOM
#: times, centred across the frame, at the rows whose footprints are near ZOOM_TEXELS long.
ZOOM, ZOOM_WINDOW, ZOOM_TEXELS = 3, (160, 60), 16
#: The generated sections of docs/colour.md and the README: the hardware's measure, and in
#: docs/colour.md the design's, each between its two lines.
MEASURE = ("<!-- make pictures: begin -->", "<!-- make pictures: end -->")
DESIGN = ("<!-- make pictures, the design: begin -->", "<!-- make pictures, the design: end -->")


def hardware_frame(scene, name):
    """The hardware's coloured frame of ``scene`` as ``cpproc sim --clocks-per-pixel``
    :data:`CLOCKS` builds it; fails on any mismatch."""
    result = simulate(processor_for(scene, clocks_per_pixel=CLOCKS), [scene],
                      backend="verilator")
    if result.report["mismatches"]:
        raise SystemExit(f"{name}: {result.report['mismatches']} mismatches against the golden "
                         f"model")
    return result.images[-1]


def zoom_window(scene):
    """(top, left) of the zoom's window: centred across the frame, its middle on the row whose
    ground pixels' median footprint is nearest :data:`ZOOM_TEXELS` texels long."""
    _, frame = point_sampled(scene)
    length = footprint_texels(scene, frame)
    width, height = ZOOM_WINDOW
    best, top = None, 0
    for row in range(scene.height_px):
        on = ~np.isnan(length[row])
        if on.sum() < scene.width_px // 2:
            continue
        miss = abs(np.log2(np.median(length[row][on]) / ZOOM_TEXELS))
        if best is None or miss < best:
            best, top = miss, row - height // 2
    top = min(max(0, top), scene.height_px - height)
    return top, (scene.width_px - width) // 2


def zoomed(images, top, left):
    """The window of each image magnified :data:`ZOOM` times, side by side."""
    width, height = ZOOM_WINDOW
    crops = [np.clip(np.round(image[top:top + height, left:left + width]), 0, 255)
             .astype(np.uint8).repeat(ZOOM, axis=0).repeat(ZOOM, axis=1) for image in images]
    return np.concatenate(crops, axis=1)


def table(rows):
    """The measure's table, a row a scene."""
    bins = bin_names()
    lines = ["| scene | ground pixels | hardware | point sampled | gain | " +
             " | ".join(f"gain, {b} texels" for b in bins) +
             " | sharpness near / far | point sampled |",
             "|" + "---|" * (7 + len(bins))]
    for name, q in rows:
        s = q["sharpness"]
        lines.append(
            f"| {name} | {q['ground_pixels']:,} | {db_text(q['filtered_db'])} | "
            f"{db_text(q['point_db'])} | {db_text(q['gain_db'], '+')} | " +
            " | ".join(f"{db_text(b['gain_db'], '+')} ({b['pixels']:,} px)" for b in q["bins"]) +
            f" | {ratio_text(s['near']['filtered'])} / {ratio_text(s['far']['filtered'])} | "
            f"{ratio_text(s['near']['point'])} / {ratio_text(s['far']['point'])} |")
    return "\n".join(lines)


def verdict(rows):
    """The issue's two musts and its goal, each met or not, on these figures (rows of (scene,
    figures))."""
    worst = min(rows, key=lambda row: row[1]["gain_db"])
    losing = [f"{name} {b['texels']} ({b['gain_db']:+.1f} dB)" for name, q in rows
              for b in q["bins"] if b["gain_db"] is not None and b["gain_db"] < 0]
    blurred = [f"{name} {half} {q['sharpness'][half]['filtered']:.2f}" for name, q in rows
               for half in ("near", "far")
               if q["sharpness"][half]["filtered"] is not None and
               q["sharpness"][half]["filtered"] < 0.7]
    return [f"- A gain of at least +6 dB over the whole ground on every scene: "
            f"{'met' if worst[1]['gain_db'] >= 6 else 'not met'}; the least is "
            f"{worst[1]['gain_db']:+.1f} dB, on {worst[0]}.",
            "- No footprint bin worse than point sampling: " +
            ("met." if not losing else f"not met, in {len(losing)}: {', '.join(losing)}."),
            "- Goal, across-view sharpness of at least 0.7 in both halves: " +
            ("met." if not blurred else f"not met, in {len(blurred)}: {', '.join(blurred)}.")]


def design_table(rows):
    """The design's figures: a row a scene, with each number of taps' gain, by bin, and
    sharpness."""
    lines = ["| scene | " + " | ".join(f"{m} taps: gain | by footprint | sharpness near / far"
                                        for m in DESIGN_TAPS) + " |",
             "|---|" + "---|---|---|" * len(DESIGN_TAPS)]
    for name, by_taps in rows:
        cells = []
        for m in DESIGN_TAPS:
            q = by_taps[m]
            s = q["sharpness"]
            cells += [db_text(q["gain_db"], "+"),
                      " / ".join(db_text(b["gain_db"], "+") for b in q["bins"]),
                      f"{ratio_text(s['near']['filtered'])} / {ratio_text(s['far']['filtered'])}"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def replace_section(path, body, marks=MEASURE):
    """Replace the text between the two lines ``marks`` in the file ``path``."""
    begin, end = marks
    text = path.read_text()
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{begin}\n{body}\n{end}{tail}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--docs", default="docs", help="the documents' directory")
    parser.add_argument("--readme", default="README.md", help="the README")
    args = parser.parse_args(argv)
    docs = Path(args.docs)
    start = time.perf_counter()
    rows, zooms, designs = [], [], []
    for path in SCENES:
        name = path or "default"
        scene = load_scene(path)
        print(f"{name}: the hardware's frame in Verilator ({time.perf_counter() - start:.0f} s "
              f"so far)", file=sys.stderr, flush=True)
        # The scene as it is, with its haze, only for the pictures the README shows.
        image = hardware_frame(scene, name) if path in (None, AIRFIELD) else None
        if path is None:
            point, _ = point_sampled(scene)
            _, reference = filtering_psnr(scene, image, cache_dir=REFERENCE_CACHE)
            strip = np.concatenate([np.round(point), image, np.round(reference)], axis=1)
            Image.fromarray(strip.astype(np.uint8)).save(docs / "colour.png")
        if path == AIRFIELD:
            Image.fromarray(image).save(docs / "airfield.png")
        measured = replace(scene, shading=replace(scene.shading, haze_m=0.0))
        image = hardware_frame(measured, name)
        figures, reference = filtering_psnr(
            measured, image, samples=SAMPLES, cache_dir=REFERENCE_CACHE,
            progress=Progress(f"{name}: the reference, {SAMPLES}x{SAMPLES} rays a pixel"))
        rows.append((name, figures))
        print(f"{name}: {figures['filtered_db']:.1f} dB filtered, {figures['point_db']:.1f} dB "
              f"point sampled, over the ground", file=sys.stderr, flush=True)
        point, _ = point_sampled(measured)
        zooms.append(zoomed([point, image, reference], *zoom_window(measured)))
        by_taps = {}
        for m in DESIGN_TAPS:
            by_taps[m], _ = filtering_psnr(measured, colour_fixed(measured, Formats(), m),
                                           samples=SAMPLES, cache_dir=REFERENCE_CACHE)
        designs.append((name, by_taps))
    Image.fromarray(np.concatenate(zooms, axis=0)).save(docs / "filtering.png")
    body = (f"{table(rows)}\n\nEach scene with its haze off, against {SAMPLES}x{SAMPLES} rays "
            f"a pixel, each the nearest texel of level 0.\n\n" + "\n".join(verdict(rows)))
    replace_section(docs / "colour.md", body)
    design = {m: [(name, by_taps[m]) for name, by_taps in designs] for m in DESIGN_TAPS}
    replace_section(docs / "colour.md", design_table(designs) + "\n\n" + "\n".join(
        f"{m} taps:\n" + "\n".join(verdict(design[m])) for m in DESIGN_TAPS), DESIGN)
    replace_section(Path(args.readme), "\n".join(verdict(rows)))
    print(f"wrote {docs}/colour.png, {docs}/airfield.png, {docs}/filtering.png, "
          f"{docs}/colour.md, {args.readme} ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

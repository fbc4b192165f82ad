"""``make pictures``: the frames the README shows, drawn by the hardware in Verilator and checked
against the golden model, and the PSNR of the colour stage's filtering on every example scene,
written into docs/.

    python -m sim.reports.pictures --docs docs
"""

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from golden.scene import load_scene
from golden.psnr import REFERENCE_SAMPLES, filtering_psnr
from golden.render import render_float

from hdl.processor import processor_for

from ..simulation import simulate


#: The scenes measured: the default and every example.
SCENES = (None, "scenes/approach.toml", "scenes/airfield.toml", "scenes/valley.toml",
          "scenes/cruise.toml")
#: docs/colour.md's generated section lies between these lines.
BEGIN, END = "<!-- make pictures: begin -->", "<!-- make pictures: end -->"


def hardware_frame(path):
    """The hardware's coloured frame of the scene at ``path`` (None: the default), as
    ``cpproc sim`` builds it, and the scene; fails on any mismatch."""
    scene = load_scene(path)
    result = simulate(processor_for(scene), [scene], backend="verilator")
    if result.report["mismatches"]:
        raise SystemExit(f"{path or 'the default scene'}: {result.report['mismatches']} "
                         f"mismatches against the golden model")
    return result.images[-1], scene


def table(rows):
    lines = ["| scene | filtered (hardware) | point sampled | gain | where minified: filtered | "
             "point sampled | gain |", "|---|---|---|---|---|---|---|"]
    for name, q in rows:
        lines.append(f"| {name} | {q['filtered_db']:.1f} dB | {q['point_db']:.1f} dB | "
                     f"{q['gain_db']:+.1f} dB | {q['filtered_minified_db']:.1f} dB | "
                     f"{q['point_minified_db']:.1f} dB | {q['gain_minified_db']:+.1f} dB |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--docs", default="docs", help="the documents' directory")
    args = parser.parse_args(argv)
    docs = Path(args.docs)
    rows = []
    for path in SCENES:
        image, scene = hardware_frame(path)
        figures, reference = filtering_psnr(scene, image)
        rows.append((path or "default", figures))
        print(f"{path or 'default'}: {figures['filtered_db']:.1f} dB filtered, "
              f"{figures['point_db']:.1f} dB point sampled", flush=True)
        if path is None:
            point = np.clip(np.round(render_float(scene, 1)), 0, 255).astype(np.uint8)
            strip = np.concatenate([point, image, np.round(reference).astype(np.uint8)], axis=1)
            Image.fromarray(strip).save(docs / "colour.png")
        if path == "scenes/airfield.toml":
            Image.fromarray(image).save(docs / "airfield.png")
    doc = docs / "colour.md"
    text = doc.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    doc.write_text(f"{head}{BEGIN}\n{table(rows)}\n\nAgainst {REFERENCE_SAMPLES}x"
                   f"{REFERENCE_SAMPLES} rays a pixel, each the nearest texel of level 0.\n"
                   f"{END}{tail}")
    print(f"wrote {docs}/colour.png, {docs}/airfield.png, {doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""What ``cpproc sim`` writes and prints: the frame, the difference map, the report and its
summary."""

import json
from pathlib import Path

import numpy as np

from golden.shading import REFERENCE_SAMPLES, filtering_psnr

from .render import render, render_diff, save_png


__all__ = ["write_outputs", "summary"]


def write_outputs(result, scene, out_dir):
    """DIR/frame.npz and frame.png (the last frame the hardware completed, if it completed
    one; stale ones are removed), diff.png and report.json. frame.png is the hardware's own
    colours where it has a colour stage, and the report then holds the PSNR of its filtering
    (``golden.shading.filtering_psnr``) and DIR/reference.png the frame it is measured
    against; without one, the host draws frame.png from the geometry. Returns the names
    written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name in ("frame.npz", "frame.png", "reference.png"):
        (out_dir / name).unlink(missing_ok=True)
    if result.frames:
        frame = result.frames[-1]
        frame.save(out_dir / "frame.npz")
        written.append("frame.npz")
        if result.images:
            save_png(result.images[-1], out_dir / "frame.png")
            figures, reference = filtering_psnr(scene, result.images[-1])
            result.report["psnr"] = figures
            save_png(np.round(reference).astype(np.uint8), out_dir / "reference.png")
            written += ["frame.png (the hardware's colours)",
                        f"reference.png ({REFERENCE_SAMPLES}x{REFERENCE_SAMPLES} rays a pixel)"]
        else:
            save_png(render(frame, scene), out_dir / "frame.png")
            written.append("frame.png")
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
    if "psnr" in r:
        q = r["psnr"]
        lines.append(f"texture filtering: {q['filtered_db']:.1f} dB PSNR against "
                     f"{REFERENCE_SAMPLES}x{REFERENCE_SAMPLES} supersampling, point sampling "
                     f"{q['point_db']:.1f} dB (gain {q['gain_db']:+.1f} dB); where the texture "
                     f"is minified, {q['filtered_minified_db']:.1f} against "
                     f"{q['point_minified_db']:.1f} dB ({q['gain_minified_db']:+.1f} dB)")
    for m in r["first_mismatches"][:10]:
        lines.append(f"  mismatch at cycle {m['cycle']} (frame {m['frame']}, row {m['row']}, "
                     f"col {m['col']}): {m['field']} = {m['got']}, expected {m['expected']}")
    return "\n".join(lines)

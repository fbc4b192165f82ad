"""What ``cpproc sim`` writes and prints: the frame, the difference map, the report and its
summary."""

import json
from pathlib import Path

import numpy as np

from golden.psnr import REFERENCE_SAMPLES, filtering_psnr, reference_file

from .render import render, render_diff, save_png


__all__ = ["REFERENCE_CACHE", "reference_cached", "write_outputs", "write_video", "summary",
           "psnr_lines", "db_text", "ratio_text"]


#: Where the supersampled references of the PSNR are kept, one file per scene and pose.
REFERENCE_CACHE = Path(__file__).resolve().parents[2] / "build" / "reference"


def reference_cached(scene):
    """Whether the PSNR's reference of ``scene`` is in :data:`REFERENCE_CACHE`."""
    return reference_file(REFERENCE_CACHE, scene).exists()


def write_outputs(result, scene, out_dir, *, video=False, psnr=True, progress=None):
    """DIR/frame.npz and frame.png (the last frame the hardware completed, if it completed
    one; stale ones are removed), diff.png and report.json. frame.png is the hardware's own
    colours where it has a colour stage, and then with ``psnr`` the report holds the PSNR of
    its filtering (``golden.psnr.filtering_psnr``, its reference read from or kept in
    :data:`REFERENCE_CACHE`, ``progress(done, total)`` while it is computed) and
    DIR/reference.png the frame it is measured against; without one, the host draws
    frame.png from the geometry. With ``video``, :func:`write_video`'s files too. Returns the
    names written."""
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
            written.append("frame.png (the hardware's colours)")
            if psnr:
                figures, reference = filtering_psnr(scene, result.images[-1],
                                                    cache_dir=REFERENCE_CACHE,
                                                    progress=progress)
                result.report["psnr"] = figures
                save_png(np.round(reference).astype(np.uint8), out_dir / "reference.png")
                written.append(f"reference.png ({REFERENCE_SAMPLES}x{REFERENCE_SAMPLES} rays a "
                               f"pixel)")
        else:
            save_png(render(frame, scene), out_dir / "frame.png")
            written.append("frame.png")
    if video:
        written += write_video(result, scene, out_dir)
    mismatch = np.any(result.comparison.mismatch_map, axis=0)
    save_png(render_diff(mismatch), out_dir / "diff.png")
    (out_dir / "report.json").write_text(json.dumps(result.report, indent=2) + "\n")
    return written + ["diff.png", "report.json"]


def write_video(result, scene, out_dir):
    """DIR/tmds.npz, the three TMDS lanes' symbols on every pixel clock from the start of the
    first vsync pulse on the wire, and DIR/decoded.png, the last frame decoded from them by
    ``sim.video.dvi`` (which knows nothing of the encoder); the decoder's findings go into the
    report's "dvi". Returns the names written."""
    from ..video import dvi
    lanes = np.stack([result.stream[f"tmds{i}"] for i in range(3)], axis=-1).astype(np.uint16)
    decoded = dvi.decode(lanes)
    # The first vsync pulse's start on the wire: the pulse is the level it has the shorter time.
    vsync = decoded.vsync if scene.timing.sync_high[1] else ~decoded.vsync
    starts = np.flatnonzero(vsync[1:] & ~vsync[:-1]) + 1
    first = int(starts[0]) if len(starts) else 0
    lanes = lanes[first:]
    np.savez_compressed(Path(out_dir) / "tmds.npz", lanes=lanes,
                        pixel_clock_mhz=scene.timing.pixel_clock_mhz)
    decoded = dvi.decode(lanes)
    report = {"first_cycle": first, "cycles": int(len(lanes)), "errors": decoded.errors,
              "max_disparity": int(np.abs(decoded.disparity).max()),
              "disparity_bound": dvi.DISPARITY_BOUND}
    written = ["tmds.npz"]
    try:
        timing = dvi.recover_timing(decoded)
    except dvi.DecodeError as e:
        report.update(timing=None, timing_error=str(e), standard=False, matches_frame=False)
    else:
        t = scene.timing
        report["timing"] = timing.__dict__ | {"hsync": list(timing.hsync),
                                               "vsync": list(timing.vsync)}
        report["standard"] = (timing.width, timing.height, timing.h_total, timing.v_total,
                              tuple(timing.hsync), tuple(timing.vsync), timing.hsync_active_high,
                              timing.vsync_active_high) == (
            t.width, t.height, t.h_total, t.v_total, tuple(t.hsync), tuple(t.vsync),
            *t.sync_high)
        pictures = dvi.frames(decoded, timing)
        report["frames"] = len(pictures)
        report["matches_frame"] = bool(pictures) and bool(result.images) and \
            np.array_equal(pictures[-1], result.images[-1])
        if pictures:
            save_png(pictures[-1], Path(out_dir) / "decoded.png")
            written.append("decoded.png (decoded from the lanes)")
    report["ok"] = not report["errors"] and report["standard"] and report["matches_frame"]
    result.report["dvi"] = report
    return written


def db_text(value, sign=""):
    """A PSNR or a gain in dB, to a tenth, or "-" for None (a bin with no pixel)."""
    return "-" if value is None else f"{value:{sign}.1f} dB"


def ratio_text(value):
    """A sharpness to a hundredth, or "-" for None."""
    return "-" if value is None else f"{value:.2f}"


def psnr_lines(q):
    """The lines of the summary that say how well the frame filters the texture, from
    ``golden.psnr.filtering_psnr``'s figures ``q``."""
    n = q["samples"]
    bins = ", ".join(f"{b['texels']} {db_text(b['gain_db'], '+')} ({b['pixels']:,} px)"
                     for b in q["bins"])
    s = q["sharpness"]
    return [f"texture filtering over the ground ({q['ground_pixels']:,} pixels): "
            f"{db_text(q['filtered_db'])} PSNR against {n}x{n} supersampling, point sampling "
            f"{db_text(q['point_db'])} (gain {db_text(q['gain_db'], '+')})",
            f"  gain by footprint length in texels: {bins}",
            f"  across-view sharpness (reference 1): near half "
            f"{ratio_text(s['near']['filtered'])}, far half {ratio_text(s['far']['filtered'])}; "
            f"point sampling "
            f"{ratio_text(s['near']['point'])} and {ratio_text(s['far']['point'])}"]


def summary(report):
    r = report
    verdict = "PASS" if r["mismatches"] == 0 else "FAIL"
    lines = [
        f"{verdict}: {r['pixels_checked']} pixels in {r['frames']} frame(s) of "
        f"{r['width']}x{r['height']} checked against the golden model, "
        f"{r['mismatches']} mismatches",
        f"latency {r['latency_cycles']} cycles = {r['latency_ns']:.1f} ns; pixel period "
        f"{r['pixel_period_ns']:.2f} ns of the {r['budget_ns']:g} ns budget"
        + (f", {r['clocks_per_pixel']} clocks of {r['clock_period_ns']:.2f} ns"
           if r["clocks_per_pixel"] > 1 else ""),
        f"{r['cycles']} cycles simulated by {r['backend']} in {r['sim_seconds']:.2f} s "
        f"({r['cycles_per_second']:,.0f} cycles/s); golden model computed beside it in "
        f"{r['golden_seconds']:.2f} s, compared in {r['compare_seconds']:.2f} s",
    ]
    if "psnr" in r:
        lines += psnr_lines(r["psnr"])
    if "dvi" in r:
        v = r["dvi"]
        timing = v["timing"]
        lines.append(
            f"DVI: {'PASS' if v['ok'] else 'FAIL'}: "
            + (f"{timing['width']}x{timing['height']} in {timing['h_total']}x{timing['v_total']}, "
               f"hsync {'+' if timing['hsync_active_high'] else '-'} "
               f"vsync {'+' if timing['vsync_active_high'] else '-'} "
               f"({'the standard timing' if v['standard'] else 'NOT the scene timing'}), "
               if timing else f"no timing ({v['timing_error']}), ")
            + f"{len(v['errors'])} symbol errors, disparity within ±{v['max_disparity']} "
              f"(bound ±{v['disparity_bound']}), decoded frame "
              f"{'equals' if v['matches_frame'] else 'DIFFERS from'} frame.png")
        lines += [f"  {e}" for e in v["errors"][:5]]
    for m in r["first_mismatches"][:10]:
        lines.append(f"  mismatch at cycle {m['cycle']} (frame {m['frame']}, row {m['row']}, "
                     f"col {m['col']}): {m['field']} = {m['got']}, expected {m['expected']}")
    return "\n".join(lines)

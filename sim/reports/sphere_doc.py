"""``python -m sim.reports.sphere_doc --out docs/sphere.md``: how far eq. 8, iterated, reaches on the sphere.

For each case (an eye at some height over a sphere of the earth's radius, a screen like the
default scene's pitched down so the horizon is in view) it traces the sphere exactly, iterates
eq. 8 K times (:mod:`golden.iteration`), and finds the largest fraction of the horizon distance
up to which every pixel's point keeps the rule, in two measures: the screen measure of
:mod:`golden.screen` and the older footprint measure.
"""

import argparse
import math
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from golden.accuracy import EARTH_RADIUS_M, REACH_HORIZON, measure
from golden.bound import RULE_FOOTPRINT, RULE_PX
from golden.formats import Formats
from golden.frame import Frame
from golden.iteration import closed_form_sphere, contraction, horizon_distance, iterate_sphere
from golden.reference import pixel_views, trace_float
from golden.scene import DEFAULT_SCENE_TOML, attitude_matrix, parse_scene, resized
from golden.screen import footprint_errors, screen_errors


__all__ = ["BOUND", "Case", "TANGENT_CASES", "OFF_TANGENT_CASES", "HARDWARE_CASES",
           "ITERATIONS", "sphere_scene", "Reach", "reach", "iteration_table", "hardware_table",
           "main"]


#: A point keeps the rule when it is within this many pixels (screen) or footprints (both).
BOUND = RULE_PX
assert RULE_PX == RULE_FOOTPRINT
ITERATIONS = (2, 4, 8, 16)


@dataclass(frozen=True)
class Case:
    """An eye ``height_m`` above the sphere, ``offset_m`` along the ground from the point where it
    touches the plane XZ, looking ``towards`` that point or away from it."""
    height_m: float
    offset_m: float = 0.0
    towards: bool = True

    def __str__(self):
        text = f"{_metres(self.height_m)} above the sphere"
        if self.offset_m:
            text += (f", {_metres(self.offset_m)} from the tangent point, looking "
                     f"{'towards' if self.towards else 'away from'} it")
        return text


TANGENT_CASES = tuple(Case(h) for h in (5.0, 100.0, 1000.0, 12000.0))
OFF_TANGENT_CASES = tuple(Case(h, d, t) for h, d in ((100.0, 20000.0), (100.0, 60000.0),
                                                     (1000.0, 60000.0)) for t in (True, False))
HARDWARE_CASES = tuple(Case(h) for h in (5.0, 12.0, 30.0, 100.0, 300.0, 1000.0, 3000.0,
                                         12000.0)) + OFF_TANGENT_CASES


def _metres(value):
    return f"{value / 1000:g} km" if value >= 1000 else f"{value:g} m"


def sphere_scene(case, radius_m=EARTH_RADIUS_M, width=640, height=480, horizon_row=1 / 8):
    """The default scene's eye, screen and 5 degree roll over the sphere, the eye placed as
    ``case`` says, heading along +X or -X, pitched so that the horizon crosses the screen's
    centre column ``horizon_row`` of the height from the top. Another raster than 640x480
    keeps the field of view (the pitch scaled) and gets an explicit timing."""
    doc = tomllib.loads(DEFAULT_SCENE_TOML)
    if (width, height) != (640, 480):
        doc = resized(doc, width, height)
    doc["surface"] = [dict(kind="sphere", radius_m=radius_m)]
    # Looking towards the tangent point (along +X from -X), the local horizontal is tilted up
    # by the angle theta the eye is round the sphere; looking away, down.
    theta = case.offset_m / radius_m
    side = -1.0 if case.towards else 1.0
    eye = np.array([side * (radius_m + case.height_m) * math.sin(theta),
                    (radius_m + case.height_m) * math.cos(theta) - radius_m, 0.0])
    dip = math.acos(radius_m / (radius_m + case.height_m))
    tilt = -side * theta
    probe = parse_scene(doc)
    u3, _, _, pitch = probe.view_constants()
    above_centre = math.atan((0.5 - horizon_row) * probe.height_px * pitch / u3)
    pitch_deg = math.degrees(tilt - dip - above_centre)
    offset = attitude_matrix(0.0, pitch_deg, probe.roll_deg) @ np.asarray(probe.eye_offset_m)
    doc["aircraft"].update(yaw_deg=0.0, pitch_deg=pitch_deg,
                           position_m=[float(x) for x in eye - offset])
    return parse_scene(doc, f"<{case}>")


@dataclass(frozen=True)
class Reach:
    """One case: the hits of the exact sphere, and per method (K iterations, or "closed form")
    the reach in each measure as a fraction of the horizon distance (inf: every hit pixel keeps
    the rule; 0: the nearest one already breaks it), the hit pixels left without a point, and
    the sky pixels given one."""
    case: Case
    eye_y_m: float
    horizon_m: float
    hits: int
    nearest: float
    farthest: float
    not_converging: int
    screen: dict
    old: dict
    lost: dict
    sky: dict


def _frame(scene, lam):
    view = pixel_views(scene)
    point = scene.eye_position() + lam[..., None] * view
    hit = ~np.isnan(lam)
    return Frame(point[..., 0], point[..., 1], point[..., 2], lam, hit,
                 np.where(hit, 0, -1).astype(np.int16))


def _reach(fraction, hit, ok):
    failing = hit & ~ok
    if not failing.any():
        return math.inf
    first = float(fraction[failing].min())
    return 0.0 if first <= fraction[hit].min() else first


def reach(case, iterations=ITERATIONS, radius_m=EARTH_RADIUS_M, width=640, height=480):
    """Measure ``case``: see :class:`Reach`."""
    scene = sphere_scene(case, radius_m, width, height)
    eye = scene.eye_position()
    view = pixel_views(scene)
    exact = trace_float(scene)
    hit = exact.hit
    horizon = horizon_distance(radius_m, eye)
    fraction = exact.lam * np.linalg.norm(view, axis=-1) / horizon
    rate = contraction(radius_m, eye, view, exact.lam)
    not_converging = int((hit & ~(np.abs(rate) < 1)).sum())
    methods = [(k, iterate_sphere(scene, radius_m, k)) for k in iterations]
    methods.append(("closed form", closed_form_sphere(scene, radius_m)))
    screen, old, lost, sky = {}, {}, {}, {}
    for name, lam in methods:
        frame = _frame(scene, lam)
        errors = screen_errors(scene, frame)
        screen[name] = _reach(fraction, hit, (errors.px <= BOUND) & (errors.surface <= BOUND))
        old[name] = _reach(fraction, hit, footprint_errors(scene, frame, exact) <= BOUND)
        lost[name] = int((hit & ~frame.hit).sum())
        sky[name] = int((frame.hit & ~hit).sum())
    return Reach(case, float(eye[1]), horizon, int(hit.sum()), float(fraction[hit].min()),
                 float(fraction[hit].max()), not_converging, screen, old, lost, sky)


def _fraction(value):
    if value == math.inf:
        return "all"
    if value == 0.0:
        return "none"
    return f"{value:.3f}"


def iteration_table(cases=TANGENT_CASES, iterations=ITERATIONS, radius_m=EARTH_RADIUS_M,
                    width=640, height=480, progress=None):
    """The Markdown table of :func:`reach` over ``cases``: per case four rows (reach in the
    screen measure, in the old measure, hit pixels without a point, sky pixels with one), a
    column per K and one for the closed form. ``progress``, if given, is called with each case
    before it is measured."""
    names = [*iterations, "closed form"]
    lines = ["| eye | hit pixels | measure | " + " | ".join(
                 f"K = {n}" if n != "closed form" else n for n in names) + " |",
             "|---|---|---|" + "---|" * len(names)]
    for case in cases:
        if progress is not None:
            progress(case)
        r = reach(case, iterations, radius_m, width, height)
        eye = (f"{case}: Y_h = {r.eye_y_m:,.0f} m, horizon {r.horizon_m / 1000:,.3f} km"
               if r.eye_y_m >= 10 or r.eye_y_m < 0 else
               f"{case}: Y_h = {r.eye_y_m:,.2f} m, horizon {r.horizon_m / 1000:,.3f} km")
        hits = (f"{r.hits:,}, at {r.nearest:.3f} to {r.farthest:.3f} of the horizon; "
                f"{r.not_converging:,} with \\|g'\\| >= 1")
        rows = [("screen: reach", r.screen, _fraction), ("old: reach", r.old, _fraction),
                ("hit pixels left without a point", r.lost, "{:,}".format),
                ("sky pixels given a point", r.sky, "{:,}".format)]
        for i, (label, values, fmt) in enumerate(rows):
            lead = f"| {eye} | {hits} |" if i == 0 else "| | |"
            lines.append(f"{lead} {label} | " + " | ".join(fmt(values[n]) for n in names)
                         + " |")
    return "\n".join(lines)


def hardware_table(cases=HARDWARE_CASES, radius_m=EARTH_RADIUS_M, width=640, height=480,
                   formats=None, progress=None):
    """The Markdown table of the fixed model's sphere unit (:func:`golden.accuracy.measure`,
    the hardware bit for bit) over ``cases``: a row per case."""
    formats = formats or Formats()
    lines = ["| eye | horizon | exact hits | hits | out of range | farthest hit | reach | "
             "horizon (px) | screen (px) | surface (lambda·pitch) | rule kept |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for case in cases:
        if progress is not None:
            progress(case)
        a = measure(sphere_scene(case, radius_m, width, height), formats)
        reach = "all" if a.reach >= 1 else f"{a.reach:.4f}"
        lines.append(f"| {case} | {a.limit_m / 1000:,.3f} km | {a.hits_float:,} | "
                     f"{a.hits_fixed:,} | {a.out_of_range:,} | "
                     f"{a.farthest_hit_m / a.limit_m:.4f} | {reach} | {a.horizon_px} | "
                     f"{a.max_px:.4f} | {a.max_surface:.4f} | {'yes' if a.ok else 'NO'} |")
    return "\n".join(lines)


INTRODUCTION = """\
# The sphere by eq. 8: how far the iteration reaches

Generated by `python -m sim.reports.sphere_doc --out docs/sphere.md`; do not edit by hand. The
iteration is measured in float64, the hardware's sphere unit through the bit-exact fixed model.

Example 1 of the paper draws the earth as a sphere of radius R touching the plane XZ at the
origin, centre (0, -R, 0). A point on it satisfies y = -d_c with d_c = |P|^2 / (2R), so eq. 8
is lambda = -(Y_h + d_c) / V_y, with d_c depending on the very point sought. The paper leaves
open how d_c is found; the obvious way (`golden/iteration.py`, `iterate_sphere`) is to start
from the flat earth, lambda_0 = -Y_h / V_y (eq. 14), and iterate
d_c = |P_n|^2 / (2R), lambda_{{n+1}} = -(Y_h + d_c) / V_y, P_n = r_h + lambda_n·V, K times.
The closed form (`closed_form_sphere`) is the same crossing in one division, lambda = F/G
(eq. 15) with e = r_h - c, rho = |e|, u = e/rho, a = rho - R, F = a(2R + a)/rho,
G = -(u·V) + sqrt((u·V)^2 - k|V|^2), k = a(2R + a)/rho^2.

**The cases.** R = {radius:,.0f} m; the default scene's eye, {width}x{height} screen and
5 degree roll, pitched down so that the horizon crosses the centre column an eighth of the
screen from the top. The horizon distance is sqrt(2Ra + a^2), a the eye's height above the
sphere. "Hit pixels" counts the pixels whose ray meets the exact sphere and the range of their
distance from the eye as a fraction of the horizon distance (near the horizon a whole range of
distances falls within one pixel, so the farthest pixel is short of 1 at low altitude).

**The measures.** A pixel keeps the rule when:
- *screen*: its point, projected radially onto the sphere and reprojected through the exact
  eye, is within {bound} px of the pixel's centre, and the point is within {bound} footprint
  (lambda·pitch) of the sphere (`golden/screen.py`, `screen_errors`);
- *old*: its point is within {bound} footprint of the exact point, |P_K - P_exact| <=
  lambda·pitch/8 (`footprint_errors`, the measure of `cpproc accuracy`).

"Reach" is the largest fraction of the horizon distance up to which every hit pixel keeps the
rule (the fraction of the nearest pixel that breaks it); "all": every hit pixel keeps it;
"none": the nearest one already breaks it. A pixel without a point breaks it. "Sky pixels
given a point" are rays that miss the sphere but get a finite lambda: a ray just above the
horizon climbs slowly, and is left without a point only once its lambda passes the horizon
distance.
"""

TANGENT_NOTES = """\
**What it shows.** With the eye over the tangent point the iterates rise monotonically towards
the sphere at the rate g' = (V·P)/(R|V_y|), about 2f^2/(1 + f^2) for a point at the fraction f
of the horizon distance: quick near the eye, ever slower towards the horizon, where g' -> 1.
The relative error of lambda after K steps depends on f and K only, not on the altitude, so the
old measure, which asks |Delta lambda|/lambda <= pitch/(8|V|), reaches the same fraction at
every altitude. The screen measure charges only the part of the error across the ray as seen on
the screen and off the surface, a factor of the grazing angle smaller; the grazing angle grows
with altitude (about sqrt(2a/R)), so the screen measure reaches far at 5 m and less far at
12 km. The iteration also draws ground in the sky: a ray just above the horizon keeps a point
until its iterates pass the horizon distance, so a band of sky pixels along the horizon gets
one, narrowing as K grows and wider at altitude. The closed form keeps both rules on every pixel
up to the horizon and gives the sky no point.
"""

OFF_TANGENT_NOTES = """\
## Off the tangent point

The iteration is tied to the point where the sphere touches the plane XZ. At the crossing its
rate is g' = (V·P)/(R|V_y|) = 1 + (V·m)/|V_y|, m the sphere's outward normal there: about the
signed distance of P beyond the tangent point, along the heading, over R·tan(depression). Over
the tangent point every point lies beyond it, and 0 < g' < 1. Looking away from the tangent point
the points lie farther beyond it and the iteration is slower. Looking towards it, the points
short of it have g' < 0 and converge fast while they are near it; once they are short of it by
more than R·tan(depression), g' < -1 and the iterates oscillate about the sphere instead of
converging, in a bounded cycle for -2 < g' < -1 (finite and wrong), escaping for g' < -2.
Far enough out the eye is below the plane XZ (Y_h < 0), lambda_0 is behind the eye, and the
pixels near the horizon look up (V_y >= 0): eq. 8 is undefined there although the sphere is in
view. "\\|g'\\| >= 1" counts the hit pixels where the iteration cannot converge at all (those with
V_y >= 0 included); the closed form has no such pixels.
"""


HARDWARE_NOTES = """\
## The hardware: reach and horizon

The sphere unit of the hardware computes the closed form in fixed point (`hdl/sphere.py`,
golden `sphere_unit` in `golden/fixed.py`); the hardware and that model agree on every bit of
every pixel (`tests/test_sphere.py`, `tests/test_scenes.py`), so the figures below, from the
model, are the hardware's. Same screen and attitude as above, at {width}x{height}, and the
default formats. "Exact hits": pixels whose centre ray meets the exact sphere; "hits": those
the hardware reports as a point, each keeping the rule of `docs/accuracy.md` (worst figures in
the last columns); "out of range": pixels it answers out of range, never a point. "Farthest
hit": the farthest point reported, as a fraction of the horizon distance. "Reach": the
nearest exact hit without a point, as a fraction of the horizon distance, "all" when every
exact hit gets one; the requirement is {required:g}. "Horizon (px)": the most that the row where
the sky starts differs from the exact one in any column. Rays within 1e-9 rad of the horizon,
which this screen does not sample, are in the sweep of `docs/accuracy.md`.
"""


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sim.reports.sphere_doc", description=__doc__)
    parser.add_argument("--out", default="docs/sphere.md", help="Markdown file to write")
    args = parser.parse_args(argv)
    start = time.perf_counter()

    def progress(case):
        print(f"{case} ...", file=sys.stderr)

    tangent = iteration_table(TANGENT_CASES, progress=progress)
    off = iteration_table(OFF_TANGENT_CASES, progress=progress)
    hardware = hardware_table(progress=progress)
    text = "\n".join([
        INTRODUCTION.format(radius=EARTH_RADIUS_M, width=640, height=480,
                            bound="1/8"),
        "## Over the tangent point", "", tangent, "", TANGENT_NOTES, OFF_TANGENT_NOTES, off, "",
        HARDWARE_NOTES.format(width=640, height=480, required=REACH_HORIZON), hardware, ""])
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)
    print(f"{time.perf_counter() - start:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

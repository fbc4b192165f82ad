"""``make capacity``: docs/capacity.md, the most faces each ULX3S holds beside the default
scene's ground and its colour stage, in each video mode, as ``sim.fpga.fit`` chooses and counts
the processor.

    python -m sim.reports.capacity --out docs/capacity.md

The faces are boxes' (three slabs, six faces, as the airfield's buildings), added to the default
scene up to the scene file's limit of ``golden.objects.OBJECT_LIMIT`` objects. Each row is the
most boxes that fit, found by bisection, and what stops one more.
"""

import argparse
import sys
import time
import tomllib
from pathlib import Path

from golden.objects import OBJECT_LIMIT
from golden.scene import DEFAULT_SCENE_TOML, MODES, parse_scene, resized

from ..fpga.board import BOARDS
from ..fpga.fit import CAPACITY, CORE_LIMIT_MHZ, FLIP_FLOP_SHARE, FitError, fit_board
from ..machine import machine


#: The modes measured.
CAPACITY_MODES = ("640x480@60", "1280x720@60")
#: A box's faces.
BOX_FACES = 6


def scene_with_boxes(mode, boxes):
    """The default scene on ``mode``'s screen with ``boxes`` boxes ahead of the aircraft, each
    10 m a side, 60 m apart."""
    document = tomllib.loads(DEFAULT_SCENE_TOML)
    document["object"] = [dict(kind="box", center_m=[200.0 + 60.0 * k, 5.0, 120.0 + 35.0 * k],
                               size_m=[10.0, 10.0, 10.0], yaw_deg=15.0)
                          for k in range(boxes)]
    size = MODES[mode]
    return parse_scene(resized(document, size["width"], size["height"], mode),
                       f"<default scene with {boxes} boxes>")


def most_boxes(board, mode, progress):
    """(boxes, fit, refusal) for the most boxes that fit ``board`` in ``mode``: its
    ``sim.fpga.fit.Fit`` (None if not even the ground fits) and the refusal of one more
    (None at the scene file's limit)."""
    target = BOARDS[board][1]

    def fit(boxes):
        progress(f"{board}, {mode}: {boxes} boxes")
        try:
            return fit_board(scene_with_boxes(mode, boxes), target), None
        except FitError as e:
            return None, str(e)

    low, low_fit = -1, None
    high, refusal = OBJECT_LIMIT + 1, None
    while high - low > 1:
        middle = (low + high) // 2
        found, error = fit(middle)
        if found is None:
            high, refusal = middle, error
        else:
            low, low_fit = middle, found
    return low, low_fit, refusal


def report(progress=print):
    """docs/capacity.md's text."""
    start = time.monotonic()
    lines = []
    for board in BOARDS:
        target = BOARDS[board][1]
        have = CAPACITY[target]
        for mode in CAPACITY_MODES:
            boxes, fit, refusal = most_boxes(board, mode, progress)
            if fit is None:
                lines.append(f"| {board} | {mode} | - | none | - | - | - | {refusal} |")
                continue
            c, need = fit.config, fit.needs
            form = f"{c.parameters['rotation']}, blends " + \
                ("on multipliers" if c.parameters["colour_multipliers"] else "in the fabric")
            texture = fit.scene.shading.texture
            stop = "the scene file's limit of objects" if refusal is None else refusal
            lines.append(f"| {board} | {mode} | {c.clocks_per_pixel} | {boxes} boxes, "
                         f"{boxes * BOX_FACES} faces | {form}; texture {texture.size}x"
                         f"{texture.size} | {need.multipliers}/{have.multipliers} | "
                         f"{need.block_rams}/{have.block_rams} | {need.flip_flops:,}/"
                         f"{have.flip_flops:,} | {stop} |")
    minutes = (time.monotonic() - start) / 60
    header = [
        "# Capacity: the faces each board holds",
        "",
        f"Written by `make capacity` ({minutes:.0f} minutes) on {machine()}, {time.strftime('%Y-%m-%d')}.",
        "",
        "For each ULX3S and video mode, the most boxes (six faces each) that fit beside the "
        "default scene's ground and its colour stage, with the processor that "
        "`cpproc board build` chooses for them (`sim/fpga/fit.py`, docs/ARCHITECTURE.md "
        "§ Fitting a board): the fewest clocks a pixel N whose core clock is within the "
        f"{CORE_LIMIT_MHZ:g} MHz that the pipelined colour stage closes alone, the rotation and "
        "the blends' form, and the texture. The needs are counted in the design's RTLIL, before yosys, as "
        "upper bounds; a design fits where its multipliers and block RAMs are within the "
        f"FPGA's and its counted flip-flops within {FLIP_FLOP_SHARE:.0%} of the FPGA's. The "
        "counts are not placed and routed here: Fmax and LUTs come only from a board build "
        "(`cpproc board build`, docs/board.md). The scene file holds at most "
        f"{OBJECT_LIMIT} objects, {OBJECT_LIMIT * BOX_FACES} box faces. The last column is "
        "the refusal of one box more.",
        "",
        "| board | mode | N | most faces | form | multipliers | block RAMs | flip-flops "
        "(counted) | one more box |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    return "\n".join(header + lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sim.reports.capacity",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, metavar="FILE", help="the Markdown file")
    args = parser.parse_args(argv)
    text = report(progress=lambda stage: print(stage, file=sys.stderr, flush=True))
    Path(args.out).write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

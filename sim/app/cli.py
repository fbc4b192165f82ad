"""The ``cpproc`` command."""

import argparse
import os
import re
import shutil
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from golden.accuracy import (REACH_HORIZON, REACH_LAMBDA, measure, object_scenes, random_scenes,
                             sweep_scenes)
from golden.bound import RULE_FOOTPRINT, RULE_PX
from golden.fixed import trace_fixed
from golden.formats import Formats
from golden.reference import trace_float
from golden.scene import BUDGET_NS, SceneError, load_scene

from .render import render, save_png


#: The most cycles one run of ``sim`` or ``fly`` simulates: the run keeps every cycle's output in
#: memory, a few hundred bytes a cycle, and the Amaranth backend takes hours over this many.
RUN_CYCLES_LIMIT = 1 << 25
#: The most scenes ``accuracy --random`` measures: each takes a few hundredths of a second.
RANDOM_SCENES_LIMIT = 10000
#: The highest ``synth --freq``: far beyond what the FPGA targets reach, so a larger value is a
#: mistake (Hz or kHz for MHz), not a request.
FREQ_LIMIT_MHZ = 1000.0


class CommandError(Exception):
    """A user-facing error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, as the commands' own are; ``--help`` shows
    the usage."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _scene_argument(parser):
    parser.add_argument("scene", nargs="?", default=None, metavar="SCENE",
                        help="scene file (TOML, see docs/scene.md); the built-in default scene "
                             "when omitted")


def _load_scene(args):
    if args.scene == "":
        raise CommandError("SCENE '': must name a scene file, or be left out for the default "
                           "scene")
    return load_scene(args.scene)


def _named(path, *suffixes, fold_case=False):
    """Whether ``path`` names a file: a name, then one of ``suffixes``."""
    name = Path(path).name
    name = name.lower() if fold_case else name
    return not path.endswith(("/", os.sep)) and any(
        name.endswith(suffix) and len(name) > len(suffix) for suffix in suffixes)


def _refuse_unwritable(option, path, directory=False):
    """Refuse, before any work, an output ``path`` that cannot be written: a directory where a
    file is wanted or the other way round, a path through a file, or no permission."""
    path = Path(path)
    if path.exists():
        if path.is_dir() != directory:
            raise CommandError(f"{option} {str(path)!r}: is a "
                               f"{'file' if directory else 'directory'}; must name a "
                               f"{'directory' if directory else 'file'}")
        existing = path
    else:
        # The nearest ancestor that exists: the directories below it are created.
        existing = next(parent for parent in path.parents if parent.exists())
        if not existing.is_dir():
            raise CommandError(f"{option} {str(path)!r}: {str(existing)!r} is a file, not a "
                               f"directory")
    if not os.access(existing, os.W_OK):
        raise CommandError(f"{option} {str(path)!r}: {str(existing)!r} is not writable")


def _output_path(path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


@contextmanager
def _writing(option, path):
    """Name the option whose ``path`` could not be written after all (a full disk, a file
    system that refuses it)."""
    try:
        yield
    except OSError as e:
        within = f"{e.filename}: " if e.filename not in (None, path, str(Path(path))) else ""
        raise CommandError(f"{option} {path!r}: {within}{e.strerror or e}") from None


def cmd_golden(args):
    if not _named(args.out, ".npz"):
        raise CommandError(f"--out {args.out!r}: must name a .npz file")
    _refuse_unwritable("--out", args.out)
    if args.png is not None:
        if not _named(args.png, ".png", fold_case=True):
            raise CommandError(f"--png {args.png!r}: must name a .png file")
        _refuse_unwritable("--png", args.png)
    scene = _load_scene(args)
    formats = Formats()
    frame = trace_float(scene) if args.model == "float" else trace_fixed(scene, formats)
    with _writing("--out", args.out):
        frame.save(_output_path(args.out))
    if args.png is not None:
        try:
            with _writing("--png", args.png):
                save_png(render(frame, scene), _output_path(args.png))
        except CommandError:
            # All or nothing: not the arrays without the picture asked for beside them.
            Path(args.out).unlink()
            raise
    print(f"wrote {args.out}: {args.model} model, {frame.hit.sum()} of {frame.hit.size} "
          f"pixels hit")
    if args.png is not None:
        print(f"wrote {args.png}")
    return 0


def _distance(metres):
    return f"{metres / 1000:.1f} km" if metres >= 1000 else f"{metres:.0f} m"


def _reach(a):
    reach = "all" if a.reach >= 1 else f"{a.reach:.3f}"
    return f"{reach} of {a.limit} ({_distance(a.limit_m)})"


def format_accuracy(rows):
    lines = ["| scene | hits | out of range | lost | sky for ground | horizon (px) | "
             "screen (px) | surface (lambda·pitch) | vs float (lambda·pitch) | farthest hit | "
             "reach | rule kept |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for a in rows:
        lines.append(f"| {a.name} | {a.hits_fixed} | {a.out_of_range} | {a.lost} | {a.missed} | "
                     f"{a.horizon_px} | {a.max_px:.4f} | {a.max_surface:.4f} | "
                     f"{a.max_footprint:.3f} | {_distance(a.farthest_hit_m)} | "
                     f"{_reach(a)} | {'yes' if a.ok else 'NO'} |")
    return "\n".join(lines)


def cmd_accuracy(args):
    if not 0 <= args.random <= RANDOM_SCENES_LIMIT:
        raise CommandError(f"--random {args.random}: must be a number of scenes, 0 to "
                           f"{RANDOM_SCENES_LIMIT}")
    if not 0 <= args.objects <= RANDOM_SCENES_LIMIT:
        raise CommandError(f"--objects {args.objects}: must be a number of scenes, 0 to "
                           f"{RANDOM_SCENES_LIMIT}")
    if args.seed < 0:
        raise CommandError(f"--seed {args.seed}: must be an integer, 0 or more")
    formats = Formats()
    rows = [measure(_load_scene(args), formats)]
    for count, scenes, what in ((args.random, random_scenes, "random scenes"),
                                (args.objects, object_scenes, "random scenes of objects")):
        if count:
            measured = [measure(s, formats) for s in scenes(count, args.seed)]
            worst = max(measured, key=lambda a: a.max_px)
            rows.append(worst.__class__(**{**worst.__dict__, "name": (
                f"{count} {what} (seed {args.seed}), worst: {worst.name}")}))
            rows.extend(a for a in measured if not a.ok)
    if args.sweep:
        rows.extend(measure(s, formats) for s in sweep_scenes())
    print(f"The fixed-point model's hits: the worst screen error after projection onto the "
          f"surface (rule {RULE_PX:g} px), the worst distance from the surface (rule "
          f"{RULE_FOOTPRINT:g} lambda·pitch), and |P_fixed - P_float| for comparison. 'lost': "
          f"rays meeting the ground within reach (a plane: {REACH_LAMBDA:g} of lambda's range; a "
          f"sphere: {REACH_HORIZON:g} of the horizon distance) answered out of range. "
          f"'horizon': the most any column's sky differs from the exact one. 'reach': the "
          f"nearest ray meeting the ground that gets no point, as a fraction of that limit "
          f"(given on the centre ray); 'all': every ray meeting the ground within it gets one. "
          f"The rule kept also asks that no hit name a surface, object or face that the float "
          f"reference shows nowhere within a pixel of it.")
    print(format_accuracy(rows))
    return 0 if all(a.ok for a in rows) else 1


def hardware_from_arguments(args, scene):
    """The processor's configuration for ``scene`` (``hdl.processor.processor_for``), with the
    command-line options that are given overriding its choices; its refusal of a parameter is
    the refusal of the option."""
    from hdl.processor import processor_for
    if args.video != "none" and args.no_colour:
        raise CommandError(f"--video {args.video}: needs the colour stage; leave out "
                           f"--no-colour")
    try:
        return processor_for(scene, surfaces=args.surfaces, spheres=args.spheres,
                             horizontal=args.horizontal, rotation=args.rotation,
                             objects=args.objects, slabs=args.slabs,
                             colour=not args.no_colour,
                             video=None if args.video == "none" else args.video,
                             clocks_per_pixel=args.clocks_per_pixel, taps=args.taps)
    except ValueError as e:
        raise CommandError(_option_named(str(e))) from None


def _option_named(message):
    """A parameter's refusal as its option's: "surfaces = 2: ..." is "--surfaces 2: ..."."""
    return re.sub(r"^(\w+) = (\S+):", lambda m: f"--{m[1].replace('_', '-')} {m[2]}:", message)


def add_hardware_arguments(parser):
    from hdl.view import ROTATIONS
    parser.add_argument("--surfaces", type=int, default=None, metavar="K",
                        help="number of surface units in the hardware (default: the scene's "
                             "surfaces)")
    parser.add_argument("--spheres", type=int, default=None, metavar="N",
                        help="the first N surface units are sphere units (default: the "
                             "scene's spheres)")
    parser.add_argument("--rotation", choices=ROTATIONS, default="canonical",
                        help="form of V_g = A·V_v (default canonical)")
    parser.add_argument("--horizontal", type=int, default=None, metavar="N",
                        help="the N surface units after the sphere units draw only "
                             "horizontal planes, G = V_y (default: the scene's horizontal "
                             "planes that follow its spheres)")
    parser.add_argument("--objects", type=int, default=None, metavar="N",
                        help="number of object units (default: the scene's objects)")
    parser.add_argument("--slabs", type=int, default=None, metavar="S",
                        help="slabs of every object unit (default: each of the scene's objects' "
                             "own, and the largest of them, or 3, for further units)")
    parser.add_argument("--no-colour", action="store_true",
                        help="the processor without its colour stage: it outputs the geometry "
                             "alone, and the pictures are drawn by the host")
    parser.add_argument("--video", choices=("none", "dvi"), default="none",
                        help="dvi: a DVI output, TMDS-encoded lanes (default none)")
    parser.add_argument("--clocks-per-pixel", type=int, default=1, metavar="N",
                        help="clocks the processor spends on each pixel, each unit serving N "
                             "of the scene's surfaces or objects (default 1)")
    parser.add_argument("--taps", type=int, default=None, metavar="M",
                        help="the colour stage's anisotropic taps a pixel, one a clock: 0 for "
                             "the isotropic filter, or a power of two up to N (default: the "
                             "largest, 0 at N = 1)")


def _refuse_undrawable(processor, scene):
    """Refuse a scene the processor cannot draw, as the simulator would."""
    from ..host import check_timing, frame_registers_for, register_values
    check_timing(processor, scene.timing)
    register_values(processor.register_map, frame_registers_for(processor, scene),
                    scene.timing)


def _refuse_long_run(frames, timing):
    """Refuse more ``frames`` of ``timing`` than a run of :data:`RUN_CYCLES_LIMIT` holds."""
    most = max(2, RUN_CYCLES_LIMIT // timing.frame_cycles)
    if frames > most:
        raise CommandError(f"--frames {frames}: at most {most} frames of {timing.h_total}x"
                           f"{timing.v_total} cycles; a run simulates at most "
                           f"{RUN_CYCLES_LIMIT} cycles, keeping the output of each in memory")


def cmd_sim(args):
    from ..host import program_for
    from golden.psnr import REFERENCE_SAMPLES
    from ..simulation import simulate_program
    from .outputs import REFERENCE_CACHE, reference_cached, summary, write_outputs
    from .progress import Progress
    frames = args.frames if args.frames is not None else 1 + (args.video != "none")
    if frames < 1 + (args.video != "none"):
        raise CommandError(f"--frames {frames}: must be at least 1" if args.video == "none"
                           else f"--frames {frames}: --video {args.video} needs at least 2, "
                                f"a frame after the first vsync pulse on the wire")
    if args.out == "":
        raise CommandError("--out '': must name a directory")
    _refuse_unwritable("--out", args.out, directory=True)
    window = None
    if args.vcd is not None:
        suffixes = (".vcd", ".fst") if args.backend == "verilator" else (".vcd",)
        if not _named(args.vcd, *suffixes):
            raise CommandError(f"--vcd {args.vcd!r}: the {args.backend} backend writes "
                               f"{' or '.join(suffixes)} files")
        _refuse_unwritable("--vcd", args.vcd)
    if args.vcd_window is not None:
        if args.vcd is None:
            raise CommandError(f"--vcd-window {args.vcd_window!r}: only with --vcd FILE, the "
                               f"waveform it cuts")
        try:
            first, last = (int(x) for x in args.vcd_window.split(":"))
        except ValueError:
            first, last = 0, -1
        if not 0 <= first < last:
            raise CommandError(f"--vcd-window {args.vcd_window!r}: must be FIRST:LAST cycles "
                               f"with 0 <= FIRST < LAST")
        window = (first, last)
    scene = _load_scene(args)
    _refuse_long_run(frames, scene.timing)
    processor = hardware_from_arguments(args, scene)
    program = program_for(processor, [scene] * frames)
    if window is not None and window[1] > program.cycles:
        raise CommandError(f"--vcd-window {args.vcd_window!r}: must be FIRST:LAST cycles with "
                           f"0 <= FIRST < LAST <= {program.cycles}, the cycles of this run")
    result = simulate_program(processor, program, args.backend, vcd=args.vcd,
                              vcd_window=window, progress=Progress("golden model"))
    psnr = not args.no_psnr and processor.texture is not None
    computing = psnr and not reference_cached(scene)
    if computing:
        print(f"computing the PSNR's reference of this scene, {REFERENCE_SAMPLES}x"
              f"{REFERENCE_SAMPLES} rays a pixel, once: it is kept in {REFERENCE_CACHE} "
              f"(--no-psnr skips the measure)", file=sys.stderr)
    with _writing("--out", args.out):
        written = write_outputs(result, scene, args.out, video=args.video == "dvi", psnr=psnr,
                                progress=Progress("reference") if computing else None)
        if args.backend == "verilator":
            from ..simulation.verilator_backend import verilator_build
            verilog = verilator_build(processor).verilog
            shutil.copyfile(verilog, Path(args.out) / "cpproc.v")
            memories = sorted(verilog.parent.glob("*.hex"))
            for memory in memories:
                shutil.copyfile(memory, Path(args.out) / memory.name)
            written.append("cpproc.v (the Verilog simulated" +
                           (f", with the {len(memories)} .hex files its memories read)"
                            if memories else ")"))
    print(summary(result.report))
    print(f"wrote {args.out}/: {', '.join(written)}")
    video_ok = result.report.get("dvi", {"ok": True})["ok"]
    return 0 if result.report["mismatches"] == 0 and video_ok else 1


def cmd_texture(args):
    from hdl.colour import texture_banks
    if args.out == "":
        raise CommandError("--out '': must name a directory")
    _refuse_unwritable("--out", args.out, directory=True)
    texture = _load_scene(args).shading.texture
    out = Path(args.out)
    with _writing("--out", args.out):
        out.mkdir(parents=True, exist_ok=True)
        for d, level in enumerate(texture.levels):
            save_png(level, out / f"level{d}.png")
    banks, _ = texture_banks(texture)
    words = sorted({len(bank) for bank in banks.values()}, reverse=True)
    print(f"wrote {args.out}/level0.png .. level{len(texture.levels) - 1}.png: "
          f"{texture.source}, {texture.size}x{texture.size} texels of {texture.texel_m:g} m "
          f"down to 2x2; the hardware holds them in 8 block RAMs of "
          f"{' and '.join(f'{n:,}' for n in words)} words of 24 bits")
    return 0


def cmd_verilog(args):
    from amaranth.back import verilog
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", args.top):
        raise CommandError(f"--top {args.top!r}: must be a Verilog identifier (letters, digits "
                           f"and _, not starting with a digit)")
    if not _named(args.out, ".v", fold_case=True):
        raise CommandError(f"--out {args.out!r}: must name a .v file")
    _refuse_unwritable("--out", args.out)
    scene = _load_scene(args)
    processor = hardware_from_arguments(args, scene)
    _refuse_undrawable(processor, scene)
    text = verilog.convert(processor.build(), name=args.top)
    with _writing("--out", args.out):
        _output_path(args.out).write_text(text)
    print(f"wrote {args.out}: top module {args.top}, latency {processor.latency} cycles")
    return 0


def cmd_fly(args):
    from ..simulation import simulate
    from .fly import flight_path, write_animation
    from .outputs import summary
    from .progress import Progress
    if args.frames < 2:
        raise CommandError(f"--frames {args.frames}: a fly-through needs at least 2 frames")
    if not _named(args.out, ".gif", fold_case=True):
        raise CommandError(f"--out {args.out!r}: must name a .gif file")
    _refuse_unwritable("--out", args.out)
    _refuse_keys_without_terminal(args)
    scene = _load_scene(args)
    _refuse_long_run(args.frames, scene.timing)
    if args.path is not None:
        from golden.path import load_path
        scenes = load_path(args.path).scenes(scene, args.frames)
    elif args.keys:
        scenes = _flown_from_keys(scene, args.frames)
    else:
        scenes = flight_path(scene, args.frames)
    result = simulate(hardware_from_arguments(args, scene), scenes, backend=args.backend,
                      progress=Progress("golden model"))
    print(summary(result.report))
    with _writing("--out", args.out):
        write_animation(result, scenes, _output_path(args.out))
    print(f"wrote {args.out}: {len(result.frames)} frames")
    return 0 if result.report["mismatches"] == 0 else 1


def _refuse_keys_without_terminal(args):
    if not args.keys:
        return
    if args.path is not None:
        raise CommandError("--keys and --path: fly from the keyboard or along a path, not both")
    from .keys import KeyboardError, require_terminal
    try:
        require_terminal()
    except KeyboardError as e:
        raise CommandError(str(e)) from None


def _flown_from_keys(scene, frames):
    """``fly --keys``: the flight recorded from the keyboard at the animation's frame rate, a
    line of its state shown as it goes; the hardware draws it afterwards."""
    from .fly import ANIMATION_FPS
    from .keys import state_line

    def show(k, flight):
        print(f"\rframe {k}/{frames - 1}: {state_line(flight)}   ", end="", flush=True)
    scenes = _keyboard_flight(scene, frames, ANIMATION_FPS,
                              f"flying {frames} frames at {ANIMATION_FPS} frames/s", show)
    print()
    if len(scenes) < 2:
        raise CommandError("--keys: the flight ended before its second frame")
    return scenes


def _keyboard_flight(scene, frames, fps, header, show):
    """The scenes flown from the keyboard from ``scene``, up to ``frames`` at ``fps``
    (``sim.app.keys.fly_from``), after a line of ``header`` and the keys."""
    from golden.flight import Flight, fly
    from .keys import Keyboard, KeyboardError, fly_from, help_line
    try:
        with Keyboard() as keyboard:
            print(f"{header}: {help_line()}")
            return fly_from(Flight(scene), keyboard, frames, fps, fly, show=show)
    except KeyboardError as e:
        raise CommandError(str(e)) from None


def _refuse_core_clock(n, pixel_clock, target, name):
    """Refuse N clocks a pixel whose core clock is beyond what the processor closes on
    ``target`` (a ``sim.fpga.synth.Target``), named ``name``."""
    if n * pixel_clock > target.default_freq_mhz:
        raise CommandError(f"--clocks-per-pixel {n}: {n} clocks of the {pixel_clock:g} MHz pixel "
                           f"clock need {n * pixel_clock:g} MHz, beyond the "
                           f"{target.default_freq_mhz:g} MHz that the {name}'s processor "
                           f"can close (docs/synthesis.md); give at most "
                           f"{max(1, int(target.default_freq_mhz // pixel_clock))}")


def cmd_synth(args):
    from ..fpga.synth import BUDGET_MHZ, SynthError, megahertz, summary, synthesize, target_named
    try:
        target = target_named(args.target)
    except ValueError as e:
        raise CommandError(f"--target: {e}") from None
    try:
        freq = target.default_freq_mhz if args.freq is None else megahertz(args.freq)
    except ValueError as e:
        raise CommandError(f"--freq: {e}") from None
    if freq > FREQ_LIMIT_MHZ:
        raise CommandError(f"--freq: the requested frequency must be at most "
                           f"{FREQ_LIMIT_MHZ:g} MHz, not {args.freq!r}")
    out = args.out if args.out is not None else str(Path("build", "synth", args.target))
    if out == "":
        raise CommandError("--out '': must name a directory")
    _refuse_unwritable("--out", out, directory=True)
    scene = _load_scene(args)
    processor = hardware_from_arguments(args, scene)
    _refuse_undrawable(processor, scene)
    n, pixel_clock = processor.clocks_per_pixel, scene.timing.pixel_clock_mhz
    _refuse_core_clock(n, pixel_clock, target, args.target)
    from .progress import Stages
    stages = Stages()
    try:
        report = synthesize(processor.build(), args.target, freq, out,
                            pixel_clock_mhz=pixel_clock, clocks_per_pixel=n, progress=stages)
    except OSError as e:
        raise CommandError(f"--out {out!r}: {e.strerror}") from None
    except SynthError as e:
        raise CommandError(str(e)) from None
    finally:
        stages.done()
    print(summary(report))
    print(f"\nwrote {out}/report.json, summary.md")
    fast = report["fmax_mhz"] is not None and report["fmax_mhz"] >= BUDGET_MHZ * n
    return 0 if report["fits"] and fast else 1


def cmd_board_build(args):
    from ..fpga.board import BoardError, build_board, summary
    from .board import board_scene, board_top
    from .progress import Stages
    out = args.out if args.out is not None else str(Path("build", "board", args.board))
    if out == "":
        raise CommandError("--out '': must name a directory")
    _refuse_unwritable("--out", out, directory=True)
    scene, mode = board_scene(args.scene, args.mode)
    stages = Stages()
    try:
        # Its top level refuses a serial rate the core clock cannot divide to, before any tool.
        _, fit = board_top(scene, mode, args.baud, args.board, args.clocks_per_pixel,
                           progress=lambda stage: stages(stage, 0))
        report = build_board(fit.scene, mode, out, board=args.board, baud=args.baud,
                             processor=fit.config, notes=fit.notes, progress=stages)
    except ValueError as e:
        raise CommandError(_option_named(str(e))) from None
    except BoardError as e:
        raise CommandError(str(e)) from None
    finally:
        stages.done()
    print(summary(report))
    print(f"\nwrote {out}/cpproc.bit, report.json, summary.md")
    return 0


def _frame_rate(timing):
    """Frames a second of ``timing``."""
    return timing.pixel_clock_mhz * 1e6 / timing.frame_cycles


def cmd_board_sim(args):
    import json
    from ..simulation.board import simulate_board
    from ..simulation.verilator_backend import VerilatorError
    from .board import board_scene, board_sim_summary, board_top
    from .fly import flight_path
    from .progress import Stages
    from .render import save_png
    if args.frames < 1:
        raise CommandError(f"--frames {args.frames}: must be at least 1, the picture at "
                           f"power-up")
    if args.out == "":
        raise CommandError("--out '': must name a directory")
    _refuse_unwritable("--out", args.out, directory=True)
    scene, mode = board_scene(args.scene, args.mode)
    path = None
    if args.path is not None:
        from golden.path import load_path
        path = load_path(args.path)
    _refuse_long_run(args.frames, scene.timing)
    stages = Stages()
    start = time.monotonic()
    progress = lambda stage: stages(stage, time.monotonic() - start)
    try:
        top, fit = board_top(scene, mode, args.baud, args.board, args.clocks_per_pixel,
                             progress=progress)
        scene = fit.scene
        if path is not None:
            fps = _frame_rate(scene.timing)
            frames = max(args.frames, int(path.duration_s * fps) + 1)
            flown = path.scenes(scene, frames)[:args.frames - 1]
        else:
            flown = flight_path(scene, args.frames)[1:]
        run = simulate_board(top, args.board, scene, flown, progress=progress)
    except ValueError as e:
        raise CommandError(_option_named(str(e))) from None
    except VerilatorError as e:
        raise CommandError(str(e)) from None
    finally:
        stages.done()
    with _writing("--out", args.out):
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        for k, image in enumerate(run.images):
            save_png(image, out / f"decoded_{k:03d}.png")
        (out / "report.json").write_text(json.dumps(run.report, indent=2) + "\n")
        (out / "summary.md").write_text(f"\n## {mode}: the top level simulated pin to pin, "
                                        f"{len(run.images)} frames (`cpproc board sim`)\n\n"
                                        + board_sim_summary(run.report) + "\n\n")
    print(board_sim_summary(run.report))
    print(f"wrote {args.out}/: decoded_000.png to decoded_{len(run.images) - 1:03d}.png (the "
          f"frames decoded from the TMDS pins), report.json, summary.md")
    return 0 if run.report["ok"] else 1


def cmd_board_fly(args):
    try:
        import serial
    except ImportError:
        raise CommandError("board fly needs pyserial for the serial port: pip install "
                           "pyserial (make installs it)") from None
    if args.frames < 2:
        raise CommandError(f"--frames {args.frames}: a flight needs at least 2 frames")
    _refuse_keys_without_terminal(args)
    try:
        # Opened before any work: a port that cannot be is refused at once.
        port = serial.serial_for_url(args.port, baudrate=args.baud)
    except (serial.SerialException, ValueError) as e:
        # pyserial repeats the OS's error number ahead of its message and of the OS's.
        reason = re.sub(r"\[Errno \d+\] ", "", str(e))
        raise CommandError(f"--port {args.port!r}: {reason}") from None
    with port:
        return _fly_board(args, port)


def _fly_board(args, port):
    """``board fly``'s flight, streamed to the open ``port``."""
    from .board import board_scene, board_top, flight_packets, stream_packets
    from .fly import flight_path
    scene, mode = board_scene(args.scene, args.mode)
    path = None
    if args.path is not None:
        from golden.path import load_path
        path = load_path(args.path)
    from .progress import Stages
    stages = Stages()
    try:
        top, fit = board_top(scene, mode, args.baud, args.board, args.clocks_per_pixel,
                             progress=lambda stage: stages(stage, 0))
    except ValueError as e:
        raise CommandError(_option_named(str(e))) from None
    finally:
        stages.done()
    scene = fit.scene
    timing = scene.timing
    fps = _frame_rate(timing)
    if args.keys:
        return _fly_board_keys(args, port, top, scene, fps)
    if path is not None:
        frames = max(2, int(path.duration_s * fps) + 1)
        scenes = path.scenes(scene, frames)
    else:
        scenes = flight_path(scene, args.frames)
    packets = flight_packets(top, scenes)
    start = time.monotonic()
    written = stream_packets(port, packets, [n / fps for n in range(len(packets))])
    print(f"streamed {len(packets)} frames, {written} bytes, to {args.port} at "
          f"{args.baud} baud in {time.monotonic() - start:.1f} s ({fps:.2f} frames/s)")
    return 0


def _fly_board_keys(args, port, top, scene, fps):
    """``board fly --keys``: each frame's packet streamed as the keyboard flies it, at the
    board's frame rate."""
    from .board import flight_packets
    from .keys import latency_line, state_line
    state = {"scene": scene, "bytes": port.write(flight_packets(top, [scene])[0]),
             "largest": 0, "send_s": 0.0}

    def show(k, flight):
        # The registers that differ from the frame before, as a flight path's packets are.
        start = time.monotonic()
        packet = flight_packets(top, [state["scene"], flight.scene])[1]
        state["bytes"] += port.write(packet)
        state["send_s"] = max(state["send_s"], time.monotonic() - start)
        state["largest"] = max(state["largest"], len(packet))
        state["scene"] = flight.scene
        print(f"\rframe {k}: {state_line(flight)}   ", end="", flush=True)
    start = time.monotonic()
    scenes = _keyboard_flight(scene, args.frames, fps, f"flying at {fps:.2f} frames/s", show)
    port.flush()
    print(f"\nstreamed {len(scenes)} frames, {state['bytes']} bytes, to {args.port} at "
          f"{args.baud} baud in {time.monotonic() - start:.1f} s ({fps:.2f} frames/s)")
    print(latency_line(fps, state["largest"], args.baud, state["send_s"]))
    return 0


def _add_board_command(commands):
    from ..fpga.board import BOARDS
    from .board import BOARD_MODES
    board = commands.add_parser(
        "board", help="the ULX3S bitstream, and flights streamed to it",
        description="Build the ULX3S bitstream of the processor for a scene, or "
                    "stream a flight's frame registers to the board over its serial port.")
    actions = board.add_subparsers(dest="action", required=True, metavar="ACTION")
    build = actions.add_parser(
        "build", help="the bitstream and its timing report",
        description="Synthesize, place and route the board's top level (PLL, processor with "
                    "its colour stage, DVI on the GPDI port, the UART register bridge) with "
                    "the YoWASP tools, nextpnr with no allow-fail flag; write DIR/cpproc.bit, "
                    "report.json and summary.md. Exit status 2 if timing fails.")
    fly = actions.add_parser(
        "fly", help="stream a flight's registers to the board",
        description="Stream each frame's registers, one packet a frame at the mode's frame "
                    "rate, to the board over its serial port, for a flight path or the "
                    "built-in fly-through.")
    sim = actions.add_parser(
        "sim", help="the board's top level simulated pin to pin",
        description="Simulate the board's top level in Verilator from its serial rx pin to "
                    "its TMDS pins: the picture at power-up, then each frame of a flight sent "
                    "as a packet on the rx pin. The pins are decoded as a monitor would and "
                    "checked against the golden model; writes DIR/decoded_NNN.png and "
                    "report.json. Exit status 1 if a check fails.")
    for parser in (build, fly, sim):
        parser.add_argument("scene", nargs="?", default=None, metavar="SCENE",
                            help="scene file; the built-in default scene when omitted")
        parser.add_argument("--mode", choices=BOARD_MODES, default=None,
                            help="video mode (default: the scene's; another mode redraws the "
                                 "scene on its screen with the same field of view)")
        parser.add_argument("--baud", type=int, default=1_000_000,
                            help="the serial line's rate (default 1000000)")
        parser.add_argument("--clocks-per-pixel", type=int, default=None, metavar="N",
                            help="the processor's clocks a pixel, its core clock N times the "
                                 "pixel clock, each unit serving N of the scene's surfaces or "
                                 "objects (default: the fewest with which the scene fits the "
                                 "board)")
        parser.add_argument("--board", choices=BOARDS, default="ulx3s-85f",
                            help="the ULX3S, by its FPGA (default ulx3s-85f); the processor "
                                 "is the smallest that fits it, as the build reports")
        parser.set_defaults(command_parser=parser)
    build.add_argument("--out", default=None, metavar="DIR",
                       help="output directory (default build/board/BOARD)")
    build.set_defaults(run=cmd_board_build)
    fly.add_argument("--port", required=True, metavar="PORT",
                     help="the serial port (/dev/ttyUSB0, COM3, or a pyserial URL)")
    fly.add_argument("--path", default=None, metavar="FILE",
                     help="a flight path (CSV or TOML, golden/path.py)")
    fly.add_argument("--frames", type=int, default=600, metavar="N",
                     help="frames of the built-in fly-through without --path, and the most "
                          "of a flight from the keyboard (default 600)")
    fly.add_argument("--keys", action="store_true",
                     help="fly from the keyboard in this terminal, each frame streamed as it "
                          "is flown (golden/flight.py)")
    fly.set_defaults(run=cmd_board_fly)
    sim.add_argument("--path", default=None, metavar="FILE",
                     help="a flight path (CSV or TOML, golden/path.py) for the frames after "
                          "the first, at the mode's frame rate from its start (default: the "
                          "built-in fly-through)")
    sim.add_argument("--frames", type=int, default=2, metavar="N",
                     help="frames simulated, the picture at power-up the first (default 2)")
    sim.add_argument("--out", default=str(Path("build", "board-sim")), metavar="DIR",
                     help="output directory (default build/board-sim)")
    sim.set_defaults(run=cmd_board_sim)


def _add_synth_command(commands):
    from ..fpga.synth import BUDGET_MHZ, TARGETS
    synth = commands.add_parser(
        "synth", help="synthesize, place and route the processor for an FPGA",
        description=f"Synthesize the processor with yosys and place and route it with nextpnr "
                    f"for an FPGA; write DIR/report.json and summary.md with the cells, the "
                    f"device utilisation and the achieved Fmax against the scene's pixel clock "
                    f"and the {BUDGET_NS:g} ns budget. Exit status 1 if it does not fit or its "
                    f"Fmax is below {BUDGET_MHZ:g} MHz.")
    synth.add_argument("scene", nargs="?", default=None, metavar="SCENE",
                       help="scene file (TOML, see docs/scene.md) whose pixel clock the Fmax is "
                            "compared with; the built-in default scene when omitted")
    # A plain string, not choices=, so that a wrong name gets this command's one-line error.
    synth.add_argument("--target", required=True, metavar="|".join(TARGETS),
                       help="the FPGA")
    synth.add_argument("--freq", default=None, metavar="MHZ",
                       help="frequency requested from nextpnr (default: " + ", ".join(
                           f"{t.default_freq_mhz:g} for {name}" for name, t in TARGETS.items())
                       + ")")
    synth.add_argument("--out", default=None, metavar="DIR",
                       help="output directory (default: build/synth/TARGET)")
    add_hardware_arguments(synth)
    synth.set_defaults(run=cmd_synth)


def _add_golden_command(commands):
    golden = commands.add_parser("golden", help="trace a frame with the golden model",
                                 description="Trace a frame with the float reference or the "
                                             "bit-exact fixed-point model.")
    _scene_argument(golden)
    golden.add_argument("--model", choices=("float", "fixed"), default="fixed",
                        help="which golden model (default: fixed)")
    golden.add_argument("--out", required=True, metavar="FILE.npz",
                        help="write x, y, z, lam, hit, surface, oor, face arrays here")
    golden.add_argument("--png", metavar="FILE", help="also draw the frame as a PNG")
    golden.set_defaults(run=cmd_golden)


def _add_accuracy_command(commands):
    accuracy = commands.add_parser("accuracy", help="fixed-point error against the float "
                                                    "reference",
                                   description="Check the fixed-point model's points against "
                                               "the accuracy rule: within 1/8 px on the screen "
                                               "and 1/8 lambda·pitch of the surface; exit "
                                               "status 1 if any scene breaks it.")
    _scene_argument(accuracy)
    accuracy.add_argument("--random", type=int, default=0, metavar="N",
                          help="also measure N seeded random scenes and show the worst")
    accuracy.add_argument("--objects", type=int, default=0, metavar="N",
                          help="also measure N seeded random scenes of objects on the ground "
                               "(a runway, buildings, a hill) and show the worst")
    accuracy.add_argument("--seed", type=int, default=2026, help="seed of the random scenes")
    accuracy.add_argument("--sweep", action="store_true",
                          help="also measure the dense sweep of docs/accuracy.md (altitudes "
                               "1 m-12 km over a plane and the earth, rays 1e-9 rad off the "
                               "horizon)")
    accuracy.set_defaults(run=cmd_accuracy)


def _add_sim_command(commands):
    from ..simulation import BACKENDS, DEFAULT_BACKEND
    sim = commands.add_parser("sim", help="simulate the hardware and compare with the golden "
                                          "model",
                              description="Run whole frames of the scene on the processor in "
                                          "a simulator, compare every pixel, cycle and sync "
                                          "signal with the bit-exact golden model, and write "
                                          "DIR/frame.npz, frame.png, diff.png and report.json. "
                                          "Exit status 1 on any mismatch.")
    _scene_argument(sim)
    sim.add_argument("--backend", choices=sorted(BACKENDS), default=DEFAULT_BACKEND,
                     help=f"simulator (default: {DEFAULT_BACKEND})")
    sim.add_argument("--out", default="build/sim", metavar="DIR",
                     help="output directory (default: build/sim)")
    sim.add_argument("--frames", type=int, default=None, metavar="N",
                     help="frames to run back to back (default 1; with --video dvi, 2)")
    sim.add_argument("--vcd", metavar="FILE", help="write a waveform")
    sim.add_argument("--vcd-window", metavar="FIRST:LAST",
                     help="only these cycles in the waveform")
    sim.add_argument("--no-psnr", action="store_true",
                     help="skip the PSNR of the texture filtering, and reference.png (the "
                          "supersampled reference is computed once per scene and cached in "
                          "build/reference/)")
    add_hardware_arguments(sim)
    sim.set_defaults(run=cmd_sim)


def _add_fly_command(commands):
    from ..simulation import BACKENDS, DEFAULT_BACKEND
    fly = commands.add_parser("fly", help="a fly-through drawn by the hardware model",
                              description="Fly the aircraft along a path (a flight path file, "
                                          "or forward, climbing, banking into a turn and out), "
                                          "draw every frame on "
                                          "the hardware model, check each against the golden "
                                          "model, and write an animated GIF. Exit status 1 on "
                                          "any mismatch.")
    _scene_argument(fly)
    fly.add_argument("--frames", type=int, default=30, metavar="N",
                     help="frames (default 30)")
    fly.add_argument("--out", default="build/fly.gif", metavar="FILE.gif",
                     help="the animation (default build/fly.gif)")
    fly.add_argument("--path", default=None, metavar="FILE",
                     help="fly this flight path (CSV or TOML of time, position and attitude, "
                          "golden/path.py), its frames evenly spaced in time, instead of the "
                          "built-in one")
    fly.add_argument("--keys", action="store_true",
                     help="fly from the keyboard in this terminal (golden/flight.py: w/s "
                          "pitch, a/d roll, q/e yaw, r/f throttle, x to end), then draw it")
    fly.add_argument("--backend", choices=sorted(BACKENDS), default=DEFAULT_BACKEND,
                     help=f"simulator (default: {DEFAULT_BACKEND})")
    add_hardware_arguments(fly)
    fly.set_defaults(run=cmd_fly)


def _add_verilog_command(commands):
    verilog = commands.add_parser("verilog", help="write the processor's Verilog",
                                  description="Write the synthesizable Verilog of the top "
                                              "level for the scene's configuration.")
    _scene_argument(verilog)
    verilog.add_argument("--out", required=True, metavar="FILE.v")
    verilog.add_argument("--top", default="cpproc", help="top module name (default cpproc)")
    add_hardware_arguments(verilog)
    verilog.set_defaults(run=cmd_verilog)


def _add_texture_command(commands):
    texture = commands.add_parser(
        "texture", help="write the texture's mip levels as the hardware holds them",
        description="Write every mip level of the scene's texture (its [shading] texture, or "
                    "the built-in one) as DIR/level0.png (the image) to levelN.png (2x2), "
                    "each texel the rounded mean of four of the level before, as the colour "
                    "stage's block RAMs hold them.")
    _scene_argument(texture)
    texture.add_argument("--out", required=True, metavar="DIR", help="output directory")
    texture.set_defaults(run=cmd_texture)


def build_parser():
    parser = _Parser(
        prog="cpproc", description="A cycle-accurate model of a real-time ray-casting special "
                                   "processor for flight-simulator visual systems.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (_add_golden_command, _add_accuracy_command, _add_sim_command,
                _add_fly_command, _add_verilog_command, _add_texture_command,
                _add_synth_command):
        add(commands)
    for command in commands.choices.values():
        command.set_defaults(command_parser=command)
    _add_board_command(commands)
    return parser


def main(argv=None):
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        # Named by the command's parser, as its other errors are, not by the top level's.
        args.command_parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        return args.run(args)
    except (SceneError, CommandError) as e:
        print(f"{args.command_parser.prog}: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        where = f"{e.filename}: " if e.filename is not None else ""
        print(f"{args.command_parser.prog}: error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        # Imported here: the backend imports the hardware, which most commands never need.
        from ..simulation.verilator_backend import VerilatorError
        if not isinstance(e, VerilatorError):
            raise
        print(f"{args.command_parser.prog}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

"""Bad input to every command: unreadable or wrong scene files, option values of the wrong type,
out of range or huge, unknown options, outputs that cannot be written. Each is refused with one
line naming the option or field, the value and what is allowed, exit status 2, before any work and
with nothing written."""

import os
import tomllib
from pathlib import Path

import pytest

from golden.objects import OBJECT_LIMIT, SLAB_LIMIT
from golden.scene import (DEFAULT_SCENE_TOML, SCENE_FILE_LIMIT_BYTES, SURFACE_LIMIT,
                          PIXEL_CLOCK_LIMIT_MHZ, default_scene, parse_scene)
from sim.app import cli
from sim.app.cli import main
from tests.test_cli import SMALL_SCENE


# Each command with the arguments it needs, its outputs inside the test's directory. Every case
# but the last, a full disk, fails before a frame is traced, a processor simulated or synthesis
# started.
COMMANDS = {
    "golden": ["--out", "f.npz"],
    "accuracy": [],
    "sim": ["--backend", "amaranth", "--out", "out"],
    "fly": ["--backend", "amaranth", "--out", "f.gif"],
    "verilog": ["--out", "f.v"],
    "synth": ["--target", "ecp5-25k", "--out", "synth"],
}


@pytest.fixture(autouse=True)
def in_tmp_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("small.toml").write_text(SMALL_SCENE)
    Path("file.txt").write_text("not a directory\n")
    Path("dir.npz").mkdir()


def _files():
    return sorted(str(p) for p in Path(".").rglob("*"))


def _refused(capsys, argv):
    """Run ``cpproc argv``; return its one line of error, having checked that it is one line
    headed by the command, with exit status 2 and nothing written."""
    before = _files()
    try:
        status = main(argv)
    except SystemExit as e:
        status = e.code
    out, err = capsys.readouterr()
    command = next((arg for arg in argv if arg in COMMANDS), None)
    assert status == 2, (status, out, err)
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith(f"cpproc {command}: error: " if command else "cpproc: error: "), err
    assert "Traceback" not in out + err
    assert _files() == before, "an output was written"
    return err[:-1].split(": error: ", 1)[1]


def _scene_with(toml):
    Path("s.toml").write_text(toml)
    return "s.toml"


def _unreadable(path):
    path.write_text(DEFAULT_SCENE_TOML)
    path.chmod(0)
    if os.access(path, os.R_OK):
        pytest.skip("running as a user who reads any file (root)")


# Scene files that cannot be read as a scene: name -> (make it, the message after "PATH: ").
SCENE_FILES = {
    "missing": (lambda p: None, "cannot read the scene file: No such file or directory"),
    "directory": (lambda p: p.mkdir(), "cannot read the scene file: Is a directory"),
    "unreadable": (_unreadable, "cannot read the scene file: Permission denied"),
    "empty": (lambda p: p.write_text(""),
              "an empty scene, no fields: a scene has aircraft, eye, screen, surface and timing"),
    "only_comments": (lambda p: p.write_text("# nothing yet\n\n"),
                      "an empty scene, no fields: a scene has aircraft, eye, screen, surface and "
                      "timing"),
    "binary": (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00"),
               "not UTF-8 text (byte 0x89 at offset 0); a scene file is TOML, which is UTF-8"),
    "not_toml": (lambda p: p.write_text("hello world\n"),
                 "not valid TOML: Expected '=' after a key in a key/value pair (at line 1, "
                 "column 7)"),
    "nul_byte": (lambda p: p.write_bytes(b"a = 1\x00\n"),
                 "not valid TOML: Expected newline or end of document after a statement (at "
                 "line 1, column 6)"),
    "too_large": (lambda p: p.write_text("#" * SCENE_FILE_LIMIT_BYTES + "\n"),
                  f"larger than {SCENE_FILE_LIMIT_BYTES} bytes: a scene file is a few kilobytes "
                  f"of TOML"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", SCENE_FILES)
def test_scene_file_that_cannot_be_read(capsys, command, case):
    make, message = SCENE_FILES[case]
    path = Path("scene.toml")
    make(path)
    assert _refused(capsys, [command, str(path), *COMMANDS[command]]) == f"{path}: {message}"


@pytest.mark.parametrize("command", COMMANDS)
def test_empty_scene_name(capsys, command):
    assert _refused(capsys, [command, "", *COMMANDS[command]]) == \
        "SCENE '': must name a scene file, or be left out for the default scene"


_SURFACE = '\n[[surface]]\nkind = "horizontal"\nheight_m = -1.0\n'
_CLOCK = "pixel_clock_mhz = 25.0"

# Scene files that are TOML but not a scene: wrong types, NaN, values too large for the formats
# or for the hardware (the loader's own cases are in tests/test_scene.py).
SCENE_FIELDS = {
    "section_not_a_table": (
        "eye = 3\n" + DEFAULT_SCENE_TOML.replace("[eye]\noffset_m = [0.5, 1.2, -0.3]", ""),
        "eye = 3: must be a table"),
    "section_array_of_tables": (
        DEFAULT_SCENE_TOML.replace("[screen]", "[[screen]]"),
        "screen = [{'width_px': 640, 'height_px': 480, 'pixel_pitch_m': 0.000625, "
        "'center_m': [1.5, 1.2, -0.3]}]: must be a table"),
    "surface_not_tables": (
        'surface = "ground"\n' + DEFAULT_SCENE_TOML.split("[[surface]]")[0],
        "surface = 'ground': at least one [[surface]] table is required"),
    "surface_a_number": (
        "surface = [1]\n" + DEFAULT_SCENE_TOML.split("[[surface]]")[0],
        "surface[0] = 1: must be a table"),
    "too_many_surfaces": (
        SMALL_SCENE + _SURFACE * SURFACE_LIMIT,
        f"surface: {SURFACE_LIMIT + 1} [[surface]] tables: a scene has at most "
        f"{SURFACE_LIMIT}, each drawn by a surface unit of its own"),
    "pixel_clock_huge": (
        SMALL_SCENE.replace(_CLOCK, "pixel_clock_mhz = 1e300"),
        f"timing.pixel_clock_mhz = 1e+300: must be at most {PIXEL_CLOCK_LIMIT_MHZ:g} MHz, a "
        f"period of at least {1000 / PIXEL_CLOCK_LIMIT_MHZ:g} ns"),
    "pixel_clock_just_too_fast": (
        SMALL_SCENE.replace(_CLOCK, f"pixel_clock_mhz = {PIXEL_CLOCK_LIMIT_MHZ * 1.001!r}"),
        f"timing.pixel_clock_mhz = {PIXEL_CLOCK_LIMIT_MHZ * 1.001!r}: must be at most "
        f"{PIXEL_CLOCK_LIMIT_MHZ:g} MHz, a period of at least "
        f"{1000 / PIXEL_CLOCK_LIMIT_MHZ:g} ns"),
    "pixel_clock_nan": (
        SMALL_SCENE.replace(_CLOCK, "pixel_clock_mhz = nan"),
        "timing.pixel_clock_mhz = nan: must be a finite number of MHz"),
    "nan_in_a_vector": (
        DEFAULT_SCENE_TOML.replace("position_m = [0.0, 300.0, 0.0]",
                                   "position_m = [0.0, nan, 0.0]"),
        "aircraft.position_m = [0.0, nan, 0.0]: must be 3 finite numbers in metres, each within "
        "±65536"),
    "huge_integer": (
        DEFAULT_SCENE_TOML.replace("width_px = 640", f"width_px = {10 ** 30}"),
        f"screen.width_px = {10 ** 30}: must be a positive integer number of pixels, at most "
        f"4096"),
    "string_for_a_number": (
        DEFAULT_SCENE_TOML.replace("height_m = 0.0", 'height_m = "0"'),
        "surface[0].height_m = '0': must be a finite number of metres within ±65536"),
}


@pytest.mark.parametrize("command", ["golden", "sim"])
@pytest.mark.parametrize("case", SCENE_FIELDS)
def test_scene_field_of_the_wrong_type_or_size(capsys, command, case):
    toml, message = SCENE_FIELDS[case]
    assert _refused(capsys, [command, _scene_with(toml), *COMMANDS[command]]) == \
        f"s.toml: {message}"


# Option values of the wrong type: argparse's own error, on one line.
WRONG_TYPE = [
    (["sim", "--frames", "abc"], "argument --frames: invalid int value: 'abc'"),
    (["fly", "--frames", "2.5"], "argument --frames: invalid int value: '2.5'"),
    (["verilog", "--surfaces", "1e3"], "argument --surfaces: invalid int value: '1e3'"),
    (["sim", "--spheres", ""], "argument --spheres: invalid int value: ''"),
    (["synth", "--horizontal", "two"], "argument --horizontal: invalid int value: 'two'"),
    (["accuracy", "--random", "many"], "argument --random: invalid int value: 'many'"),
    (["accuracy", "--objects", "2.0"], "argument --objects: invalid int value: '2.0'"),
    (["verilog", "--objects", "x"], "argument --objects: invalid int value: 'x'"),
    (["synth", "--slabs", "three"], "argument --slabs: invalid int value: 'three'"),
    (["accuracy", "--seed", "1.5"], "argument --seed: invalid int value: '1.5'"),
    (["sim", "--frames"], "argument --frames: expected one argument"),
]


@pytest.mark.parametrize("argv, message", WRONG_TYPE, ids=lambda x: "_".join(x)
                         if isinstance(x, list) else None)
def test_option_of_the_wrong_type(capsys, argv, message):
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == message


_WINDOW = "must be FIRST:LAST cycles with 0 <= FIRST < LAST"

# Option values out of their range.
OUT_OF_RANGE = [
    (["sim", "--frames", "0"], "--frames 0: must be at least 1"),
    (["sim", "--frames", "-5"], "--frames -5: must be at least 1"),
    (["fly", "--frames", "1"], "--frames 1: a fly-through needs at least 2 frames"),
    (["accuracy", "--random", "-1"],
     f"--random -1: must be a number of scenes, 0 to {cli.RANDOM_SCENES_LIMIT}"),
    (["accuracy", "--random", "2", "--seed", "-1"], "--seed -1: must be an integer, 0 or more"),
    (["accuracy", "--objects", "-2"],
     f"--objects -2: must be a number of scenes, 0 to {cli.RANDOM_SCENES_LIMIT}"),
    (["verilog", "--objects", "-1"],
     f"--objects -1: must be a number of object units, from the scene's 0 objects to "
     f"{OBJECT_LIMIT}"),
    (["synth", "--objects", str(OBJECT_LIMIT + 1)],
     f"--objects {OBJECT_LIMIT + 1}: must be a number of object units, from the scene's 0 "
     f"objects to {OBJECT_LIMIT}"),
    (["sim", "--objects", "1", "--slabs", "0"],
     f"--slabs 0: must be a number of slabs per object unit, from the scene's largest "
     f"object's 1 to {SLAB_LIMIT}"),
    (["verilog", "--objects", "1", "--slabs", str(SLAB_LIMIT + 1)],
     f"--slabs {SLAB_LIMIT + 1}: must be a number of slabs per object unit, from the scene's "
     f"largest object's 1 to {SLAB_LIMIT}"),
    (["verilog", "--surfaces", "0"],
     f"--surfaces 0: must be a number of surface units, 1 to {SURFACE_LIMIT}"),
    (["sim", "--surfaces", "-3"],
     f"--surfaces -3: must be a number of surface units, 1 to {SURFACE_LIMIT}"),
    (["verilog", "--spheres", "-1"],
     "--spheres -1: must be a number of sphere units in [0, 1], no more than the surface units"),
    (["fly", "--surfaces", "3", "--spheres", "4"],
     "--spheres 4: must be a number of sphere units in [0, 3], no more than the surface units"),
    (["synth", "--horizontal", "-1"],
     "--horizontal -1: must be a number of units in [0, 1], the 1 surface units less the 0 "
     "sphere units"),
    (["sim", "--surfaces", "3", "--spheres", "1", "--horizontal", "3"],
     "--horizontal 3: must be a number of units in [0, 2], the 3 surface units less the 1 "
     "sphere units"),
    (["sim", "--clocks-per-pixel", "0"],
     "--clocks-per-pixel 0: must be a number of clocks per pixel, 1 to 8"),
    (["verilog", "--clocks-per-pixel", "9"],
     "--clocks-per-pixel 9: must be a number of clocks per pixel, 1 to 8"),
    # 6 x 25.175 MHz: just beyond what the ECP5 closes.
    (["synth", "--clocks-per-pixel", "6"],
     "--clocks-per-pixel 6: 6 clocks of the 25.175 MHz pixel clock need 151.05 MHz, beyond the "
     "150 MHz that the ecp5-25k's processor can close (docs/synthesis.md); give at most 5"),
    (["synth", "--freq", "0"],
     "--freq: the requested frequency must be a positive number of MHz, not '0'"),
    (["synth", "--freq", "-1"],
     "--freq: the requested frequency must be a positive number of MHz, not '-1'"),
    (["synth", "--freq", "nan"],
     "--freq: the requested frequency must be a positive number of MHz, not 'nan'"),
    (["synth", "--freq", "inf"],
     "--freq: the requested frequency must be a positive number of MHz, not 'inf'"),
    (["synth", "--freq", "abc"],
     "--freq: the requested frequency must be a positive number of MHz, not 'abc'"),
    (["verilog", "--top", "1abc"],
     "--top '1abc': must be a Verilog identifier (letters, digits and _, not starting with a "
     "digit)"),
    (["verilog", "--top", ""],
     "--top '': must be a Verilog identifier (letters, digits and _, not starting with a "
     "digit)"),
    (["sim", "--vcd", "w.vcd", "--vcd-window", "abc"], f"--vcd-window 'abc': {_WINDOW}"),
    (["sim", "--vcd", "w.vcd", "--vcd-window", "5"], f"--vcd-window '5': {_WINDOW}"),
    (["sim", "--vcd", "w.vcd", "--vcd-window", "1:2:3"], f"--vcd-window '1:2:3': {_WINDOW}"),
    (["sim", "--vcd", "w.vcd", "--vcd-window", "10:5"], f"--vcd-window '10:5': {_WINDOW}"),
    (["sim", "--vcd", "w.vcd", "--vcd-window", "7:7"], f"--vcd-window '7:7': {_WINDOW}"),
    (["sim", "--vcd", "w.vcd", "--vcd-window=-1:5"], f"--vcd-window '-1:5': {_WINDOW}"),
    (["sim", "--vcd", "w.vcd", "--vcd-window", ""], f"--vcd-window '': {_WINDOW}"),
    (["sim", "--vcd-window", "0:10"],
     "--vcd-window '0:10': only with --vcd FILE, the waveform it cuts"),
    (["sim", "--clocks-per-pixel", "4", "--taps", "3"],
     "--taps 3: must be 0 (the isotropic filter) or a power of two from 2 to the clocks a "
     "pixel, 4"),
    (["sim", "--taps", "2"],
     "--taps 2: must be 0 (the isotropic filter) or a power of two from 2 to the clocks a "
     "pixel, 1"),
    (["sim", "--clocks-per-pixel", "2", "--taps", "2", "--rotation", "incremental"],
     "--taps 2: the anisotropic filter reads A's registers, which rotation 'incremental' does "
     "not have: use 'canonical' or 'first_column', or give 0"),
]


@pytest.mark.parametrize("argv, message", OUT_OF_RANGE, ids=lambda x: "_".join(x)
                         if isinstance(x, list) else None)
def test_option_out_of_range(capsys, argv, message):
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == message


def _most_frames(timing):
    return cli.RUN_CYCLES_LIMIT // timing.frame_cycles


def _huge():
    default = default_scene().timing
    small = parse_scene(tomllib.loads(SMALL_SCENE)).timing
    limit = cli.RUN_CYCLES_LIMIT
    return [
        (["sim", "--frames", str(10 ** 9)],
         f"--frames {10 ** 9}: at most {_most_frames(default)} frames of 800x525 cycles; a run "
         f"simulates at most {limit} cycles, keeping the output of each in memory"),
        (["sim", "small.toml", "--frames", str(_most_frames(small) + 1)],
         f"--frames {_most_frames(small) + 1}: at most {_most_frames(small)} frames of 40x27 "
         f"cycles; a run simulates at most {limit} cycles, keeping the output of each in "
         f"memory"),
        (["fly", "--frames", str(_most_frames(default) + 1)],
         f"--frames {_most_frames(default) + 1}: at most {_most_frames(default)} frames of "
         f"800x525 cycles; a run simulates at most {limit} cycles, keeping the output of each "
         f"in memory"),
        (["accuracy", "--random", str(cli.RANDOM_SCENES_LIMIT + 1)],
         f"--random {cli.RANDOM_SCENES_LIMIT + 1}: must be a number of scenes, 0 to "
         f"{cli.RANDOM_SCENES_LIMIT}"),
        *[([command, "--surfaces", str(surfaces)],
           f"--surfaces {surfaces}: must be a number of surface units, 1 to {SURFACE_LIMIT}")
          for command in ("sim", "fly", "verilog", "synth")
          for surfaces in (SURFACE_LIMIT + 1, 10 ** 6)],
        (["synth", "--freq", "1e9"],
         f"--freq: the requested frequency must be at most {cli.FREQ_LIMIT_MHZ:g} MHz, not "
         f"'1e9'"),
        (["synth", "--freq", "1e400"],
         "--freq: the requested frequency must be a positive number of MHz, not '1e400'"),
    ]


HUGE = _huge()


@pytest.mark.parametrize("argv, message", HUGE, ids=lambda x: "_".join(x)[:40]
                         if isinstance(x, list) else None)
def test_huge_value_is_refused_up_front(capsys, argv, message):
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == message


@pytest.mark.parametrize("window", [lambda cycles: f"0:{10 ** 18}",
                                    lambda cycles: f"{cycles}:{cycles + 1}",
                                    lambda cycles: f"{10 ** 9}:{10 ** 9 + 1}"],
                         ids=["last_huge", "first_at_the_end", "both_huge"])
@pytest.mark.parametrize("backend", ["amaranth", "verilator"])
def test_waveform_window_beyond_the_run(capsys, window, backend):
    from hdl.processor import processor_for
    from sim.host import program_for
    scene = parse_scene(tomllib.loads(SMALL_SCENE))
    cycles = program_for(processor_for(scene), [scene]).cycles
    window = window(cycles)
    assert _refused(capsys, ["sim", "small.toml", "--backend", backend, "--out", "out",
                             "--vcd", "w.vcd", "--vcd-window", window]) == \
        f"--vcd-window '{window}': {_WINDOW} <= {cycles}, the cycles of this run"


# Unknown options, choices and commands, and missing arguments.
UNKNOWN = [
    *[([command, *COMMANDS[command], "--frobnicate"], "unrecognized arguments: --frobnicate")
      for command in COMMANDS],
    (["golden", "small.toml", "other.toml", "--out", "f.npz"],
     "unrecognized arguments: other.toml"),
    (["--frobnicate", "verilog", "--out", "f.v"], "unrecognized arguments: --frobnicate"),
    (["golden"], "the following arguments are required: --out"),
    (["verilog"], "the following arguments are required: --out"),
    (["synth"], "the following arguments are required: --target"),
    (["synth", "--target", "xc7a35t"],
     "--target: unknown target 'xc7a35t'; choose one of ecp5-12k, ecp5-25k, ecp5-45k, "
     "ecp5-85k, ice40-up5k"),
    ([], "the following arguments are required: COMMAND"),
]


@pytest.mark.parametrize("argv, message", UNKNOWN, ids=lambda x: "_".join(x)[:40]
                         if isinstance(x, list) else None)
def test_unknown_or_missing_option(capsys, argv, message):
    assert _refused(capsys, argv) == message


# argparse words its choices differently across Python versions: the option and the value.
CHOICES = [(["golden", "--out", "f.npz", "--model", "double"], "--model", "double"),
           (["sim", "--backend", "iverilog"], "--backend", "iverilog"),
           (["fly", "--out", "f.gif", "--backend", "iverilog"], "--backend", "iverilog"),
           (["verilog", "--out", "f.v", "--rotation", "sideways"], "--rotation", "sideways"),
           (["render"], "COMMAND", "render")]


@pytest.mark.parametrize("argv, option, value", CHOICES, ids=lambda x: "_".join(x)[:40]
                         if isinstance(x, list) else None)
def test_invalid_choice(capsys, argv, option, value):
    message = _refused(capsys, argv)
    assert message.startswith(f"argument {option}: invalid choice: '{value}'"), message


# Output paths that cannot name the output: the wrong suffix, or none.
SUFFIXES = [
    (["golden", "--out", "f.txt"], "--out 'f.txt': must name a .npz file"),
    (["golden", "--out", "f.NPZ"], "--out 'f.NPZ': must name a .npz file"),
    (["golden", "--out", ".npz"], "--out '.npz': must name a .npz file"),
    (["golden", "--out", "f.npz/"], "--out 'f.npz/': must name a .npz file"),
    (["golden", "--out", ""], "--out '': must name a .npz file"),
    (["golden", "--out", "f.npz", "--png", "f.jpg"], "--png 'f.jpg': must name a .png file"),
    (["golden", "--out", "f.npz", "--png", ""], "--png '': must name a .png file"),
    (["fly", "--out", "f.png"], "--out 'f.png': must name a .gif file"),
    (["fly", "--out", ""], "--out '': must name a .gif file"),
    (["verilog", "--out", "f.sv"], "--out 'f.sv': must name a .v file"),
    (["verilog", "--out", ""], "--out '': must name a .v file"),
    (["sim", "--out", ""], "--out '': must name a directory"),
    (["synth", "--target", "ecp5-25k", "--out", ""], "--out '': must name a directory"),
    (["sim", "--backend", "amaranth", "--vcd", "w.fst"],
     "--vcd 'w.fst': the amaranth backend writes .vcd files"),
    (["sim", "--backend", "verilator", "--vcd", "w.ghw"],
     "--vcd 'w.ghw': the verilator backend writes .vcd or .fst files"),
    (["sim", "--vcd", ""], "--vcd '': the amaranth backend writes .vcd files"),
]


@pytest.mark.parametrize("argv, message", SUFFIXES, ids=lambda x: "_".join(x)[:40]
                         if isinstance(x, list) else None)
def test_output_of_the_wrong_name(capsys, argv, message):
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == message


# Output paths that cannot be written where they point: through a file, a directory for a file,
# a file for a directory.
PLACES = [
    *[([command, *extra, option, path], f"{option} '{path}': 'file.txt' is a file, not a "
                                        f"directory")
      for command, extra, option, path in (
          ("golden", [], "--out", "file.txt/f.npz"),
          ("golden", [], "--png", "file.txt/deeper/f.png"),
          ("sim", [], "--out", "file.txt/out"),
          ("sim", [], "--vcd", "file.txt/w.vcd"),
          ("fly", [], "--out", "file.txt/f.gif"),
          ("verilog", [], "--out", "file.txt/f.v"),
          ("synth", ["--target", "ecp5-25k"], "--out", "file.txt/synth"))],
    (["golden", "--out", "dir.npz"], "--out 'dir.npz': is a directory; must name a file"),
    (["sim", "--out", "file.txt"], "--out 'file.txt': is a file; must name a directory"),
    (["synth", "--target", "ecp5-25k", "--out", "file.txt"],
     "--out 'file.txt': is a file; must name a directory"),
]


@pytest.mark.parametrize("argv, message", PLACES, ids=lambda x: "_".join(x)[:40]
                         if isinstance(x, list) else None)
def test_output_that_cannot_be_written_there(capsys, argv, message):
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == message


@pytest.mark.parametrize("argv, message", [
    (["fly", "--out", "dir.gif"], "--out 'dir.gif': is a directory; must name a file"),
    (["verilog", "--out", "dir.v"], "--out 'dir.v': is a directory; must name a file"),
    (["golden", "--out", "f.npz", "--png", "dir.png"],
     "--png 'dir.png': is a directory; must name a file"),
    (["sim", "--vcd", "dir.vcd"], "--vcd 'dir.vcd': is a directory; must name a file"),
], ids=lambda x: "_".join(x)[:40] if isinstance(x, list) else None)
def test_directory_where_a_file_is_written(capsys, argv, message):
    Path(argv[-1]).mkdir()
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == message


@pytest.mark.parametrize("argv, option, path", [
    (["golden", "--out", "ro/f.npz"], "--out", "ro/f.npz"),
    (["golden", "--out", "f.npz", "--png", "ro/sub/f.png"], "--png", "ro/sub/f.png"),
    (["sim", "--out", "ro/out"], "--out", "ro/out"),
    (["sim", "--vcd", "ro/w.vcd"], "--vcd", "ro/w.vcd"),
    (["fly", "--out", "ro/f.gif"], "--out", "ro/f.gif"),
    (["verilog", "--out", "ro/f.v"], "--out", "ro/f.v"),
    (["synth", "--out", "ro/synth"], "--out", "ro/synth"),
], ids=lambda x: "_".join(x)[:40] if isinstance(x, list) else None)
def test_output_without_permission(capsys, argv, option, path):
    Path("ro").mkdir(mode=0o555)
    if os.access("ro", os.W_OK):
        pytest.skip("running as a user who writes anywhere (root)")
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == \
        f"{option} '{path}': 'ro' is not writable"


@pytest.mark.parametrize("option, path", [("--out", "f.npz"), ("--png", "f.png")])
def test_output_refused_by_the_file_system_names_the_option(capsys, monkeypatch, option, path):
    # A failure the checks before the work cannot foresee: a full disk.
    import errno

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), path)

    monkeypatch.setattr("golden.frame.Frame.save" if option == "--out" else
                        "sim.app.cli.save_png", full)
    assert _refused(capsys, ["golden", "small.toml", "--out", "f.npz", "--png", "f.png"]) == \
        f"{option} '{path}': {os.strerror(errno.ENOSPC)}"


def test_fewer_units_than_the_scene_has_surfaces(capsys, tmp_path):
    scene = tmp_path / "three.toml"
    scene.write_text(SMALL_SCENE + _SURFACE * 2)
    assert _refused(capsys, ["verilog", str(scene), "--out", "f.v", "--surfaces", "2"]) == (
        "--surfaces 2: the scene has 3 surfaces, each drawn by a unit of its own; give at "
        "least 3, or leave it out")



AIRFIELD = str(Path(__file__).parent.parent / "scenes" / "airfield.toml")


@pytest.mark.parametrize("argv, message", [
    (["verilog", AIRFIELD, "--objects", "3"],
     f"--objects 3: must be a number of object units, from the scene's 4 objects to "
     f"{OBJECT_LIMIT}"),
    (["sim", AIRFIELD, "--slabs", "4"],
     f"--slabs 4: must be a number of slabs per object unit, from the scene's largest "
     f"object's 5 to {SLAB_LIMIT}"),
], ids=["fewer_units_than_objects", "fewer_slabs_than_an_object"])
def test_object_units_the_scene_does_not_fit(capsys, argv, message):
    command = argv[0]
    assert _refused(capsys, [command, *COMMANDS[command], *argv[1:]]) == message

"""The Verilator backend: Amaranth's output stream cycle for cycle, whole frames against the
golden model, its build cache, its waveforms, and lint of the processor's Verilog."""

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from amaranth.back import verilog

from golden.formats import Formats
from golden.scene import default_scene, load_scene, parse_scene
from hdl.processor import ProcessorConfig, processor_for
from sim.simulation.amaranth_backend import run_amaranth
from sim.app.cli import main
from sim.simulation.compare import compare
from sim.host import program_for
from sim.simulation import simulate
from sim.simulation.stream import unpack, words_per_cycle
from sim.simulation.verilator_backend import build_key, run_verilator, verilator_build, verilator_command
from tests.conftest import small_scene


SCENES = Path(__file__).parent.parent / "scenes"
GROUND = dict(kind="horizontal", height_m=0.0)
RIDGE = dict(kind="plane", normal=[0.0, 1.0, 0.6], d_m=120.0)

# name: the scenes of the program, one frame each
PROGRAMS = {
    "level_two_surfaces": [small_scene(pitch_deg=0.0, roll_deg=0.0, yaw_deg=0.0,
                                       surfaces=[GROUND, RIDGE])],
    "steep_bank": [small_scene(pitch_deg=-5.0, roll_deg=70.0, yaw_deg=0.0,
                               surfaces=[RIDGE, GROUND])],
    "scene_changes_between_frames": [
        small_scene(pitch_deg=-4.0, roll_deg=-50.0, yaw_deg=10.0, position_m=[0.0, 200.0, 0.0],
                    surfaces=[RIDGE, GROUND]),
        small_scene(pitch_deg=10.0, roll_deg=150.0, yaw_deg=0.0, surfaces=[GROUND, RIDGE])],
}

#: Lint warnings of Amaranth's Verilog that say nothing about the design, and why.
ACCEPTED_LINT = {
    "UNUSEDSIGNAL": "Amaranth declares every intermediate signal, and bits of it go unread",
    "PROCASSINIT": "Amaranth gives each register its init value in its declaration",
    "DECLFILENAME": "one file holds every module of the hierarchy",
    "CASEINCOMPLETE": "decoders assign their default before the case, which has no default",
}
#: WIDTHTRUNC is accepted only in this form: Amaranth writes ``value == 0`` as ``!value``.
LOGNOT = re.compile(r"^Logical operator LOGNOT expects 1 bit on the LHS")


@pytest.fixture(scope="module")
def processor():
    return ProcessorConfig()


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_same_stream_as_amaranth(processor, name):
    program = program_for(processor, PROGRAMS[name])
    want, _ = run_amaranth(processor, program)
    got, _ = run_verilator(processor, program)
    layout = processor.output_layout
    assert got.dtype == np.uint64
    assert got.shape == want.shape == (program.cycles, words_per_cycle(layout))
    differ = np.flatnonzero(np.any(got != want, axis=1))
    assert differ.size == 0, f"first differing cycle {differ[0]} of {differ.size}"
    # The case draws sky and ground, and both surfaces.
    fields = unpack(got, layout)
    hit = fields["hit"] & fields["de"]
    assert 0 < hit.sum() < fields["de"].sum()
    assert set(fields["surface"][hit.astype(bool)].tolist()) == {0, 1}


def test_default_frame_matches_golden(processor):
    result = simulate(processor, [default_scene()], backend="verilator")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert result.report["pixels_checked"] == 640 * 480
    assert len(result.frames) == 1


def test_fly_through_matches_golden(processor, default_doc):
    scenes = []
    for i in range(4):
        default_doc["aircraft"].update(position_m=[60.0 * i, 300.0 - 40.0 * i, -25.0 * i],
                                       yaw_deg=30.0 + 4.0 * i, pitch_deg=-3.0 - 2.0 * i,
                                       roll_deg=5.0 + 12.0 * i)
        scenes.append(parse_scene(default_doc, f"<fly-through frame {i}>"))
    result = simulate(processor, scenes, backend="verilator")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    assert result.report["pixels_checked"] == 4 * 640 * 480
    assert len(result.frames) == 4
    for a, b in zip(result.frames, result.frames[1:]):
        assert not np.array_equal(a.x, b.x, equal_nan=True)


def test_build_is_cached(processor):
    build = verilator_build(processor)
    stamp = build.executable.stat().st_mtime_ns
    again = verilator_build(processor)
    assert not again.built and again.executable == build.executable
    # The same configuration built anew; and a new scene, which only the program carries.
    twin = verilator_build(ProcessorConfig())
    assert not twin.built and twin.executable == build.executable
    assert build.verilog.read_text() == verilog.convert(ProcessorConfig().build(), name="cpproc")
    run_verilator(processor, program_for(processor, [small_scene(pitch_deg=-45.0)]))
    assert build.executable.stat().st_mtime_ns == stamp


@pytest.mark.parametrize("scene_file", ["approach.toml", "cruise.toml"])
def test_ecp5_multipliers_match_golden(scene_file):
    # The netlist elaborated for ECP5, each partial product a MULT18X18D with its registers
    # (sim/simulation/models/MULT18X18D.v), draws the same full frame, bit for bit and cycle for cycle.
    scene = load_scene(SCENES / scene_file)
    processor = ProcessorConfig(surfaces=max(2, len(scene.surfaces)),
                                spheres=sum(not s.is_plane for s in scene.surfaces))
    program = program_for(processor, [scene])
    words, _ = run_verilator(processor, program, family="ecp5")
    comparison = compare(unpack(words, processor.output_layout), program, processor.formats,
                         processor.latency)
    assert comparison.mismatches == 0, comparison.first
    assert comparison.pixels_checked == scene.width_px * scene.height_px
    text = verilator_build(processor, family="ecp5").verilog.read_text()
    assert text.count("MULT18X18D") > 0 and "MULT18X18D" not in \
        verilator_build(processor).verilog.read_text()


def test_build_key_names_the_configuration():
    keys = {build_key(p) for p in (ProcessorConfig(), ProcessorConfig(surfaces=3),
                                   ProcessorConfig(Formats(lam_frac=16)),
                                   ProcessorConfig(rotation="incremental"))}
    assert len(keys) == 4 and build_key(ProcessorConfig()) == build_key(ProcessorConfig())
    assert build_key(ProcessorConfig(), "--trace") not in keys


def test_unity_files_include_every_file_once_however_many(tmp_path):
    # Thousands of files, as Verilator writes for the airfield with -fno-inline: their names
    # are longer than one command line of a shell may be.
    from sim.simulation.verilator_backend import JOBS, UNITY_BYTES, _unity_files
    obj_dir = tmp_path / "obj_dir"
    obj_dir.mkdir()
    fast = [f"Vx_with_a_name_as_long_as_verilator_writes__{k}" for k in range(5000)]
    slow = ["Vx__Slow", "Vx__Syms__Slow"]
    for name in fast + slow:
        (obj_dir / f"{name}.cpp").write_text(f"// {name}\n" + " " * (UNITY_BYTES // 1000))
    (tmp_path / "harness.cpp").write_text("int main() {}\n")
    (obj_dir / "Vx.mk").write_text(
        f"VM_CLASSES_FAST += {' '.join(fast[:-1])}\nVM_SUPPORT_FAST += {fast[-1]}\n"
        f"VM_CLASSES_SLOW += {slow[0]}\nVM_SUPPORT_SLOW += {slow[1]}\n"
        "VM_USER_CLASSES = harness\nVM_USER_DIR = ..\n")
    arguments = _unity_files(obj_dir, "Vx")
    units = {level: dict(a.split("=", 1) for a in arguments if "=" in a)[f"VM_CLASSES_{level}"]
             .split() for level in ("FAST", "SLOW")}
    # About 5 MB of fast C++: JOBS files; the slow files' few bytes, one.
    assert (len(units["FAST"]), len(units["SLOW"])) == (JOBS, 1)
    included = {level: [line for unit in names
                        for line in (obj_dir / f"{unit}.cpp").read_text().splitlines()]
                for level, names in units.items()}
    assert sorted(included["FAST"]) == sorted([f'#include "{n}.cpp"' for n in fast] +
                                              ['#include "../harness.cpp"'])
    assert sorted(included["SLOW"]) == sorted(f'#include "{n}.cpp"' for n in slow)


def test_a_failing_or_missing_make_is_a_verilator_error(tmp_path, monkeypatch):
    from sim.simulation.verilator_backend import (VerilatorError, _build_step, _runtime_key,
                                                  _unity_files)
    (tmp_path / "Vx.mk").write_text("$(error the makefile is broken)\n")
    with pytest.raises(VerilatorError, match=r"^Verilator build: make failed \(exit status 2\): "
                                             r".*the makefile is broken"):
        _unity_files(tmp_path, "Vx")
    with pytest.raises(VerilatorError, match=r"^Verilator build: make failed .*broken"):
        _runtime_key(["make", "-C", str(tmp_path), "-f", "Vx.mk"])
    # No make on the machine: the PATH holds this directory alone.
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(VerilatorError, match=r"^Verilator build: cannot run make: No such file"):
        _unity_files(tmp_path, "Vx")
    with open(tmp_path / "build.log", "w") as log, \
            pytest.raises(VerilatorError, match=r"^Verilator build: cannot run make: No such"):
        _build_step(tmp_path, log, ["make", "-C", str(tmp_path)])


def test_optimization_level_has_a_key_of_its_own_and_is_checked(monkeypatch, tmp_path):
    from sim.simulation import verilator_backend
    assert verilator_backend.OPT_LEVEL == "-O1"         # tests/conftest.py's
    key = build_key(ProcessorConfig())
    monkeypatch.setattr(verilator_backend, "MAKE_VARIABLES",
                        tuple(v.replace("-O1", "-O2") for v in verilator_backend.MAKE_VARIABLES))
    assert build_key(ProcessorConfig()) != key
    monkeypatch.setattr(verilator_backend, "OPT_LEVEL", "-O7")
    with pytest.raises(RuntimeError, match=r"^CPPROC_VERILATOR_OPT='-O7': the C\+\+ "
                                           r"optimization level of Verilator builds must be "
                                           r"one of -O0, -O1, -O2, -O3, -Os$"):
        verilator_backend.cached_build(tmp_path, "k", {}, [], "V")


def _flip(words, cycle, bit):
    bad = words.copy()
    bad[cycle, bit // 64] ^= np.uint64(1 << bit % 64)
    return bad


@pytest.mark.parametrize("field", ["lam", "hsync"])
def test_comparison_catches_one_corrupted_word(processor, field):
    program = program_for(processor, [small_scene()])
    words, _ = run_verilator(processor, program)
    layout = processor.output_layout
    fields = unpack(words, layout)
    assert compare(fields, program, processor.formats, processor.latency).ok
    if field == "lam":
        # An active pixel that hits, where lambda is checked.
        cycle = int(np.flatnonzero(fields["de"] & fields["hit"])[100])
        bit = layout["lam"].offset
    else:
        # The first blanking cycle of the frame, where only the sync signals are checked.
        start = program.frame_starts()[0] + processor.latency
        cycle = start + int(np.flatnonzero(fields["de"][start:] == 0)[0])
        bit = layout["tag"].offset + layout["tag"].shape["hsync"].offset
    wrong = compare(unpack(_flip(words, cycle, bit), layout), program, processor.formats,
                    processor.latency)
    assert wrong.mismatches == 1
    assert (wrong.first[0]["cycle"], wrong.first[0]["field"]) == (cycle, field)


def test_every_field_unpacks_as_python_slices_it():
    # Random words, each field cut from the whole row as one Python integer. The layout of a
    # processor with colour and DVI has signed and unsigned fields across two words.
    layout = processor_for(default_scene(), video="dvi").output_layout
    n = words_per_cycle(layout)
    rng = np.random.default_rng(7)
    words = rng.integers(0, 1 << 63, size=(200, n), dtype=np.int64).view(np.uint64) * \
        np.uint64(2) + rng.integers(0, 2, size=(200, n)).astype(np.uint64)
    stream = unpack(words, layout)
    assert {"x", "r", "tmds0"} <= set(stream) and any(
        offset // 64 != (offset + width - 1) // 64 for offset, width, _ in
        stream._fields.values())
    for name, (offset, width, signed) in stream._fields.items():
        for row, got in zip(words, stream[name]):
            value = (sum(int(w) << (64 * k) for k, w in enumerate(row)) >> offset) % (1 << width)
            if signed and value >> (width - 1):
                value -= 1 << width
            assert got == value, name


def test_vcd_window(processor, tmp_path):
    program = program_for(processor, [small_scene()])
    plain, _ = run_verilator(processor, program)
    first = program.frame_starts()[0] + processor.latency
    last = first + 9
    vcd = tmp_path / "w.vcd"
    words, _ = run_verilator(processor, program, vcd=vcd, vcd_window=(first, last))
    assert np.array_equal(words, plain)
    text = vcd.read_text()
    assert "$timescale 1ps $end" in text
    size = processor.output_layout.size
    assert re.search(rf"\$var wire +{size} \S+ out \[{size - 1}:0\] \$end", text)
    # Each cycle: its state, then the rising edge half a period later.
    period = round(program.timing.period_ns * 1000)
    times = [int(line[1:]) for line in text.splitlines() if line.startswith("#")]
    assert times == [t * period + half for t in range(first, last + 1)
                     for half in (0, period // 2)]


def test_fst_waveform(processor, tmp_path):
    program = program_for(processor, [small_scene()])
    fst = tmp_path / "w.fst"
    try:
        run_verilator(processor, program, vcd=fst, vcd_window=(0, 50))
    except RuntimeError as error:
        if "LZ4 headers" not in str(error):
            raise
        pytest.skip(str(error))
    assert fst.read_bytes()[:1] == b"\x00"  # the FST header block


def test_waveform_errors(processor):
    program = program_for(processor, [small_scene()])
    with pytest.raises(ValueError, match=r"^waveform 'w\.gtkw': must end in \.vcd or \.fst for "
                                         r"Verilator$"):
        run_verilator(processor, program, vcd="w.gtkw")
    with pytest.raises(ValueError, match=re.escape(
            f"waveform window (20, 10): must have 0 <= first <= last and first below the run's "
            f"{program.cycles} cycles")):
        run_verilator(processor, program, vcd="w.vcd", vcd_window=(20, 10))


def test_cpproc_verilog_writes_a_top_module_that_lints_without_errors(tmp_path, capsys):
    verilog = tmp_path / "x.v"
    assert main(["verilog", "--out", str(verilog)]) == 0
    capsys.readouterr()
    text = verilog.read_text()
    assert re.search(r"^module cpproc\(", text, re.M)
    assert "reg_we" in text and "run" in text
    result = subprocess.run([verilator_command(), "--lint-only", "-Wall", "-Wno-WIDTHEXPAND",
                             "-Wno-fatal", "--top-module", "cpproc", str(verilog)],
                            capture_output=True, text=True)
    log = result.stdout + result.stderr
    assert result.returncode == 0, log
    assert "%Error" not in log
    warnings = re.findall(r"^%Warning-(\w+): [^:]+:\d+:\d+: (.*)$", log, re.MULTILINE)
    unexpected = [(code, message) for code, message in warnings
                  if code not in ACCEPTED_LINT
                  and not (code == "WIDTHTRUNC" and LOGNOT.match(message))]
    assert not unexpected, unexpected

"""The ULX3S top level (``hdl.board.top.ULX3STop``) simulated pin to pin in Verilator: serial
bits into its rx pin, the TMDS pairs out of its serializers, and the LEDs.

The Verilog is the board's own: the netlist the board's Amaranth platform writes for yosys
(``sim.fpga.board``), its vendor primitives replaced by the behavioural models of
:data:`MODELS`. The harness (``harness/board.cpp``) generates the PLL's four output clocks at the
ratio of the instance's own dividers, read from the netlist, in steps of half a period of the
PLL's oscillator. It records the TMDS pins at every half period of the bit clock; this module
cuts the bits into symbols where the clock lane says a symbol begins, and checks them twice
over against the golden model of the packets sent:

- **cycle for cycle:** the symbol the serializers took at each edge of the pixel clock equals
  the golden TMDS symbol of the core's output in the cycle that edge ends
  (``sim.simulation.compare.expected_stream``);
- **as a monitor sees it:** ``sim.video.dvi``, which knows nothing of the encoder, finds every
  symbol valid and DC-balanced, recovers the scene's video timing and sync polarity, and its
  frames are the golden frames.

The LEDs' record gives the PLL's lock, the heartbeat and the bridge's packet counts.

Golden cycle 0 is the core's first cycle out of reset: the PLL's LOCK rises at
:data:`LOCK_CYCLES` core clock periods and a half, and the reset synchronizer
(``amaranth.lib.cdc.ResetSynchronizer``, two stages) holds the core in reset for two core clock
edges after it. Inputs of golden cycle t change in the middle of that cycle's core clock period.
"""

import bisect
import hashlib
import re
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from golden.shading import COLOUR_FIELDS
from golden.tmds import SYMBOL_BITS

from golden.scene import SceneError

from ..host import frame_packets, program_for, serial_bits, serial_program
from ..video import dvi
from .compare import expected_stream
from .verilator_backend import (BUILD_ROOT, COMMON_FLAGS, MAKE_VARIABLES, MODELS as CORE_MODELS,
                                VerilatorError, cached_build, design_key, memories_from_files,
                                _verilator_version)


__all__ = ["MODELS", "LOCK_CYCLES", "RESET_EDGES", "BoardRun", "pll_dividers", "board_build",
           "run_board", "symbols_from_pins", "simulate_board"]

HERE = Path(__file__).resolve().parent
HARNESS = HERE / "harness" / "board.cpp"
#: The vendor primitives of the top level, as behavioural models: the PLL, the reset's global
#: buffer, the serializers' output registers, the I/O buffers and flip-flops, and the core's
#: multipliers and RAMs.
MODELS = tuple(HERE / "models" / f"{name}.v" for name in
               ("EHXPLLL", "DCCA", "ODDRX1F", "IB", "OBZ", "FD1S3AX", "OFS1P3DX")) + \
    CORE_MODELS["ecp5"]

#: The top level's module in the platform's netlist, and the simulation's around it.
NETLIST_TOP = "cpproc"
SIM_TOP = "cpproc_board"
FLAGS = COMMON_FLAGS + ("--top-module", SIM_TOP, "--prefix", f"V{SIM_TOP}")

#: The PLL's outputs in the order of the harness's dividers.
PLL_OUTPUTS = ("CLKOP", "CLKOS", "CLKOS2", "CLKOS3")
#: Core clock periods before the PLL model's LOCK rises (in the middle of the next).
LOCK_CYCLES = 4
#: Core clock edges after LOCK rises at which the reset synchronizer still holds the core in
#: reset: its two stages.
RESET_EDGES = 2
#: The harness's input pins.
RX_PIN, BUTTON_PIN = 0, 1
#: The TMDS pins' bits in each of the harness's samples: lanes 0 to 2, then the clock lane.
CLOCK_LANE_BIT = 3


def _netlist(config, board):
    """The top level's Verilog as the board's platform writes it for the build."""
    from ..fpga.board import NAME, platform_of
    plan = platform_of(board).build(config.build(), name=NAME, do_build=False,
                                    debug_verilog=True)
    return plan.files[f"{NAME}.debug.v"]


#: The simulation top's name for each pin of the netlist's top: Verilator mangles a double
#: underscore. The LEDs are one vector, ``leds``.
PIN_NAMES = {"clk25_0__io": "clk25", "uart_0__rx__io": "rx", "uart_0__tx__io": "tx",
             "button_fire_0__io": "button", "hdmi_0__d__p": "tmds", "hdmi_0__clk__p": "tmds_clock",
             **{f"led_{i}__io": f"leds[{i}]" for i in range(8)}}


def _wrapper(text):
    """The simulation's top level: the netlist's top, its pins named by :data:`PIN_NAMES`,
    and the PLL model's clocks and lock as inputs of its own (``models/EHXPLLL.v``)."""
    header = re.search(rf"^module {NETLIST_TOP}\((.*?)\);$", text, re.MULTILINE)
    body = text[header.end():text.index("endmodule", header.end())]
    ports = [name.strip() for name in header.group(1).split(",")]
    unknown = sorted(set(ports) - set(PIN_NAMES))
    if unknown:
        raise VerilatorError(f"board simulation: the top level has a pin the harness does not "
                             f"know: {unknown[0]}")
    declarations = {name: f"{direction}{shape}" for direction, shape, name in re.findall(
        r"^\s*(input|output|inout)\b(.*?)(\S+)\s*;$", body, re.MULTILINE)}
    declared = sorted({PIN_NAMES[name].split("[")[0] for name in ports} - {"leds"})
    lines = [f"module {SIM_TOP}(pll_clk, pll_lock, leds, {', '.join(declared)});",
             "  input [3:0] pll_clk;", "  input pll_lock;", "  output [7:0] leds;"]
    lines += [f"  {declarations[name]}{PIN_NAMES[name]};" for name in ports
              if not PIN_NAMES[name].startswith("leds")]
    lines += [f"  {NETLIST_TOP} {NETLIST_TOP} (",
              ",\n".join(f"    .{name}({PIN_NAMES[name]})" for name in ports), "  );",
              "endmodule", ""]
    return "\n".join(lines)


def pll_dividers(text):
    """The dividers of the PLL's outputs (:data:`PLL_OUTPUTS`, 0 for one not enabled) and the
    index of the one that clocks the serializers, as the netlist's EHXPLLL instance gives
    them."""
    instance = re.search(r"^\s*EHXPLLL #\((.*?)\) \S+ \((.*?)\);", text, re.MULTILINE | re.DOTALL)
    if instance is None:
        raise VerilatorError("board simulation: the netlist has no EHXPLLL")
    parameters = dict(re.findall(r"\.(\w+)\((\S+?)\)", instance.group(1)))
    connections = dict(re.findall(r"\.(\w+)\((.*?)\)", instance.group(2)))
    dividers = []
    for name in PLL_OUTPUTS:
        enabled = parameters.get(f"{name}_ENABLE", '"DISABLED"') == '"ENABLED"'
        dividers.append(int(parameters[f"{name}_DIV"].split("'d")[-1]) if enabled else 0)
    bit = [k for k, name in enumerate(PLL_OUTPUTS) if connections.get(name, "").strip() in
           ("\\bit", "bit")]
    if len(bit) != 1:
        raise VerilatorError("board simulation: no EHXPLLL output drives the bit clock")
    return dividers, bit[0]


@dataclass(frozen=True)
class BoardBuild:
    """A compiled harness of the top level, whether this call compiled it, and the PLL's
    dividers and bit clock (:func:`pll_dividers`) in its netlist."""
    executable: Path
    built: bool
    dividers: tuple
    bit_clock: int


def board_build(config, board):
    """The compiled harness of ``config`` (``hdl.board.top.BoardConfig``) on ``board`` (a key of
    ``sim.fpga.board.BOARDS``), built unless it is in Verilator's cache (``build/verilator``).

    Raises
    ------
    VerilatorError
        If Verilator or the C++ compiler fails.
    """
    serial = config.serial
    key = hashlib.sha256("\0".join([
        design_key(config.processor), board, repr(config.clocks), repr(serial.serial),
        HARNESS.read_text(), Path(__file__).read_text(), *(m.read_text() for m in MODELS),
        _verilator_version(), " ".join(FLAGS), " ".join(MAKE_VARIABLES)]).encode()).hexdigest()
    key = f"board-{key[:20]}"

    def files():
        text, memories = memories_from_files(_netlist(config, board))
        files = {f"{SIM_TOP}.v": _wrapper(text), f"{NETLIST_TOP}.v": text, **memories}
        files.update({model.name: model.read_text() for model in MODELS})
        files[HARNESS.name] = HARNESS.read_text()
        return files

    path, built = cached_build(BUILD_ROOT, key, files, FLAGS, f"V{SIM_TOP}")
    dividers = (path.parent / "dividers.txt")
    if not dividers.exists():
        found, bit = pll_dividers((path.parent / f"{NETLIST_TOP}.v").read_text())
        dividers.write_text(" ".join(map(str, found + [bit])) + "\n")
    *found, bit = map(int, dividers.read_text().split())
    return BoardBuild(path, built, tuple(found), bit)


def _core_divider(build, clocks_per_pixel):
    """The divider of the PLL output that clocks the core: the pixel clock's (CLKOS2) at one
    clock a pixel, else CLKOS3 (``hdl.board.pll.PLLSettings``)."""
    return build.dividers[2 if clocks_per_pixel == 1 else 3]


def run_board(build, clocks_per_pixel, changes, cycles):
    """Run the harness of ``build`` for ``cycles`` golden cycles of the core, with the input
    ``changes`` [(cycle, pin, level)] (:data:`RX_PIN`, :data:`BUTTON_PIN`). Returns the pins'
    samples, one uint8 a half period of the bit clock (:data:`CLOCK_LANE_BIT`), the LEDs'
    changes [(step, leds)], the harness's steps per core clock period, the step of golden
    cycle 0's first edge, and the wall time of the run in seconds.

    Raises
    ------
    VerilatorError
        If the harness fails.
    """
    period = 2 * _core_divider(build, clocks_per_pixel)
    lock_step = LOCK_CYCLES * period + period // 2
    # The edge that ends the reset: the RESET_EDGES-th after LOCK.
    first = (LOCK_CYCLES + RESET_EDGES) * period
    # And the serializers' latency, a pixel or two, after the last.
    steps = first + (cycles + 3 * clocks_per_pixel) * period
    program = [len(changes), steps, lock_step, *build.dividers, build.bit_clock]
    for cycle, pin, level in sorted(changes):
        program += [first + cycle * period + period // 2, pin, level]
    with tempfile.TemporaryDirectory(prefix="cpproc-board-") as tmp:
        files = [Path(tmp) / name for name in ("program.bin", "pins.bin", "leds.bin")]
        np.array(program, dtype="<u8").tofile(files[0])
        start = time.perf_counter()
        result = subprocess.run([build.executable.resolve(), *files], capture_output=True,
                                text=True, cwd=build.executable.parent)
        seconds = time.perf_counter() - start
        if result.returncode != 0:
            raise VerilatorError(f"board harness failed (exit status {result.returncode}): "
                                 f"{result.stderr.strip()}")
        pins = np.fromfile(files[1], dtype=np.uint8)
        leds = np.fromfile(files[2], dtype="<u8").reshape(-1, 2)
    return pins, [tuple(map(int, row)) for row in leds], period, first, seconds


def symbols_from_pins(pins, bit_divider, pixel_divider, latency):
    """The symbols on the TMDS pins: (symbols, 3) for the lanes, and those of the clock lane,
    the one the serializers took at each edge of the pixel clock, bit 0 first.

    An edge of the pixel clock at step ``2 * pixel_divider * m`` is every fifth of the bit
    clock's; its symbol's bit 0 is on the wire ``latency`` bit clock periods later
    (``hdl.board.serializer.Serializer``), in the sample 10 m + 2 latency.
    """
    if 2 * pixel_divider != SYMBOL_BITS * bit_divider:
        raise VerilatorError(f"board simulation: the pixel clock's divider {pixel_divider} is "
                             f"not five times the bit clock's, {bit_divider}")
    start = 2 * latency
    count = (len(pins) - start) // SYMBOL_BITS
    bits = pins[start:start + count * SYMBOL_BITS].reshape(count, SYMBOL_BITS)
    weights = 1 << np.arange(SYMBOL_BITS)
    lanes = np.stack([((bits >> k & 1).astype(np.int64) * weights).sum(axis=1)
                      for k in range(3)], axis=-1)
    clock = ((bits >> CLOCK_LANE_BIT & 1).astype(np.int64) * weights).sum(axis=1)
    return lanes, clock


@dataclass
class BoardRun:
    """A run of the top level: ``report`` (what :func:`simulate_board` found), the symbols
    the lanes carried, one for each pixel clock edge from the first, the decoded frames, and
    the LEDs' changes."""
    report: dict
    symbols: np.ndarray
    images: list
    leds: list


def _timing_of(scene):
    t = scene.timing
    return dvi.VideoTiming(t.width, t.height, t.h_total, t.v_total, tuple(t.hsync),
                           tuple(t.vsync), *t.sync_high)


def _dropped_copy(run, serial, scenes, reset_scene):
    """The rx pin's changes of a copy of the last packet with a bit of its last data byte
    flipped, sent right after it: the bridge drops it."""
    previous = serial.processor.parameters["reset_registers"]
    packets, _ = frame_packets(serial.processor, scenes, serial.protocol, previous)
    bad = bytearray(packets[-1][1])
    bad[-3] ^= 0x01
    divisor = serial.serial["divisor"]
    after = run.rx.writes[-1][0] + SYMBOL_BITS * divisor
    changes, _ = serial_bits(bytes(bad), after, divisor)
    if changes[-1][0] + SYMBOL_BITS * divisor >= run.port.cycles:
        raise SceneError("serial: the last frame is too short for a dropped packet after "
                         "the last")
    return changes


def _window(lanes, clock, n, offset, program, processor, scene):
    """The check of the symbols of ``program`` (``sim.host.Program``, on the core's register
    port), whose golden cycle 0 is the core's cycle ``offset`` counted from its first out of
    reset: every symbol against the golden lanes, the clock lane's, and ``sim.video.dvi``'s
    decoding, timing and frames against ``scene``'s. Returns (report, images)."""
    from hdl.board.top import CLOCK_SYMBOL
    # Core clock edge j rises at step j * period, and edge first_edge ends the core's first
    # cycle out of reset; the pixel clock's edge m is the core clock's edge m N, and takes the
    # symbol of the cycle it ends, m N - first_edge.
    first_edge = LOCK_CYCLES + RESET_EDGES + 1 + offset
    m0 = -(-first_edge // n)
    cycles_at = np.arange(m0, len(lanes)) * n - first_edge
    cycles_at = cycles_at[cycles_at < program.cycles]
    got, clock = lanes[m0:m0 + len(cycles_at)], clock[m0:m0 + len(cycles_at)]
    expected = expected_stream(program, processor.formats, processor.latency,
                               texture=processor.texture, video_latency=processor.video_latency,
                               taps=processor.taps)
    # As sim.simulation.compare does, from the encoder's latency on: before, its pipeline's
    # registers hold what it encoded while the core was held in reset.
    checked = cycles_at >= expected.lanes_from
    want = np.stack([expected.lanes[f"tmds{k}"][cycles_at] for k in range(3)], axis=-1)
    differs = np.flatnonzero((got != want).any(axis=1) & checked)
    decoded = dvi.decode(got)
    report = {"cycles": int(program.cycles), "symbols": int(len(got)),
              "symbol_mismatches": int(differs.size),
              "first_symbol_mismatches": [
                  dict(cycle=int(cycles_at[i]), got=got[i].tolist(), expected=want[i].tolist())
                  for i in differs[:5]],
              "clock_lane_errors": int((clock != CLOCK_SYMBOL).sum()),
              "dvi_errors": decoded.errors}
    timing_ok = False
    try:
        timing = dvi.recover_timing(decoded)
    except dvi.DecodeError as e:
        report["timing_error"] = str(e)
    else:
        timing_ok = timing == _timing_of(scene)
        report["timing"] = {**timing.__dict__, "hsync": list(timing.hsync),
                            "vsync": list(timing.vsync)}
    # Every frame of the golden model, as the decoded stream shows it at its pixels' cycles:
    # the symbol the pixel clock took within each pixel's N. dvi.frames frames all but the
    # first by itself (the stream starts in the first frame's first line).
    images, frames_ok = [], True
    for f in range(len(expected.cycles)):
        index = -(-(expected.cycles[f] + processor.video_latency + first_edge) // n) - m0
        if index.max() >= len(got):
            break
        image = decoded.rgb[index].astype(np.uint8)
        golden = np.stack([expected.pixels[name][f] for name in COLOUR_FIELDS], axis=-1)
        frames_ok &= bool(np.array_equal(image, golden)) and bool(decoded.de[index].all())
        images.append(image)
    if timing_ok:
        framed = dvi.frames(decoded, timing)
        frames_ok &= len(framed) == len(images) - 1 and all(
            np.array_equal(a, b) for a, b in zip(framed, images[1:]))
    report.update(frames=len(images), frames_ok=frames_ok, timing_ok=timing_ok)
    report["ok"] = (not differs.size and not report["clock_lane_errors"] and
                    not decoded.errors and timing_ok and frames_ok and
                    len(images) == len(expected.cycles))
    return report, images


#: With the button: cycles after the last frame until it is pressed, and while it is held.
BUTTON_AFTER, BUTTON_HELD = 10, 20


def simulate_board(config, board, reset_scene, scenes, dropped=False, button=False,
                   progress=None):
    """Run the top level of ``config`` on ``board``: from power-up, frame 0 with no packet (the
    processor's reset set, ``reset_scene``'s), then each of ``scenes`` sent over the rx pin as
    a packet during the frame before its own (``sim.host.serial_program``); with ``dropped``,
    a copy of the last with a bit flipped after it. With ``button``, the button is then
    pressed and released (:data:`BUTTON_AFTER`, :data:`BUTTON_HELD`), and the frame after it
    must be the reset set's again. ``progress(stage)`` names each stage as it begins.

    Returns
    -------
    BoardRun
        Its report's ``ok`` is every check passed: the symbols, the clock lane, the DVI
        decoding, timing and frames (``_window``; after the button under ``"button"``), the
        PLL's lock and the LEDs' counts of accepted and dropped packets.

    Raises
    ------
    golden.scene.SceneError
        If the processor cannot draw the scenes, or its reset set is not ``reset_scene``'s.
    VerilatorError
        If the build or the harness fails.
    """
    from hdl.board.serializer import LATENCY
    progress = progress or (lambda stage: None)
    serial, processor = config.serial, config.processor
    n = processor.clocks_per_pixel
    run = serial_program(serial, scenes, reset_scene=reset_scene)
    changes = [(cycle, RX_PIN, level) for cycle, _, level in run.rx.writes]
    if dropped and scenes:
        changes += [(cycle, RX_PIN, level) for cycle, level in
                    _dropped_copy(run, serial, scenes, reset_scene)]
    cycles = run.port.cycles
    if button:
        press = cycles + BUTTON_AFTER
        release = press + BUTTON_HELD
        changes += [(press, BUTTON_PIN, 1), (release, BUTTON_PIN, 0)]
        # The core's first cycle out of the button's reset.
        restart = release + RESET_EDGES
        # Two frames, the reset set's and the same again, for a monitor to find the timing.
        again = program_for(processor, [reset_scene], reset_scene=reset_scene)
        cycles = restart + again.cycles
    progress("building the top level in Verilator")
    start = time.perf_counter()
    build = board_build(config, board)
    built = time.perf_counter() - start
    progress(f"running the top level for {cycles} core cycles")
    pins, leds, period, first, seconds = run_board(build, n, changes, cycles)
    progress("checking the pins against the golden model")
    start = time.perf_counter()
    lanes, clock = symbols_from_pins(pins, build.dividers[build.bit_clock],
                                     build.dividers[2], LATENCY)
    report, images = _window(lanes, clock, n, 0, run.port, processor, reset_scene)
    if button:
        report["button"], _ = _window(lanes, clock, n, restart, again, processor, reset_scene)
    # Each packet's first bit on the rx pin to the first pixel of the frame that shows it,
    # at the encoder's output (the serializers add LATENCY bit clock periods).
    starts = run.port.frame_starts()
    rx_cycles = [cycle for cycle, _, _ in run.rx.writes]
    core_hz = float(config.clocks.core_mhz) * 1e6
    shown_after = processor.latency + processor.video_latency
    packet_ms = [1e3 * (starts[f] + shown_after - rx_cycles[bisect.bisect_left(
        rx_cycles, starts[f - 1])]) / core_hz for f in range(1, len(starts))]
    # The LEDs at the end of the packets' frames, before the button resets their counts.
    end = first + run.port.cycles * period
    final = [value for step, value in leds if step < end][-1]
    accepted, dropped = len(scenes), int(bool(dropped and scenes))
    report = {"board": board, "mode": config.mode, "clocks_per_pixel": n,
              "pixel_clock_mhz": float(config.clocks.pixel_mhz), **report,
              "build_seconds": built, "built": build.built, "sim_seconds": seconds,
              "check_seconds": time.perf_counter() - start, "core_cycles": cycles,
              "core_cycles_per_second": cycles / seconds if seconds > 0 else None,
              "packet_to_frame_ms": packet_ms, "leds": final, "pll_locked": bool(final & 1),
              "accepted": {"leds": (final >> 2) & 7, "expected": accepted & 7},
              "dropped": {"leds": (final >> 5) & 7, "expected": dropped & 7}}
    report["ok"] = (report["ok"] and report["pll_locked"] and
                    report.get("button", {"ok": True})["ok"] and
                    all(report[k]["leds"] == report[k]["expected"]
                        for k in ("accepted", "dropped")))
    return BoardRun(report, lanes, images, leds)

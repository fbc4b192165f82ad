"""The serial path end to end: the host's packets as bits on the rx pin of the processor behind
its bridge (hdl.link.SerialProcessor), with its colour stage and DVI output, in Verilator on a
small mode; every pixel, sync signal and TMDS symbol against the golden model of the register
writes the bridge must make of them, a corrupted packet dropped."""

import dataclasses
import tomllib

import numpy as np
import pytest

from golden.bridge import parse
from golden.formats import Formats
from golden.scene import DEFAULT_SCENE_TOML, SceneError, parse_scene
from golden.shading import Texture
from hdl.link import SerialConfig
from hdl.processor import ProcessorConfig
from sim.host import frame_packets, serial_bits, serial_program
from sim.simulation import simulate_program


DOC = tomllib.loads(DEFAULT_SCENE_TOML)
DOC["screen"].update(width_px=32, height_px=24, pixel_pitch_m=0.0125)
DOC["timing"] = dict(h_total=160, v_total=60, pixel_clock_mhz=25.0, hsync_px=[40, 60],
                     vsync_lines=[26, 28])
TEXTURE = Texture(np.random.default_rng(5).integers(0, 256, (16, 16, 3), dtype=np.uint8), 1)


def scenes():
    base = parse_scene(DOC)
    base = dataclasses.replace(base, shading=dataclasses.replace(base.shading, texture=TEXTURE))
    return [dataclasses.replace(base, position_m=(10.0 * n, 300.0 - 20 * n, 5.0 * n),
                                roll_deg=5.0 + 3 * n) for n in range(3)]


def core():
    processor = ProcessorConfig(Formats(), texture=TEXTURE, video="dvi")
    return SerialConfig(processor, divisor=4, timeout=200, max_writes=64)


def test_serial_bits_hand_worked():
    # 0x55 = 0b01010101, LSB first: start 0, then 1 0 1 0 1 0 1 0, stop 1; a change at every
    # bit but the last data bit's and the stop bit's, which are both... 0 then 1.
    changes, starts = serial_bits(b"\x55", 10, 4)
    assert starts == [10]
    assert changes == [(10, 0), (14, 1), (18, 0), (22, 1), (26, 0), (30, 1), (34, 0), (38, 1),
                       (42, 0), (46, 1)]


def test_the_bridge_model_accepts_the_host_packets():
    c = core()
    packets, _ = frame_packets(c.processor, scenes(), c.protocol)
    stream = b"".join(data for _, data in packets)
    accepted, dropped = parse(c.protocol, [(40 * i, b) for i, b in enumerate(stream)],
                              c.timeout)
    assert accepted == [writes for writes, _ in packets] and dropped == 0


def test_serial_link_end_to_end_in_verilator():
    c = core()
    run = serial_program(c, scenes(), corrupt=(1,))
    result = simulate_program(c, run.port, backend="verilator", drive=run.rx)
    assert result.report["mismatches"] == 0, result.report["first_mismatches"][:5]
    assert result.report["frames"] == 3
    # Each frame shows its own set: the three differ, so a half-applied or dropped packet
    # would show.
    images = result.images
    assert len(images) == 3
    assert not np.array_equal(images[0], images[1]) and not np.array_equal(images[1], images[2])
    assert set(result.stream.pixel_fields) >= {"r", "g", "b"}
    assert "tmds0" in result.stream


def test_a_frame_too_short_for_its_packet_is_refused():
    doc = dict(DOC, timing=dict(h_total=40, v_total=27, pixel_clock_mhz=25.0))
    base = parse_scene(doc)
    base = dataclasses.replace(base, shading=dataclasses.replace(base.shading, texture=TEXTURE))
    moved = [base, dataclasses.replace(base, position_m=(500.0, 100.0, 300.0), yaw_deg=50.0)]
    with pytest.raises(SceneError, match=r"^serial: the packet of frame 1, \d+ bytes at 4 "
                                         r"cycles a bit, does not arrive within the frame "
                                         r"before it \(1080 cycles\); use a faster line or a "
                                         r"longer frame$"):
        serial_program(core(), moved)

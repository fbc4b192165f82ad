"""Flying from the keyboard: the kinematic flight model (golden/flight.py) against hand-worked
steps and its limits, the terminal's keys (sim/app/keys.py), and `cpproc fly --keys` and
`cpproc board fly --keys` in a pseudo-terminal and without one."""

import os
import pty
import re
import select
import sys
import time
from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from PIL import Image

from golden.flight import LIMITS, Controls, Flight, controls_for, fly, fly_keys
from golden.scene import check_scene, default_scene, load_scene
from sim.app.cli import main
from sim.app.keys import QUIT, fly_from, key_latency_s, latency_line
from tests.conftest import examples


SCENES = Path(__file__).parent.parent / "scenes"
LEVEL = replace(default_scene(), yaw_deg=0.0, pitch_deg=0.0, roll_deg=0.0)


def test_throttle_on_the_level_by_hand():
    # 15 steps of 1/15 s at +10 m/s^2 from 50 m/s: 60 m/s, and (750 + 10/15 · 120) / 15 m
    # flown along +x, the nose at yaw 0.
    flight = Flight(LEVEL, 50.0)
    for _ in range(15):
        flight = fly(flight, controls_for("r"), 1 / 15)
    assert flight.speed_mps == pytest.approx(60.0)
    assert flight.scene.position_m == pytest.approx((830 / 15, 300.0, 0.0))


def test_a_bank_turns_as_a_coordinated_turn_by_hand():
    # Right wing down 30 degrees at 50 m/s: -g·tan 30° / 50 = -0.113237 rad/s, -0.64880° in
    # 0.1 s; the nose turns right, to -yaw.
    flight = fly(Flight(replace(LEVEL, roll_deg=30.0), 50.0), Controls(), 0.1)
    assert flight.scene.yaw_deg == pytest.approx(-0.64880, abs=1e-5)
    assert flight.scene.roll_deg == 30.0


def test_rates_and_limits():
    flight, rolls = Flight(LEVEL, 50.0), []
    for _ in range(40):
        flight = fly(flight, controls_for("d"), 0.1)
        rolls.append(flight.scene.roll_deg)
    assert rolls[:3] == pytest.approx([4.5, 9.0, 13.5]) and max(rolls) == 60.0
    for keys, field, limit in (("s", "pitch_deg", 30.0), ("w", "pitch_deg", -30.0)):
        flight = Flight(LEVEL, 0.0)
        for _ in range(40):
            flight = fly(flight, controls_for(keys), 0.1)
        assert getattr(flight.scene, field) == limit
    flight = Flight(LEVEL, 140.0)
    for _ in range(30):
        flight = fly(flight, controls_for("r"), 0.1)
    assert flight.speed_mps == 150.0


def test_keys():
    assert controls_for("WsX") == Controls()
    assert controls_for("dq") == Controls(roll=1, yaw=1)
    assert controls_for("ar") == Controls(roll=-1, throttle=1)


def test_the_ground_is_a_floor():
    # Nose down at full speed from 300 m: the aircraft levels off at the floor and flies on.
    flight = Flight(default_scene(), 150.0)
    for _ in range(150):
        flight = fly(flight, controls_for("w"), 0.1)
        check_scene(flight.scene)
    assert flight.scene.eye_position()[1] >= LIMITS.clearance_m - 1e-9
    assert flight.scene.pitch_deg == 0.0 and flight.speed_mps == 150.0


def test_an_object_is_a_wall():
    box = load_scene(SCENES / "airfield.toml").objects[1]
    centre = np.mean(np.asarray(box.vertices), axis=0)
    # Straight at the box's centre, at its height.
    start = centre - np.array([200.0, 0.0, 0.0])
    flight = Flight(replace(LEVEL, position_m=tuple(start), objects=(box,)), 50.0)
    for _ in range(100):
        flight = fly(flight, Controls(), 0.1)
    assert flight.speed_mps == 0.0
    assert float(box.outside(flight.scene.eye_position())) >= LIMITS.clearance_m
    # Turned away, it flies on.
    for _ in range(40):
        flight = fly(flight, controls_for("rq"), 0.1)
    assert flight.speed_mps > 0.0


@cache
def _scene(name):
    return default_scene() if name == "default" else load_scene(SCENES / name)


@st.composite
def flights(draw):
    scene = _scene(draw(st.sampled_from(["default", "airfield.toml", "valley.toml",
                                          "approach.toml"])))
    held = draw(st.lists(st.frozensets(st.sampled_from("wsadqerf")), min_size=1, max_size=80))
    return Flight(scene, draw(st.floats(0.0, 150.0))), held, draw(st.sampled_from([0.05, 0.5]))


@settings(max_examples=examples(30), deadline=None)
@given(flights())
def test_any_key_script_stays_above_the_ground_and_outside_the_objects(case):
    flight, held, dt = case
    scenes = fly_keys(flight, held, dt)
    assert len(scenes) == len(held) + 1
    start = flight.scene.eye_position()
    sides = [_side(surface, start) for surface in flight.scene.surfaces]
    for before, after in zip(scenes, scenes[1:]):
        check_scene(after)
        eye = after.eye_position()
        assert [_side(surface, eye) for surface in after.surfaces] == sides
        for obj in after.objects:
            # The path between the frames, not only its ends.
            t = np.linspace(0, 1, 33)[:, None]
            path = before.eye_position() + t * (eye - before.eye_position())
            assert np.all(obj.outside(path) > 0)
        assert abs(after.pitch_deg - before.pitch_deg) <= LIMITS.pitch_rate_dps * dt + 1e-9
        assert abs(after.roll_deg) <= LIMITS.roll_limit_deg
        assert abs(after.pitch_deg) <= LIMITS.pitch_limit_deg
        assert np.linalg.norm(np.subtract(after.position_m, before.position_m)) <= \
            LIMITS.speed_range_mps[1] * dt + 1e-9


def _side(surface, eye):
    if surface.is_plane:
        return bool(np.dot(surface.normal, eye) > surface.d_m)
    return bool(np.linalg.norm(eye - surface.center) > surface.radius_m)


class _Script:
    """A keyboard that holds ``held[k]`` at its k-th reading."""

    def __init__(self, held):
        self._held = iter(held)

    def held(self):
        return set(next(self._held))


def test_the_keyboard_flies_the_model_at_its_frame_rate():
    held = ["r", "rd", "", "s", "q"]
    clock = iter(range(100))
    slept = []
    scenes = fly_from(Flight(default_scene()), _Script(held), 6, 15, fly,
                      clock=lambda: next(clock) / 15, sleep=slept.append)
    assert scenes == fly_keys(Flight(default_scene()), held, 1 / 15)
    # x ends the flight: the frames before it, and no more readings.
    scenes = fly_from(Flight(default_scene()), _Script(["r", QUIT + "r"]), 6, 15, fly,
                      clock=lambda: 0.0, sleep=lambda s: None)
    assert len(scenes) == 2


@pytest.mark.parametrize("argv, command", [
    (["fly", "--keys", "--frames", "3"], "fly"),
    (["board", "fly", "--keys", "--port", "loop://"], "board fly")])
def test_keys_without_a_terminal_are_refused_at_once(argv, command, capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", open(os.devnull))
    assert main(argv) == 2
    assert capsys.readouterr().err == (
        f"cpproc {command}: error: --keys reads the keyboard from a terminal, and standard "
        "input is not one; run it in a terminal, or fly --path FILE\n")


def test_keys_and_a_path_are_refused(tmp_path, capsys):
    assert main(["fly", "--keys", "--path", str(tmp_path / "p.csv")]) == 2
    assert capsys.readouterr().err == ("cpproc fly: error: --keys and --path: fly from the "
                                       "keyboard or along a path, not both\n")


def _in_terminal(argv, key):
    """Run ``cpproc argv`` in a pseudo-terminal, typing ``key`` once it flies; its exit status
    and what it printed."""
    pid, fd = pty.fork()
    if pid == 0:
        os.execv(sys.executable, [sys.executable, "-m", "sim.app.cli", *argv])
    text, deadline = b"", time.monotonic() + 600
    while time.monotonic() < deadline:
        if select.select([fd], [], [], 0.02)[0]:
            try:
                data = os.read(fd, 4096)
            except OSError:
                break
            if not data:
                break
            text += data
        if b"flying" in text:
            os.write(fd, key)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status), text.decode(errors="replace")


def test_fly_keys_in_a_terminal(tmp_path):
    # The throttle held: the flight recorded at 15 frames/s, then drawn on Verilator and
    # checked; faster with each frame than the start's 50 m/s.
    out = tmp_path / "k.gif"
    status, text = _in_terminal(["fly", "--keys", "--frames", "4", "--out", str(out)], b"r")
    assert status == 0, text
    assert "flying 4 frames at 15 frames/s: w nose down" in text
    assert "frame 3/3:" in text and "PASS: 1228800 pixels in 4 frame(s)" in text
    with Image.open(out) as gif:
        assert gif.n_frames == 4
    speeds = [int(m) for m in re.findall(r"deg, (\d+) m/s", text)]
    assert speeds and speeds[-1] > 50


def test_board_fly_keys_in_a_terminal():
    status, text = _in_terminal(["board", "fly", "--keys", "--port", "loop://", "--frames", "5"],
                                b"d")
    assert status == 0, text
    assert "flying at 59.94 frames/s: w nose down" in text and "frame 4:" in text
    assert re.search(r"^streamed 5 frames, \d+ bytes, to loop:// at 1000000 baud", text, re.M)
    rolls = [int(m) for m in re.findall(r"roll (-?\d+) deg", text)]
    assert rolls and rolls[-1] > 5
    assert re.search(r"a key reaches the screen within \d+\.\d ms: up to a frame \(16\.7 ms\) "
                     r"for the next step, \d+\.\d ms to form and write its packet, \d+\.\d\d ms "
                     r"for the largest packet's \d+ bytes at 1000000 baud", text, re.M)


def test_key_latency_on_paper():
    # At 59.94 frames/s a frame is 16.683 ms. 120 bytes of ten bits at 1 Mbaud are 1.2 ms on
    # the line; with 2 ms to form the packet: 16.683 + 2 + 1.2 + 16.683 = 36.567 ms.
    fps = 60000 / 1001
    assert key_latency_s(fps, 120, 1_000_000, 0.002) == pytest.approx(0.036567, abs=1e-6)
    assert latency_line(fps, 120, 1_000_000, 0.002).startswith(
        "a key reaches the screen within 36.6 ms: up to a frame (16.7 ms) for the next step, "
        "2.0 ms to form and write its packet, 1.20 ms for the largest packet's 120 bytes at "
        "1000000 baud, and up to a frame")


def test_keys_without_termios_are_refused(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "termios", None)
    assert main(["fly", "--keys"]) == 2
    assert capsys.readouterr().err == (
        "cpproc fly: error: --keys reads the keyboard with termios, which only POSIX systems "
        "have; on Windows, run cpproc under WSL, or fly --path FILE\n")

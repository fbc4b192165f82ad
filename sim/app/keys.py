"""The keyboard for ``--keys``, read from the terminal with the standard library (POSIX).

A terminal sends characters, not presses and releases: it sends one when a key goes down,
and repeats it while the key is held, after a first delay (up to about 0.5 s) every 30-50 ms.
So a key counts as held for ``HOLD_S`` after its last character.
"""

import os
import select
import sys
import time

from golden.flight import KEYS, controls_for


__all__ = ["HOLD_S", "QUIT", "KeyboardError", "Keyboard", "require_terminal", "fly_from",
           "key_latency_s", "latency_line", "help_line", "state_line"]

#: How long a key counts as held after its last character, in seconds.
HOLD_S = 0.15
#: The key that ends a flight.
QUIT = "x"


class KeyboardError(RuntimeError):
    """The keyboard cannot be read: a one-line message for the user."""


def require_terminal(stream=None):
    """Raise :class:`KeyboardError` unless ``stream`` (standard input by default) is a
    terminal that Python's termios can read: before any work, so that a flight without one
    is refused at once."""
    try:
        import termios  # noqa: F401
    except ImportError:
        raise KeyboardError("--keys reads the keyboard with termios, which only POSIX systems "
                            "have; on Windows, run cpproc under WSL, or fly --path FILE") from None
    if not (sys.stdin if stream is None else stream).isatty():
        raise KeyboardError("--keys reads the keyboard from a terminal, and standard input is "
                            "not one; run it in a terminal, or fly --path FILE")


def help_line():
    """The keys, in one line."""
    names = {("pitch", -1): "nose down", ("pitch", 1): "nose up", ("roll", -1): "roll left",
             ("roll", 1): "roll right", ("yaw", 1): "yaw left", ("yaw", -1): "yaw right",
             ("throttle", 1): "faster", ("throttle", -1): "slower"}
    return ", ".join(f"{key} {names[held]}" for key, held in KEYS.items()) + \
        f", {QUIT} to land the flight"


def state_line(flight):
    """Where ``flight`` (a ``golden.flight.Flight``) is, how it flies, and how fast, in one
    line."""
    s = flight.scene
    return (f"at {[round(c) for c in s.position_m]} m, yaw {s.yaw_deg:.0f}, pitch "
            f"{s.pitch_deg:.0f}, roll {s.roll_deg:.0f} deg, {flight.speed_mps:.0f} m/s")


class Keyboard:
    """The terminal on ``stream`` (standard input by default) in cbreak mode while the
    context is open: characters arrive as typed, without echo."""

    def __init__(self, stream=None):
        self._stream = sys.stdin if stream is None else stream
        self._last = {}
        self._saved = None

    def __enter__(self):
        require_terminal(self._stream)
        import termios
        import tty
        self._fd = self._stream.fileno()
        self._saved = termios.tcgetattr(self._fd)
        tty.setcbreak(self._fd)
        return self

    def __exit__(self, *exc):
        import termios
        termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)

    def held(self, now=None):
        """The keys held now: those whose last character came within ``HOLD_S``."""
        now = time.monotonic() if now is None else now
        while select.select([self._fd], [], [], 0)[0]:
            data = os.read(self._fd, 64)
            if not data:
                break
            for key in data.decode(errors="ignore").lower():
                self._last[key] = now
        return {key for key, t in self._last.items() if now - t <= HOLD_S}


def key_latency_s(fps, packet_bytes, baud, send_s=0.0):
    """The longest time from a key going down in ``board fly --keys`` to the start of the
    board's first frame that shows it, in seconds, on paper: up to a frame for the next step
    (:func:`fly_from` reads the keys once a frame), ``send_s`` to form and write its packet,
    the packet's ``packet_bytes`` on the serial line at ``baud`` (ten bits a byte: start, 8
    data, stop), and up to another frame, since a committed set is in force from the next
    frame (``golden.frames``). The USB-serial adapter's own latency is not counted."""
    return 2.0 / fps + send_s + _line_s(packet_bytes, baud)


def _line_s(packet_bytes, baud):
    return 10.0 * packet_bytes / baud


def latency_line(fps, packet_bytes, baud, send_s):
    """:func:`key_latency_s` and its parts, in one line for the user."""
    total_ms = 1000.0 * key_latency_s(fps, packet_bytes, baud, send_s)
    return (f"a key reaches the screen within {total_ms:.1f} ms: up to a frame "
            f"({1000.0 / fps:.1f} ms) for the next step, {1000.0 * send_s:.1f} ms to form and "
            f"write its packet, {1000.0 * _line_s(packet_bytes, baud):.2f} ms for the largest "
            f"packet's {packet_bytes} bytes at {baud} baud, "
            f"and up to a frame for the board to take it (the USB adapter's own latency not "
            f"counted)")


def fly_from(flight, keyboard, frames, fps, step, *, clock=time.monotonic, sleep=time.sleep,
             show=None):
    """Up to ``frames`` scenes from ``flight`` (a ``golden.flight.Flight``), one every 1/``fps``
    seconds of ``clock``: each step holds ``keyboard.held()``'s keys, and :data:`QUIT` ends the
    flight. ``step(flight, controls, dt_s)`` is the model (``golden.flight.fly``), and
    ``show(k, flight)``, if given, is told each frame."""
    scenes = [flight.scene]
    start = clock()
    while len(scenes) < frames:
        wait = start + len(scenes) / fps - clock()
        if wait > 0:
            sleep(wait)
        keys = keyboard.held()
        if QUIT in keys:
            break
        flight = step(flight, controls_for(keys), 1.0 / fps)
        scenes.append(flight.scene)
        if show is not None:
            show(len(scenes) - 1, flight)
    return scenes

"""The host over a serial line: each frame's registers as one ``golden.bridge`` packet, the
bits on the rx pin, and the register-port program the bridge turns them into.

One register set is one packet, so that a frame never shows part of a set: a packet commits
at its end, and a set split over two would be shown half-written in between.
"""

from golden.bridge import packet
from golden.frames import COMMIT_LEAD, START_CYCLES, frame_cycles
from golden.scene import SceneError

from .program import Program, frame_registers_for
from .registers import check_timing, register_values, register_writes


__all__ = ["frame_packets", "serial_bits", "SerialRun", "serial_program"]


def frame_packets(processor, scenes, protocol):
    """One packet per scene: the first with every register, each later one with those that
    differ from the scene before (one unchanged register if none does, a packet having at
    least one write). Returns (packets, sets): the writes and the bytes of each packet, and
    the golden registers it commits.

    Raises
    ------
    SceneError
        If a set has more writes than a packet holds.
    """
    regmap = processor.register_map
    sets = [frame_registers_for(processor, scene) for scene in scenes]
    values = [register_values(regmap, regs, scene.timing) for regs, scene in zip(sets, scenes)]
    packets = []
    for n, value in enumerate(values):
        writes = register_writes(regmap, value, values[n - 1] if n else None) or \
            register_writes(regmap, value)[:1]
        if len(writes) > protocol.max_writes:
            raise SceneError(f"serial: frame {n} changes {len(writes)} registers, more than "
                             f"the {protocol.max_writes} writes a packet holds; a set must be "
                             f"one packet")
        packets.append((writes, packet(protocol, writes)))
    return packets, sets


def serial_bits(data, start, divisor):
    """The rx pin's changes [(cycle, level)] that send ``data`` as 8N1 from cycle ``start``,
    ``divisor`` cycles a bit, bytes back to back, and the cycle each byte's start bit begins."""
    changes, starts, level = [], [], 1
    t = start
    for byte in data:
        starts.append(t)
        for bit in [0, *((byte >> i) & 1 for i in range(8)), 1]:
            if bit != level:
                changes.append((t, bit))
                level = bit
            t += divisor
    return changes, starts


class SerialRun:
    """A run over a serial line: ``rx``, the program of the rx pin's changes (as writes of
    address 0, the level in bit 0, which the simulator backends drive onto a
    ``hdl.link.SerialProcessor``'s rx), and ``port``, the program of the writes and commits
    the bridge makes of them on the processor's register port, which the golden model draws."""

    def __init__(self, rx, port):
        self.rx = rx
        self.port = port


def serial_program(core, scenes, corrupt=()):
    """Draw ``scenes`` one frame each on ``core`` (``hdl.link.SerialProcessor``), every set
    sent as a packet: set 0 before ``run`` rises, set n + 1 during frame n, in time for frame
    n + 1. The packets numbered in ``corrupt`` are sent first with a bit of their last data
    byte flipped, and then whole: the bridge must drop the one and apply the other.

    Raises
    ------
    SceneError
        If the scenes differ in timing, or a frame is too short for its packet's bytes.
    """
    scenes = list(scenes)
    timing = scenes[0].timing
    if any(scene.timing != timing for scene in scenes):
        raise SceneError("timing: every frame of one run keeps one video timing")
    check_timing(core.processor, timing)
    protocol, divisor = core.protocol, core.serial["divisor"]
    packets, sets = frame_packets(core.processor, scenes, protocol)
    byte_cycles = 10 * divisor
    # A gap beyond the timeout between a dropped packet and the next, so that the next
    # packet's preamble is taken afresh.
    gap = core.timeout + 2 * byte_cycles
    changes, port_writes, commits = [], [], []
    regmap = core.processor.register_map
    commit = regmap.commit_address
    n_clocks = core.processor.clocks_per_pixel
    length = frame_cycles(timing, n_clocks)
    t = 0
    first_frame = None
    for n, (writes, data) in enumerate(packets):
        if n > 0:
            # During frame n - 1, from its first cycle.
            t = max(t, first_frame + (n - 1) * length)
        bad = bytearray(data)
        bad[-3] ^= 0x01
        tries = [bytes(bad), data] if n in corrupt else [data]
        for attempt, payload in enumerate(tries):
            bits, starts = serial_bits(payload, t, divisor)
            changes += bits
            last_valid = starts[-1] + core.rx_latency
            t = starts[-1] + byte_cycles + (gap if attempt + 1 < len(tries) else 0)
        at = last_valid + core.bridge_latency
        port_writes += [(at + i, addr, value) for i, (addr, value) in enumerate(writes)]
        port_writes.append((at + len(writes), commit, 0))
        commits.append(at + len(writes))
        if n == 0:
            run_cycle = at + len(writes) + COMMIT_LEAD
            first_frame = run_cycle + START_CYCLES
            t = max(t, run_cycle)
        elif commits[-1] + COMMIT_LEAD > first_frame + n * length:
            raise SceneError(f"serial: the packet of frame {n}, {len(data)} bytes at "
                             f"{divisor} cycles a bit, does not arrive within the frame "
                             f"before it ({length} cycles); use a faster line or a "
                             f"longer frame")
    last = first_frame + len(scenes) * length - 1
    run = ((run_cycle, 1), (last, 0))
    rx = Program(tuple((c, 0, level) for c, level in changes), run, last + 1, (), (), timing,
                 n_clocks)
    port = Program(tuple(port_writes), run, last + 1, tuple(commits), tuple(sets), timing,
                   n_clocks)
    return SerialRun(rx, port)


"""The host's side of the processor: what it writes, and when, for a run of frames.

Both simulator backends replay the same :class:`Program`, so their output streams can be
compared cycle for cycle. Cycle t is the state after t clock edges; inputs set at cycle t are
taken at the edge that ends it.
"""

from dataclasses import dataclass

from golden.fixed import frame_registers
from golden.scene import SceneError


__all__ = ["Program", "program_for"]


@dataclass(frozen=True)
class Program:
    """Register writes ``(cycle, address, data)``, the cycle ``run`` rises, and the run's
    length; ``frames`` holds each frame's golden registers, ``timing`` the common timing, and
    ``first_frame_cycle`` the cycle at which the raster's counters show pixel (0, 0) of frame
    0."""
    writes: tuple
    run_cycle: int
    cycles: int
    frames: tuple
    timing: object
    first_frame_cycle: int


def program_for(processor, scenes):
    """The host program that draws ``scenes``, one frame each, back to back.

    Frame 0's registers are written before the raster starts, one per cycle; frame n + 1's are
    written during frame n, so they take effect at the frame boundary.

    Raises
    ------
    SceneError
        If the scenes differ in timing, or the configuration cannot draw one of them.
    """
    scenes = list(scenes)
    timing = scenes[0].timing
    for i, scene in enumerate(scenes[1:], 1):
        if scene.timing != timing:
            raise SceneError(f"timing of frame {i} differs from frame 0's; one run keeps one "
                             f"video timing")
    processor.check_timing(timing)
    frames = tuple(frame_registers(scene, processor.formats) for scene in scenes)
    regmap = processor.register_map
    writes = []
    first = [(t, addr, value) for t, (addr, value) in enumerate(regmap.writes(frames[0], timing))]
    writes += first
    run_cycle = len(first)
    first_frame = run_cycle + processor.start_latency
    for n, regs in enumerate(frames[1:]):
        start = first_frame + n * timing.frame_cycles + 1
        batch = regmap.writes(regs, timing)
        if len(batch) >= timing.frame_cycles - 1:
            raise SceneError(f"timing: a frame of {timing.frame_cycles} cycles is too short for "
                             f"the host's {len(batch)} register writes")
        writes += [(start + t, addr, value) for t, (addr, value) in enumerate(batch)]
    cycles = first_frame + len(scenes) * timing.frame_cycles
    return Program(tuple(writes), run_cycle, cycles, frames, timing, first_frame)

"""The host's side of the processor: what it writes, and when, for a run of frames.

Both simulator backends replay the same :class:`Program`, so their output streams can be
compared cycle for cycle. Cycle t is the state after t clock edges; inputs set at cycle t are
taken at the edge that ends it (``golden.frames``).
"""

from dataclasses import dataclass, replace

import numpy as np

from golden.fixed import frame_registers
from golden.frames import COMMIT_LEAD, START_CYCLES, frame_cycles, frame_sets, frame_starts
from golden.scene import SceneError
from golden.colour_registers import colour_registers
from golden.shading import ShadingError

from .registers import check_timing, register_values, register_writes


__all__ = ["Program", "program_for", "frame_registers_for"]


@dataclass(frozen=True)
class Program:
    """What the host does in a run of ``cycles`` cycles.

    Attributes
    ----------
    writes : tuple of (cycle, address, data)
        The write port's transactions, commits (writes to ``RegisterMap.commit_address``)
        included, at most one a cycle.
    run : tuple of (cycle, level)
        Where the ``run`` input changes; low before the first.
    cycles : int
    commits : tuple of int
        The cycle of each commit among ``writes``.
    sets : tuple of golden.fixed.FrameRegisters
        The register set each commit commits.
    timing : golden.scene.Timing
        The video timing of every set.
    clocks_per_pixel : int
        The processor's (default 1).
    """
    writes: tuple
    run: tuple
    cycles: int
    commits: tuple
    sets: tuple
    timing: object
    clocks_per_pixel: int = 1

    def __post_init__(self):
        cycles = [t for t, _, _ in self.writes]
        if cycles != sorted(set(cycles)):
            raise ValueError("writes must be in cycle order, at most one a cycle")
        changes = [t for t, _ in self.run]
        if changes != sorted(set(changes)):
            raise ValueError("run's changes must be in cycle order, at most one a cycle")
        if len(self.commits) != len(self.sets):
            raise ValueError(f"{len(self.commits)} commits but {len(self.sets)} sets")

    def run_levels(self):
        """The level of ``run`` in every cycle, a bool array."""
        levels = np.zeros(self.cycles, dtype=bool)
        for cycle, level in self.run:
            levels[cycle:] = bool(level)
        return levels

    def frame_starts(self):
        """The cycles at which the raster shows pixel (0, 0) of each frame."""
        return frame_starts(self.timing, self.run_levels(), self.clocks_per_pixel)

    def frames(self):
        """The golden registers in force in each frame the raster starts.

        Raises
        ------
        ValueError
            If a frame starts before any set is committed.
        """
        sets = frame_sets(self.commits, self.frame_starts())
        if None in sets:
            raise ValueError("a frame starts before the host has committed a register set")
        return [self.sets[i] for i in sets]


def frame_registers_for(processor, scene):
    """The golden registers of ``scene``, the colour stage's among them where ``processor``
    has one, whose texture must be the scene's."""
    regs = frame_registers(scene, processor.formats)
    if processor.texture is None:
        return regs
    if scene.shading.texture != processor.texture:
        raise SceneError(f"shading.texture: the scene's texture ({scene.shading.texture.source}, "
                         f"{scene.shading.texture.size} texels of {scene.shading.texture.texel_m:g}"
                         f" m) is not the one this processor's colour stage holds "
                         f"({processor.texture.source}, {processor.texture.size} texels of "
                         f"{processor.texture.texel_m:g} m)")
    try:
        return replace(regs, colour=colour_registers(scene, processor.formats))
    except ShadingError as e:
        raise SceneError(str(e)) from None


def program_for(processor, scenes):
    """The host program that draws ``scenes``, one frame each, back to back, with ``run`` held
    high until the last frame's last cycle.

    Frame 0's registers are written and committed before the raster starts, one per cycle;
    frame n + 1's are written during frame n, only those that differ from frame n's, and
    committed in time for frame n + 1.

    Raises
    ------
    SceneError
        If the scenes differ in timing, or the processor cannot draw one of them.
    """
    scenes = list(scenes)
    timing = scenes[0].timing
    for i, scene in enumerate(scenes[1:], 1):
        if scene.timing != timing:
            raise SceneError(f"timing of frame {i} differs from frame 0's; one run keeps one "
                             f"video timing")
    check_timing(processor, timing)
    regmap = processor.register_map
    sets = tuple(frame_registers_for(processor, scene) for scene in scenes)
    values = [register_values(regmap, regs, timing) for regs in sets]
    commit = (regmap.commit_address, 0)
    first = register_writes(regmap, values[0]) + [commit]
    writes = [(t, addr, data) for t, (addr, data) in enumerate(first)]
    commits = [len(first) - 1]
    run_cycle = len(first)
    first_frame = run_cycle + START_CYCLES
    n_clocks = processor.clocks_per_pixel
    length = frame_cycles(timing, n_clocks)
    for n in range(1, len(sets)):
        start = first_frame + (n - 1) * length
        batch = register_writes(regmap, values[n], values[n - 1]) + [commit]
        deadline = start + length - COMMIT_LEAD
        if start + len(batch) > deadline + 1:
            raise SceneError(f"timing: a frame of {length} cycles is too short for "
                             f"the host's {len(batch)} register writes")
        writes += [(start + t, addr, data) for t, (addr, data) in enumerate(batch)]
        commits.append(start + len(batch) - 1)
    last = first_frame + len(scenes) * length - 1
    return Program(tuple(writes), ((run_cycle, 1), (last, 0)), last + 1, tuple(commits), sets,
                   timing, n_clocks)

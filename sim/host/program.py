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


__all__ = ["Program", "program_for", "frame_registers_for", "reset_registers_for",
           "with_reset_set", "reset_set_of"]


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
    reset_set : golden.fixed.FrameRegisters or None
        The set the processor's banks hold from reset (``hdl.processor.ProcessorConfig``'s
        ``reset_registers``), which the frames before the first commit show; None for a
        processor whose banks reset to zero (default).
    """
    writes: tuple
    run: tuple
    cycles: int
    commits: tuple
    sets: tuple
    timing: object
    clocks_per_pixel: int = 1
    reset_set: object = None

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
            If a frame starts before any set is committed, on a processor without a reset
            set.
        """
        sets = frame_sets(self.commits, self.frame_starts())
        if None in sets and self.reset_set is None:
            raise ValueError("a frame starts before the host has committed a register set")
        return [self.reset_set if i is None else self.sets[i] for i in sets]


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
        return replace(regs, colour=colour_registers(scene, processor.formats,
                                                     anisotropic=processor.taps > 0))
    except ShadingError as e:
        raise SceneError(str(e)) from None


def reset_registers_for(processor, scene):
    """Every register's value for ``scene`` on ``processor``, by name: the ``reset_registers``
    of a processor that draws the scene from power-up (``hdl.processor.ProcessorConfig``).

    Raises
    ------
    SceneError
        If the processor cannot draw the scene.
    """
    check_timing(processor, scene.timing)
    return register_values(processor.register_map, frame_registers_for(processor, scene),
                           scene.timing)


def with_reset_set(processor, scene):
    """``processor`` (a ``hdl.processor.ProcessorConfig``) with ``scene``'s registers as its
    banks' reset values: it draws the scene from its first frame, with nothing written.

    Raises
    ------
    SceneError
        If the processor cannot draw the scene.
    """
    from hdl.processor import ProcessorConfig
    return ProcessorConfig(**{**processor.parameters,
                              "reset_registers": reset_registers_for(processor, scene)})


def reset_set_of(processor, scene):
    """The golden registers of ``scene``, the reset set of ``processor``, which must have been
    built with that scene's ``reset_registers``.

    Raises
    ------
    SceneError
        If the processor's reset set is not the scene's, or it cannot draw the scene.
    """
    regs = frame_registers_for(processor, scene)
    values = register_values(processor.register_map, regs, scene.timing)
    if processor.parameters["reset_registers"] != values:
        raise SceneError(f"{scene.source}: the processor's banks do not reset to this "
                         f"scene's registers; build it with reset_registers_for the scene")
    return regs


def program_for(processor, scenes, reset_scene=None):
    """The host program that draws ``scenes``, one frame each, back to back, with ``run`` held
    high until the last frame's last cycle.

    Frame 0's registers are written and committed before the raster starts, one per cycle;
    frame n + 1's are written during frame n, only those that differ from frame n's, and
    committed in time for frame n + 1.

    With ``reset_scene``, the scene of the processor's reset set (:func:`reset_set_of`),
    ``run`` is high from cycle 0 and frame 0 shows that scene with nothing written; each of
    ``scenes`` is then written during the frame before its own, frames 1 on.

    Raises
    ------
    SceneError
        If the scenes differ in timing, or the processor cannot draw one of them, or its reset
        set is not ``reset_scene``'s.
    """
    scenes = list(scenes)
    reset_set = None if reset_scene is None else reset_set_of(processor, reset_scene)
    timing = (scenes[0] if reset_scene is None else reset_scene).timing
    for i, scene in enumerate(scenes):
        if scene.timing != timing:
            raise SceneError(f"timing of frame {i + (reset_scene is not None)} differs from "
                             f"frame 0's; one run keeps one video timing")
    check_timing(processor, timing)
    regmap = processor.register_map
    sets = tuple(frame_registers_for(processor, scene) for scene in scenes)
    values = [register_values(regmap, regs, timing) for regs in sets]
    commit = (regmap.commit_address, 0)
    n_clocks = processor.clocks_per_pixel
    length = frame_cycles(timing, n_clocks)
    writes, commits = [], []
    if reset_set is None:
        first = register_writes(regmap, values[0]) + [commit]
        writes = [(t, addr, data) for t, (addr, data) in enumerate(first)]
        commits = [len(first) - 1]
        run_cycle = len(first)
        previous, later = values[0], range(1, len(sets))
    else:
        run_cycle = 0
        previous, later = processor.parameters["reset_registers"], range(len(sets))
    first_frame = run_cycle + START_CYCLES
    for k, n in enumerate(later):
        start = first_frame + k * length
        batch = register_writes(regmap, values[n], previous) + [commit]
        previous = values[n]
        deadline = start + length - COMMIT_LEAD
        if start + len(batch) > deadline + 1:
            raise SceneError(f"timing: a frame of {length} cycles is too short for "
                             f"the host's {len(batch)} register writes")
        writes += [(start + t, addr, data) for t, (addr, data) in enumerate(batch)]
        commits.append(start + len(batch) - 1)
    frames = len(sets) + (reset_set is not None)
    last = first_frame + frames * length - 1
    return Program(tuple(writes), ((run_cycle, 1), (last, 0)), last + 1, tuple(commits), sets,
                   timing, n_clocks, reset_set)

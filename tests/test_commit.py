"""The register commit protocol under a host that writes at random times: no frame is drawn
with a half-written set, and no committed set is lost unless a newer one replaced it within
the same frame. Also ``run`` dropping and returning, and unknown writes, at the top level.
(``test_reset`` resets in mid-frame.)"""

import numpy as np
import pytest
from golden.fixed import frame_registers, trace_fixed_raw
from golden.frames import COMMIT_LEAD, SYNC_FIELDS, frame_cycles, frame_sets
from golden.qformat import to_unsigned
from hdl.processor import ProcessorConfig
from sim.host import Program, program_for, register_values, register_writes
from sim.simulation import frames_from_stream, simulate_program
from sim.simulation.amaranth_backend import replay
from tests.conftest import small_scene


GROUND = dict(kind="horizontal", height_m=0.0)
RIDGE = dict(kind="plane", normal=[0.0, 1.0, 0.6], d_m=120.0)

#: Small frames: 16x12 in 24x16 cycles, blanking enough for the pipeline to drain.
SIZE = dict(width=16, height=12, h_blank=8, v_blank=4)


def _pool():
    """Register sets that differ in a few registers or in many: the eye only, the attitude,
    the surfaces."""
    return [small_scene(**SIZE),
            small_scene(**SIZE, position_m=[0.0, 40.0, 0.0]),
            small_scene(**SIZE, position_m=[30.0, 120.0, -20.0]),
            small_scene(**SIZE, pitch_deg=-9.0, roll_deg=20.0),
            small_scene(**SIZE, pitch_deg=-4.0, yaw_deg=70.0, surfaces=[GROUND, RIDGE]),
            small_scene(**SIZE, pitch_deg=-12.0, yaw_deg=-140.0, roll_deg=-35.0,
                        surfaces=[RIDGE]),
            small_scene(**SIZE, pitch_deg=-6.0, position_m=[5.0, 60.0, 9.0],
                        surfaces=[GROUND, RIDGE])]


def _random_run(rng, frame, rise, cycles):
    """``run``'s changes from cycle ``rise`` on, and the frame starts they give, worked out by
    hand frame by frame: runs of 1 to 6 frames, each ending with ``run`` low at its last cycle;
    low for that cycle only, a third of the time (high again in the idle cycle right after the
    stop), or else from somewhere in the last frame until up to two frames after it. Also the
    number of restarts right after a stop."""
    run, starts, restarts = [], [], 0
    while rise < cycles:
        run.append((rise, 1))
        start = rise + 3                    # START_CYCLES, counted by hand in test_raster
        n = int(rng.integers(1, 7))
        starts += [start + k * frame for k in range(n)]
        last = start + n * frame - 1
        if rng.random() < 0.3:
            run.append((last, 0))
            rise, restarts = last + 1, restarts + 1
        else:
            run.append((int(rng.integers(last - frame + 1, last + 1)), 0))
            rise = last + 1 + int(rng.integers(2 * frame))
    return run, [start for start in starts if start < cycles], restarts


def random_program(processor, rng, frames):
    """A host that writes the registers of randomly chosen sets, one register at a time at
    random cycles (in the swap's cycle too), with unknown and repeated writes among them, and
    commits each set after its last write: sometimes twice, sometimes with nothing written
    since, and often in one of the three cycles before a frame's start, the edge of
    ``COMMIT_LEAD``. ``run`` drops now and then (``_random_run``). Returns the Program, the
    pool's sets, the frame starts worked out by hand and the restarts right after a stop."""
    scenes = _pool()
    timing = scenes[0].timing
    regmap = processor.register_map
    pool = [frame_registers(scene, processor.formats) for scene in scenes]
    values = [register_values(regmap, regs, timing) for regs in pool]
    commit = regmap.commit_address
    unknown = range(commit + 1, 1 << regmap.addr_bits)
    frame = frame_cycles(timing, processor.clocks_per_pixel)
    cycles = (frames + 4) * frame
    # The first set in a burst from cycle 0 (every register and the commit), run after it.
    first = len(regmap.fields) + 1
    run, starts, restarts = _random_run(rng, frame, first + 5, cycles)
    writes, commits, sets = [], [], []
    t, shadow = 0, None
    while t < cycles:
        choice = int(rng.integers(len(pool))) if shadow is not None else 0
        batch = register_writes(regmap, values[choice], shadow)
        if shadow is not None:
            # Repeats of registers that already hold their value, and writes nowhere.
            for _ in range(int(rng.integers(0, 4))):
                addr = int(rng.integers(len(regmap.fields)))
                name, shape = regmap.fields[addr]
                batch.insert(int(rng.integers(len(batch) + 1)),
                             (addr, to_unsigned(values[choice][name], shape.width)))
            if unknown and rng.random() < 0.2:
                batch.insert(int(rng.integers(len(batch) + 1)),
                             (int(rng.choice(unknown)), int(rng.integers(1 << 20))))
        # Most sets in a burst, some spread over several frames.
        spread = 1 if shadow is None else \
            3 if rng.random() < 0.7 else 3 * frame // max(1, len(batch))
        for addr, data in batch:
            writes.append((t, addr, data))
            t += 1 + int(rng.integers(spread))
        if shadow is not None and rng.random() < 0.4:
            # At the edge: 1, 2 or 3 cycles before the next frame's start.
            ahead = [start for start in starts if start - 3 >= t]
            if ahead:
                t = ahead[0] - int(rng.integers(1, 4))
        shadow = values[choice]
        for _ in range(1 + (rng.random() < 0.15)):
            writes.append((t, commit, 0))
            commits.append(t)
            sets.append(pool[choice])
            t += 1 + int(rng.integers(4))
        t += int(rng.integers(frame // 2 if rng.random() < 0.6 else 2 * frame))
    keep = [n for n, c in enumerate(commits) if c < cycles]
    program = Program(tuple(w for w in writes if w[0] < cycles), tuple(run), cycles,
                      tuple(commits[n] for n in keep), tuple(sets[n] for n in keep), timing,
                      processor.clocks_per_pixel)
    return program, pool, starts, restarts


@pytest.mark.parametrize("seed, n", [(1, 1), (2, 1), (3, 4)])
def test_random_host_timing_never_tears_a_frame(seed, n):
    processor = ProcessorConfig(clocks_per_pixel=n)
    rng = np.random.default_rng(seed)
    program, pool, starts, restarts = random_program(processor, rng, frames=120)
    assert program.frame_starts() == starts
    # The edges are there: commits 1, 2 and 3 cycles before a start, restarts in the cycle
    # after a stop, and sets committed but never shown, a newer one committed before the frame.
    commits = set(program.commits)
    for lead in (1, 2, 3):
        assert sum(start - lead in commits for start in starts) >= 5, lead
    assert restarts >= 3
    shown = set(frame_sets(program.commits, starts))
    assert any(n not in shown for n in range(max(shown)))

    result = simulate_program(processor, program, backend="verilator")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"][:3]

    # The same property from the hardware's output alone: every frame drawn is the golden
    # frame of exactly one set of the pool, and it is the set of the last commit made
    # COMMIT_LEAD cycles or more before the frame reached the raster, so that a set is skipped
    # only when a newer one was committed before the same frame.
    rows, cols = np.arange(program.timing.height), np.arange(program.timing.width)
    golden = [trace_fixed_raw(regs, processor.formats, rows, cols) for regs in pool]
    drawn = frames_from_stream(result.stream, program.timing, n)
    assert len(drawn) >= 100
    first = np.asarray(result.stream["frame_start"], dtype=bool)
    drawn_starts = np.flatnonzero(first & ~np.roll(first, 1)) - processor.latency
    kinds = [pool.index(regs) for regs in program.sets]
    seen = set()
    for frame, start in zip(drawn, drawn_starts):
        same = [i for i, raw in enumerate(golden)
                if all(np.array_equal(frame[name], raw[name]) for name in raw)]
        assert len(same) == 1, same
        last = max(n for n, t in enumerate(program.commits) if t <= start - COMMIT_LEAD)
        assert same[0] == kinds[last]
        seen.add(same[0])
    assert len(seen) == len(pool)


def _sequence(config, program):
    """Replay ``program`` in Amaranth's simulator; returns, per cycle, the packed output,
    ``pending`` and ``unknown_writes``."""
    processor = config.build()
    out = processor.out.as_value()
    return replay(processor, program, lambda ctx: (ctx.get(out), ctx.get(processor.pending),
                                                   ctx.get(processor.unknown_writes)))[0]


def test_run_dropping_and_unknown_writes_at_the_top_level():
    """``run`` low for one frame end stops the raster there; the frame after the restart shows
    the set committed meanwhile. Writes to unknown addresses change nothing and are counted."""
    processor = ProcessorConfig()
    scenes = [small_scene(**SIZE), small_scene(**SIZE, pitch_deg=-9.0, roll_deg=20.0)]
    base = program_for(processor, scenes[:1])
    regmap = processor.register_map
    frame = base.timing.frame_cycles
    start = base.frame_starts()[0]
    # Run drops in frame 0 and returns in the middle of where frame 1 would be.
    run = base.run[:1] + ((start + 10, 0), (start + frame + 50, 1))
    second = register_values(regmap, frame_registers(scenes[1], processor.formats),
                             base.timing)
    first = register_values(regmap, base.sets[0], base.timing)
    late = start + frame + 5
    batch = register_writes(regmap, second, first)
    writes = list(base.writes)
    writes += [(late + i, addr, data) for i, (addr, data) in enumerate(batch)]
    writes += [(late + len(batch), regmap.commit_address + 2, 77),
               (late + len(batch) + 1, regmap.commit_address, 0),
               (late + len(batch) + 2, (1 << regmap.addr_bits) - 1, 5)]
    commits = (base.commits[0], late + len(batch) + 1)
    restart = start + frame + 50 + 3
    program = Program(tuple(writes), run + ((restart + frame - 1, 0),), restart + frame,
                      commits, (base.sets[0], frame_registers(scenes[1], processor.formats)),
                      base.timing)
    # Hand count: frame 0 at `start`; stopped at its end; restarted 3 cycles after run rose.
    assert program.frame_starts() == [start, restart]
    result = simulate_program(processor, program, backend="amaranth")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"][:3]
    assert len(result.frames) == 2
    got = _sequence(processor, program)
    assert (1 << regmap.addr_bits) - 1 != regmap.commit_address
    assert got[-1][2] == 2
    # pending: from each commit's landing to the swap before the next frame.
    pending = [t for t, (_, p, _) in enumerate(got) if p]
    assert pending == [*range(commits[0] + 2, start), *range(commits[1] + 2, restart)]
    # The raster stood still between the frames: no sync at all.
    stream = result.stream
    idle = slice(start + frame + processor.latency, restart + processor.latency)
    assert not any(stream[name][idle].any() for name in SYNC_FIELDS)

"""Reset in mid-frame, on every backend: from the cycle after the reset the output is a fresh
run's, as ``golden.frames`` specifies (reset empties the register banks and the raster waits at
pixel (0, 0)). ``test_regs`` checks that reset empties every bank."""

import pytest

from hdl.processor import ProcessorConfig
from sim.host import Program, program_for
from sim.simulation import BACKENDS, compare, frames_from_stream, unpack
from sim.simulation.amaranth_backend import replay
from sim.simulation.verilator_backend import build_key
from tests.conftest import small_scene


#: Small frames: 16x12 in 24x16 cycles, blanking enough for the pipeline to drain.
SIZE = dict(width=16, height=12, h_blank=8, v_blank=4)


@pytest.fixture(scope="module")
def processor():
    return ProcessorConfig()


def _reset_run(processor):
    """A host that draws three frames and is reset in the middle of frame 1, with frame 2's
    set committed and pending, then starts afresh in the cycle after the reset: two frames of
    other sets. Returns the first run's Program, the fresh run's, the reset's cycle and the
    Program of the two joined."""
    scenes = [small_scene(**SIZE), small_scene(**SIZE, pitch_deg=-9.0, roll_deg=20.0)]
    before = program_for(processor, scenes + scenes[:1])
    after = program_for(processor, scenes[::-1])
    reset = before.frame_starts()[1] + 100
    shift = reset + 1
    joined = Program(
        tuple(w for w in before.writes if w[0] <= reset) +
        tuple((t + shift, a, d) for t, a, d in after.writes),
        tuple((t, v) for t, v in before.run if t <= reset) + ((reset, 0),) +
        tuple((t + shift, v) for t, v in after.run),
        shift + after.cycles, (), (), before.timing)
    return before, after, reset, joined


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_reset_in_mid_frame_starts_over(processor, backend):
    """The output is the fresh run's from the cycle after the reset: every sync signal on
    every cycle, every pixel field on every active pixel, both frames."""
    _, after, reset, joined = _reset_run(processor)
    words, _ = BACKENDS[backend](processor, joined, reset_at={reset})
    tail = unpack(words[reset + 1:], processor.output_layout)
    comparison = compare(tail, after, processor.formats, processor.latency)
    assert comparison.ok, comparison.first[:3]
    assert len(frames_from_stream(tail, after.timing)) == 2


def test_reset_clears_the_pending_set(processor):
    """The set committed for frame 2 is pending up to the reset's edge, and not after it."""
    before, _, reset, joined = _reset_run(processor)
    assert before.commits[2] < reset
    dut = processor.build()
    pending, _ = replay(dut, joined, lambda ctx: ctx.get(dut.pending), reset_at={reset})
    assert pending[reset:reset + 2] == [1, 0]


def test_reset_build_has_a_key_of_its_own(processor):
    assert build_key(processor, reset=True) != build_key(processor)
    assert build_key(processor, "--trace", reset=True) != build_key(processor, "--trace")

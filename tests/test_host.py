import re

import pytest

from golden.fixed import frame_registers
from golden.scene import SceneError, Timing
from hdl.processor import ProcessorConfig
from sim.host import check_timing, program_for, register_values, register_writes
from tests.conftest import small_scene


PROCESSOR = ProcessorConfig()


def test_timing_beyond_the_counters_is_refused():
    fits = Timing(64, 48, 4095, 52, 25.0, (64, 65), (48, 49))
    check_timing(PROCESSOR, fits)
    with pytest.raises(SceneError, match=re.escape(
            "timing: h_total = 4096, v_total = 52; the raster's 12-bit counters hold totals of "
            "at most 4095")):
        check_timing(PROCESSOR, Timing(64, 48, 4096, 52, 25.0, (64, 65), (48, 49)))


def test_writes_carry_bit_patterns_and_only_what_changed():
    scene = small_scene()
    regmap = PROCESSOR.register_map
    values = register_values(regmap, frame_registers(scene, PROCESSOR.formats), scene.timing)
    writes = dict(register_writes(regmap, values))
    assert sorted(writes) == list(range(len(regmap.fields)))
    # The default scene looks down: a negative value, written as its two's complement pattern.
    f0, shape = regmap.addresses["f0"], dict(regmap.fields)["f0"]
    assert values["f0"] < 0 and writes[f0] == values["f0"] + (1 << shape.width)
    moved = dict(values, eye1=values["eye1"] + 1)
    assert register_writes(regmap, moved, values) == [(regmap.addresses["eye1"],
                                                       values["eye1"] + 1)]


def test_program_commits_every_frame_in_time():
    # By hand: 33 registers written in cycles 0-32 and committed in 33; run rises in 34, so
    # frame 0 starts in 37 (START_CYCLES), and the frames of 80x52 cycles follow every 4160.
    # Each later scene moves the aircraft along one axis, so only eye0, then eye2, differ:
    # one write at the start of the frame before, and the commit in the next cycle.
    size = dict(width=64, height=48, h_blank=16, v_blank=4)
    scenes = [small_scene(**size), small_scene(position_m=[40.0, 300.0, 0.0], **size),
              small_scene(position_m=[40.0, 300.0, 25.0], **size)]
    program = program_for(PROCESSOR, scenes)
    regmap = PROCESSOR.register_map
    assert len(regmap.fields) == 33
    assert program.frame_starts() == [37, 4197, 8357]
    assert program.commits == (33, 38, 4198)
    assert [(t, addr) for t, addr, _ in program.writes[33:]] == [
        (33, regmap.commit_address), (37, regmap.addresses["eye0"]), (38, regmap.commit_address),
        (4197, regmap.addresses["eye2"]), (4198, regmap.commit_address)]
    assert program.run == ((34, 1), (8357 + 4160 - 1, 0))
    assert program.frames() == list(program.sets)

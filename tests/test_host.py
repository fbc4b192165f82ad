import re

import pytest

from golden.fixed import frame_registers
from golden.frames import COMMIT_LEAD
from golden.scene import SceneError, Timing
from hdl.processor import Processor
from sim.host import check_timing, program_for, register_values, register_writes
from tests.conftest import small_scene


PROCESSOR = Processor()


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
    scenes = [small_scene(pitch_deg=-5.0), small_scene(pitch_deg=-6.0), small_scene()]
    program = program_for(PROCESSOR, scenes)
    commit = PROCESSOR.register_map.commit_address
    assert [t for t, addr, _ in program.writes if addr == commit] == list(program.commits)
    starts = program.frame_starts()
    assert len(starts) == 3
    for n, start in enumerate(starts):
        # Frame n's set is the last one committed in time for it.
        assert max(t for t in program.commits if t <= start - COMMIT_LEAD) == program.commits[n]
    assert program.frames() == list(program.sets)

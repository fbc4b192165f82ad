"""The helpers of ``make bench`` (sim.reports.bench); the benchmarks themselves are its run."""

import pytest

from hdl.link import SerialConfig
from hdl.processor import processor_for
from sim.reports.bench import (FLY_DESIGNS, best_time, describe, design_named, designs,
                               moved_aside, scene_named, table, verdict)


def test_verdict_lower_is_better():
    assert verdict(0.15, 0.2) == "met"
    assert verdict(0.2, 0.2) == "met"
    assert verdict(0.3, 0.2) == "missed by 1.50x"


def test_verdict_higher_is_better():
    assert verdict(3e6, 2e6, lower_is_better=False) == "met"
    assert verdict(1e6, 2e6, lower_is_better=False) == "missed by 2.00x"


def test_best_time_calls_the_function_repeat_times():
    calls = []
    seconds = best_time(lambda: calls.append(1), repeat=3)
    assert len(calls) == 3 and 0 <= seconds < 1


def test_table():
    assert table(("a", "b"), [("1", "2"), ("3", "")]) == ["| a | b |", "|---|---|",
                                                           "| 1 | 2 |", "| 3 |  |"]


def test_moved_aside_puts_back_what_was_there(tmp_path):
    kept, missing = tmp_path / "kept", tmp_path / "missing"
    kept.mkdir()
    (kept / "old").write_text("old")
    with moved_aside(kept, missing):
        assert not kept.exists()
        kept.mkdir()
        (kept / "new").write_text("new")
        missing.mkdir()
    assert [p.name for p in kept.iterdir()] == ["old"]
    assert missing.exists()


def test_moved_aside_puts_back_after_an_error(tmp_path):
    kept = tmp_path / "kept"
    kept.mkdir()
    with pytest.raises(RuntimeError, match=r"^inside$"):
        with moved_aside(kept):
            raise RuntimeError("inside")
    assert kept.is_dir()


def test_designs_are_the_processors_cpproc_builds():
    measured = designs()
    for name in ("airfield", "cruise"):
        assert design_named(measured, name).config == processor_for(scene_named(name))
    default = scene_named("default")
    assert design_named(measured, "default").config == processor_for(default)
    assert design_named(measured, "default, DVI").config == processor_for(default, video="dvi")
    serial = design_named(measured, "serial core")
    assert serial.serial and isinstance(serial.config, SerialConfig)
    assert serial.config.processor == processor_for(default, video="dvi")
    assert not design_named(measured, "airfield").serial
    assert all(design_named(measured, name) for name in FLY_DESIGNS)
    for name in ("default", "airfield"):
        assert design_named(measured, f"{name}, N = 4").config == \
            processor_for(scene_named(name), clocks_per_pixel=4)


def test_describe_names_the_configuration_and_latency():
    dvi = design_named(designs(), "default, DVI")
    name, scene, configuration, latency = describe(dvi)
    assert (name, scene) == ("default, DVI", "default")
    assert configuration.startswith(f"`{dvi.config!r}`, colour stage")
    assert latency == f"{dvi.config.latency} cycles, TMDS {dvi.config.video_latency} more"

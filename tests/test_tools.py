"""The flows' tool runner, with stand-in tools: what a tool prints, its time by stage, its
progress, its one-line error, and the time limit that stops it."""

import re
import stat
import sys

import pytest

from sim.fpga.tools import PROGRESS_PERIOD_S, Runner, ToolError, first_error, installed


class FlowError(ToolError):
    """A flow's own error class, as SynthError and BoardError are."""


def stand_in(path, body):
    """An executable Python script at ``path``; its command line."""
    path.write_text(f"#!{sys.executable}\nimport sys, time\n{body}")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return [str(path)]


def test_a_run_gives_the_code_and_output_and_adds_up_its_stage(tmp_path):
    tool = stand_in(tmp_path / "tool", "print('out'); print('err', file=sys.stderr)\n"
                                       "open('made', 'w').write('here'); sys.exit(3)\n")
    runner = Runner(tmp_path, flow="flow")
    assert runner.run("yosys", tool) == (3, "out\nerr\n")
    assert (tmp_path / "made").read_text() == "here"
    runner.run("nextpnr", tool)
    first = runner.seconds["yosys"]
    runner.run("yosys", tool)
    assert list(runner.seconds) == ["yosys", "nextpnr"]
    assert runner.seconds["yosys"] > first > 0


def test_progress_tells_the_stage_and_its_time_so_far(tmp_path):
    tool = stand_in(tmp_path / "tool", f"time.sleep({2.5 * PROGRESS_PERIOD_S})\n")
    told = []
    Runner(tmp_path, flow="flow", progress=lambda *a: told.append(a)).run("nextpnr", tool)
    stages, seconds = zip(*told)
    assert set(stages) == {"nextpnr"}
    assert seconds[0] == 0 and len(seconds) >= 4
    assert list(seconds) == sorted(seconds)
    assert seconds[-1] >= 2.5 * PROGRESS_PERIOD_S


def test_a_failure_is_one_line_naming_the_tool_and_its_first_error(tmp_path):
    tool = stand_in(tmp_path / "tool", "print('Warning: w'); print('ERROR: the first ')\n"
                                       "print('ERROR: the second'); sys.exit(1)\n")
    runner = Runner(tmp_path, flow="flow", error=FlowError)
    code, output = runner.run("yosys", tool)
    error = runner.failure("yosys", tmp_path / "yosys.log", output)
    assert isinstance(error, FlowError) and code == 1
    assert str(error) == f"yosys failed (see {tmp_path / 'yosys.log'}): the first"


def test_the_time_limit_kills_the_tool(tmp_path):
    tool = stand_in(tmp_path / "slow-tool", "time.sleep(1); open('late', 'w').write('')\n")
    runner = Runner(tmp_path, flow="build", timeout_s=0.2, error=FlowError)
    with pytest.raises(FlowError, match=r"^slow-tool did not finish within the build's "
                                        r"0\.2 s$"):
        runner.run("ecppack", tool)
    # The limit is the flow's: it has run out for the next tool too.
    with pytest.raises(FlowError, match=r"^slow-tool did not finish"):
        runner.run("ecppack", tool)
    assert not (tmp_path / "late").exists()


def test_first_error():
    assert first_error("Info: a\nERROR: one\nERROR: two\n") == "one"
    assert first_error("Info: a\n  the last line  \n\n") == "the last line"
    assert first_error("") == "no output"


def test_installed(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    assert installed("no-such-tool") is None
    (path,) = stand_in(tmp_path / "some-tool", "")
    assert installed("some-tool") == path
    assert re.fullmatch(r".*python[\d.]*", installed(f"python{sys.version_info.major}"))

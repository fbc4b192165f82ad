"""The flows' tools (yosys, nextpnr, ecppack, as YoWASP ships them), run one at a time in a build
directory under one time limit: each found, timed, its output kept for the one-line error it
fails with, and its progress told to a callback.

Each tool writes its own log where its command line says (``-l``); the runner keeps what it
prints, which with ``-q`` is its warnings and errors, for the error message.
"""

import shutil
import subprocess
import sys
import time
from pathlib import Path


__all__ = ["PROGRESS_PERIOD_S", "ToolError", "Runner", "installed", "first_error"]


#: How often a running tool's progress is told, in seconds.
PROGRESS_PERIOD_S = 1.0


class ToolError(RuntimeError):
    """A tool is missing, failed on its input, or ran out of time. The message is one line."""


def installed(command):
    """The path of ``command`` beside the running Python (a virtual environment's YoWASP
    tools), else on PATH; None if it is in neither."""
    beside = Path(sys.executable).parent / command
    if beside.exists():
        return str(beside)
    return shutil.which(command)


def first_error(text):
    """The first ``ERROR:`` message of a tool's log, else its last line."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    for line in lines:
        if line.startswith("ERROR:"):
            return line[len("ERROR:"):].strip()
    return lines[-1] if lines else "no output"


class Runner:
    """Runs a flow's tools in one directory, one at a time, under one time limit for them all.

    The limit starts when the runner is made: work the flow does in its own process before the
    first tool counts against it, but is not stopped by it. A tool still running when the limit
    runs out is killed.

    Parameters
    ----------
    cwd : path-like
        The directory every tool runs in.
    flow : str
        What the limit is the time of, as the timeout's message says it: ``"flow"``,
        ``"build"``.
    timeout_s : float, optional
        Time for all the tools together, no limit by default.
    env : dict, optional
        The tools' environment, the running process's by default.
    error : type
        The :class:`ToolError` (sub)class raised.
    progress : callable, optional
        ``progress(stage, seconds)``, with the seconds since the stage's tool started: called
        as it starts, every :data:`PROGRESS_PERIOD_S` while it runs, and as it ends.

    Members
    -------
    seconds : dict
        Stage -> the seconds its tool ran, the runs of a stage run again added up, in the
        order the stages first ran.
    """

    def __init__(self, cwd, *, flow, timeout_s=None, env=None, error=ToolError, progress=None):
        self._cwd = cwd
        self._flow = flow
        self._timeout_s = timeout_s
        self._deadline = None if timeout_s is None else time.monotonic() + timeout_s
        self._env = env
        self._error = error
        self._progress = progress
        self.seconds = {}

    def run(self, stage, command):
        """Run ``command`` (a list, the tool's path first) for ``stage``.

        Returns
        -------
        (int, str)
            The return code, and what the tool printed: its standard output, then its
            standard error.

        Raises
        ------
        ToolError
            Of the runner's class, if the tool is still running when the limit runs out.
        """
        start = time.monotonic()
        self._tell(stage, 0.0)
        with subprocess.Popen(command, cwd=self._cwd, env=self._env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) as process:
            stdout, stderr = self._wait(stage, process, start)
        seconds = time.monotonic() - start
        self.seconds[stage] = self.seconds.get(stage, 0.0) + seconds
        self._tell(stage, seconds)
        return process.returncode, stdout + stderr

    def failure(self, stage, see, output):
        """The error that says ``stage``'s tool failed, where to look (``see``), and the first
        error of its ``output``: raise it."""
        return self._error(f"{stage} failed (see {see}): {first_error(output)}")

    def _wait(self, stage, process, start):
        """``process``'s output once it ends, telling its progress meanwhile; killed, and the
        runner's error raised, when the limit runs out."""
        while True:
            period = PROGRESS_PERIOD_S
            if self._deadline is not None:
                period = min(period, max(self._deadline - time.monotonic(), 0.0))
            try:
                # Called again after a timeout, communicate loses none of the output.
                return process.communicate(timeout=period)
            except subprocess.TimeoutExpired:
                if self._deadline is not None and time.monotonic() >= self._deadline:
                    process.kill()
                    process.communicate()
                    raise self._error(f"{Path(process.args[0]).name} did not finish within "
                                      f"the {self._flow}'s {self._timeout_s:g} s") from None
                self._tell(stage, time.monotonic() - start)

    def _tell(self, stage, seconds):
        if self._progress is not None:
            self._progress(stage, seconds)

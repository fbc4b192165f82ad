"""The divider and the square root proved with SymbiYosys, not only sampled.

End to end at a reduced width: for every input on every cycle, the output ``latency`` cycles
later equals the definition (``golden.fixed.divide_int``, ``golden.fixed.isqrt``), written
here as HDL beside the unit. A pipeline without feedback is a function of the inputs it holds,
so a bounded check one cycle past its latency covers every input: it is a proof.

Stage by stage at the full width of the sphere and plane units: each stage keeps the invariant
that makes the result exact. For the divider, rem < D stays rem < D, and 2·rem + bit =
rem_out + fits·D; the overflow stage establishes rem = N >> q_bits < D, so after q_bits stages
N = quot·D + rem with rem < D, which is quot = floor(N / D). For the square root,
rem <= 2·root stays rem_out <= 2·root_out, and 4·rem + pair = rem_out + fits·(4·root + 1);
starting from rem = root = 0, after every stage prefix(x) = root^2 + rem with
rem <= 2·root, which is root = floor(sqrt(prefix(x))).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from amaranth.asserts import AnySeq
from amaranth.back import rtlil
from amaranth.hdl import Assume, Assert, ClockDomain, Elaboratable, Module, Mux, Signal, signed

from golden.formats import Formats
from hdl.divider import DivideStep, Divider
from hdl.sqrt import RootStep, SquareRoot


BIN = Path(sys.executable).parent


def _tool(name):
    path = shutil.which(name, path=str(BIN)) or shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is not installed: `make test` installs it with the project's "
                    f"test dependencies")
    return path


def prove(design, tmp_path, depth):
    """Run SymbiYosys's bounded check on ``design`` to ``depth`` cycles; (passed, log)."""
    # sby calls the tools by their plain names.
    tools = tmp_path / "bin"
    tools.mkdir()
    for name in ("yosys", "yosys-smtbmc", "yosys-witness"):
        (tools / name).symlink_to(_tool(f"yowasp-{name}"))
    (tmp_path / "top.il").write_text(rtlil.convert(design, ports=[design.domain.clk]))
    (tmp_path / "proof.sby").write_text(
        f"[options]\nmode bmc\ndepth {depth}\n\n[engines]\nsmtbmc yices\n\n"
        f"[script]\nread_rtlil top.il\nchformal -lower\nprep -top top\n\n[files]\ntop.il\n")
    env = dict(os.environ, PATH=f"{tools}{os.pathsep}{BIN}{os.pathsep}{os.environ['PATH']}")
    result = subprocess.run([_tool("yowasp-sby"), "-f", "proof.sby"], cwd=tmp_path, env=env,
                            capture_output=True, text=True)
    log = result.stdout + result.stderr
    assert "DONE (PASS" in log or "DONE (FAIL" in log, log
    return "DONE (PASS" in log, log


class _Harness(Elaboratable):
    """A formal harness: its own clock domain with no reset, exported as the clock port."""

    def __init__(self):
        self.domain = ClockDomain("sync", reset_less=True)

    def elaborate(self, platform):
        m = Module()
        m.domains.sync = self.domain
        self.check(m)
        return m

    @staticmethod
    def history(m, value, depth, name):
        """``value`` from ``depth`` cycles ago."""
        for i in range(depth):
            past = Signal.like(value, name=f"{name}{i}")
            m.d.sync += past.eq(value)
            value = past
        return value

    @staticmethod
    def warmed(m, cycles):
        """High once ``cycles`` cycles have passed."""
        count = Signal(range(cycles + 1))
        with m.If(count < cycles):
            m.d.sync += count.eq(count + 1)
        return count == cycles


class DividerSpec(_Harness):
    """The whole divider against floor(|F|·2**shift / |G|), its signs and its overflow."""

    def __init__(self, skew=0, **widths):
        super().__init__()
        self.widths = widths        # Divider's keyword arguments
        self.skew = skew            # > 0 checks against the wrong cycle: the proof must fail

    def check(self, m):
        m.submodules.dut = dut = Divider(**self.widths)
        f_bits, g_bits, q_bits, shift = (self.widths[name]
                                         for name in ("f_bits", "g_bits", "q_bits", "shift"))
        f, g = AnySeq(signed(f_bits)), AnySeq(signed(g_bits))
        m.d.comb += [dut.f.eq(f), dut.g.eq(g)]
        depth = dut.latency + self.skew
        f, g = self.history(m, f, depth, "f"), self.history(m, g, depth, "g")
        meets = ((f > 0) & (g > 0)) | ((f < 0) & (g < 0))
        q = (abs(f) << shift) // Mux(g == 0, 1, abs(g))
        overflow = meets & (q >= (1 << q_bits))
        with m.If(self.warmed(m, depth)):
            m.d.comb += [Assert(dut.meets == meets), Assert(dut.overflow == overflow),
                         Assert(dut.q == Mux(meets & ~overflow, q, 0))]


class SquareRootSpec(_Harness):
    """The whole square root: r^2 <= x < (r + 1)^2."""

    def __init__(self, x_bits):
        super().__init__()
        self.x_bits = x_bits

    def check(self, m):
        m.submodules.dut = dut = SquareRoot(x_bits=self.x_bits)
        x = AnySeq(self.x_bits)
        m.d.comb += dut.x.eq(x)
        x = self.history(m, x, dut.latency, "x")
        r = dut.r
        with m.If(self.warmed(m, dut.latency)):
            m.d.comb += [Assert(r * r <= x), Assert(x < (r + 1) * (r + 1))]


class StepSpec(_Harness):
    """The invariants of a divider stage at each of ``d_bits`` and of every square-root stage
    of a ``x_bits`` root, all at once: combinational, so a check of one cycle proves them.
    Without ``invariant`` the stages' inputs are not assumed to keep it: the proof must fail."""

    def __init__(self, d_bits, x_bits, invariant=True):
        super().__init__()
        self.d_bits, self.x_bits, self.invariant = d_bits, x_bits, invariant

    def check(self, m):
        for d_bits in self.d_bits:
            m.submodules[f"div{d_bits}"] = step = DivideStep(d_bits=d_bits)
            rem, div, bit = AnySeq(d_bits), AnySeq(d_bits), AnySeq(1)
            m.d.comb += [step.rem.eq(rem), step.divisor.eq(div), step.bit.eq(bit),
                         Assert(step.rem_out < div),
                         Assert(2 * rem + bit == step.rem_out + Mux(step.fits, div, 0))]
            if self.invariant:
                m.d.comb += Assume(rem < div)
        for i in range(SquareRoot.latency_for(x_bits=self.x_bits)):  # one root bit a stage
            m.submodules[f"root{i}"] = step = RootStep(i=i)
            rem, root, pair = AnySeq(i + 1), AnySeq(max(i, 1)), AnySeq(2)
            fits = step.root_out[0]
            m.d.comb += [step.rem.eq(rem), step.root.eq(root), step.pair.eq(pair),
                         Assert(step.rem_out <= 2 * step.root_out),
                         Assert(step.root_out == 2 * root + fits),
                         Assert(4 * rem + pair ==
                                step.rem_out + Mux(fits, 4 * root + 1, 0))]
            if self.invariant:
                m.d.comb += Assume(rem <= 2 * root)
            if i == 0:
                m.d.comb += Assume(root == 0)


SMALL_DIVIDER = dict(f_bits=8, g_bits=6, q_bits=8, shift=3)


def test_divider_end_to_end_at_8_bits(tmp_path):
    passed, log = prove(DividerSpec(**SMALL_DIVIDER), tmp_path,
                        depth=Divider.latency_for(**SMALL_DIVIDER) + 2)
    assert passed, log


def test_divider_proof_catches_a_wrong_latency(tmp_path):
    # The same check one cycle late must fail: the proof is not vacuous.
    passed, _ = prove(DividerSpec(skew=1, **SMALL_DIVIDER), tmp_path,
                      depth=Divider.latency_for(**SMALL_DIVIDER) + 3)
    assert not passed


def test_square_root_end_to_end_at_12_bits(tmp_path):
    passed, log = prove(SquareRootSpec(12), tmp_path, depth=SquareRoot.latency_for(x_bits=12) + 2)
    assert passed, log


def _full_width(invariant=True):
    fm = Formats()
    # The plane units' divider, the sphere unit's, and the sphere unit's root.
    return StepSpec((fm.g.width, fm.sphere_g.width), fm.disc.width - 1, invariant)


def test_stages_at_full_width(tmp_path):
    passed, log = prove(_full_width(), tmp_path, depth=1)
    assert passed, log


def test_stage_proof_needs_the_invariant(tmp_path):
    passed, _ = prove(_full_width(invariant=False), tmp_path, depth=1)
    assert not passed

"""Runs the processor in Amaranth's Python simulator."""

import time
from pathlib import Path

from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from .stream import pack_ints
from .vcd import trim_vcd


__all__ = ["replay", "run_amaranth"]


def replay(processor, program, sample, reset_at=(), vcd=None, vcd_window=None):
    """Replay ``program`` on ``processor`` (a ``hdl.processor.Processor`` or
    ``hdl.link.SerialProcessor``): in every cycle the host's inputs are set, then
    ``sample(ctx)`` is called, then the clock rises. With ``reset_at`` (cycles), the ``sync``
    domain's reset is high in those cycles. Returns the samples, one per cycle, and the
    simulation's wall time in seconds.

    With ``vcd`` (a path), writes a waveform of the cycles in ``vcd_window`` = (first, last),
    the whole run when it is None.
    """
    writes = {t: (addr, value) for t, addr, value in program.writes}
    run = program.run_levels()
    top, reset = processor, None
    if reset_at:
        top = Module()
        top.domains.sync = domain = ClockDomain()
        top.submodules.processor = processor
        reset = domain.rst
    samples = []

    serial = "rx" in processor.signature.members

    async def host(ctx):
        for t in range(program.cycles):
            write = writes.get(t)
            if serial:
                # A serial core (hdl.link.SerialProcessor): a write sets the rx pin to its
                # data's bit 0 from its cycle on, as in the Verilator harness.
                if write is not None:
                    ctx.set(processor.rx, write[1] & 1)
            else:
                if write is not None:
                    ctx.set(processor.reg_addr, write[0])
                    ctx.set(processor.reg_data, write[1])
                ctx.set(processor.reg_we, write is not None)
            ctx.set(processor.run, int(run[t]))
            if reset is not None:
                ctx.set(reset, t in reset_at)
            samples.append(sample(ctx))
            await ctx.tick()

    period = program.timing.period_ns * 1e-9
    sim = Simulator(top)
    sim.add_clock(period)
    sim.add_testbench(host)
    start = time.perf_counter()
    if vcd is None:
        sim.run()
    else:
        # Amaranth dumps from time 0 only: dump the run, then cut the window out of it.
        vcd = Path(vcd)
        vcd.parent.mkdir(parents=True, exist_ok=True)
        whole = vcd.with_suffix(".whole.vcd")
        with sim.write_vcd(str(whole)):
            sim.run()
        first, last = vcd_window if vcd_window is not None else (0, program.cycles)
        trim_vcd(whole, vcd, first * period, last * period)
        whole.unlink()
    return samples, time.perf_counter() - start


def run_amaranth(design, program, reset_at=(), vcd=None, vcd_window=None):
    """Replay ``program`` on the hardware ``design`` (``hdl.processor.ProcessorConfig`` or
    ``hdl.link.SerialConfig``) describes, with reset high in the cycles ``reset_at``; returns
    the packed output words, (cycles, words) uint64, and the simulation's wall time in seconds
    (see :func:`replay`)."""
    processor = design.build()
    out = processor.out.as_value()
    raw, elapsed = replay(processor, program, lambda ctx: ctx.get(out), reset_at=reset_at,
                          vcd=vcd, vcd_window=vcd_window)
    return pack_ints(raw, design.output_layout), elapsed

"""Driving a pipelined component in Amaranth's simulator: one input set per clock in, one
output set per clock out, ``latency`` cycles later."""

from amaranth.sim import Simulator


def run_pipeline(dut, inputs, outputs, latency, constants=None):
    """Feed ``inputs`` (a list of [(signal, value), ...]) one per clock, holding ``constants``
    ([(signal, value), ...]) throughout; return, for each input, {name: value} of ``outputs``
    ({name: signal}) sampled ``latency`` cycles after it went in. (Signals are not hashable,
    so pairs rather than dicts.)"""
    got = []

    async def testbench(ctx):
        for signal, value in constants or ():
            ctx.set(signal, value)
        for t in range(len(inputs) + latency):
            if t < len(inputs):
                for signal, value in inputs[t]:
                    ctx.set(signal, value)
            if t >= latency:
                got.append({name: ctx.get(signal) for name, signal in outputs.items()})
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    return got


def footprint_constants(dut, steps, a):
    """The footprint's per-frame inputs of ``dut`` (``hdl.footprint.Footprint`` or an
    anisotropic ``hdl.colour.ColourStage``): A's registers ``a`` (9, row-major) and each
    surface's (K_col, S_col, K_row, S_row) of ``steps``, as run_pipeline's constants."""
    from golden.footprint import A_REGISTERS
    from hdl.footprint import STEP_LAYOUT
    constants = [(dut.a[i], a[column]) for i, column in enumerate(A_REGISTERS)]
    for j, registers in enumerate(steps):
        constants += [(dut.steps[j][name], value)
                      for name, value in zip(STEP_LAYOUT.members, registers)]
    return constants

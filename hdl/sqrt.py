from amaranth.hdl import Cat, Const, Module, Mux, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out


__all__ = ["RootStep", "SquareRoot"]


class RootStep(wiring.Component):
    """Stage ``i`` (``RootStep(i=i)``) of the restoring square root, combinational: the next
    two bits of the radicand join the partial remainder, and 4·root + 1 is subtracted where it
    fits.

    With ``trial = 4·rem + pair``: ``fits = trial >= 4·root + 1``,
    ``rem_out = trial - fits·(4·root + 1)`` and ``root_out = 2·root + fits``. Where
    ``rem <= 2·root``, ``rem_out <= 2·root_out`` again, and the radicand's prefix minus the
    root's square stays the remainder: (4·P + pair) - root_out^2 = rem_out whenever
    P - root^2 = rem. ``tests/test_formal.py`` proves both for every stage of the sphere
    unit's root.

    Members
    -------
    rem : In(unsigned(i + 1))
    root : In(unsigned(max(i, 1)))
    pair : In(2)
    rem_out : Out(unsigned(i + 2))
    root_out : Out(unsigned(i + 1))
    """

    def __init__(self, *, i):
        super().__init__({
            "rem": In(unsigned(i + 1)),
            "root": In(unsigned(max(i, 1))),
            "pair": In(2),
            "rem_out": Out(unsigned(i + 2)),
            "root_out": Out(unsigned(i + 1)),
        })

    def elaborate(self, platform):
        m = Module()
        trial = Signal(unsigned(len(self.rem) + 2))
        subtrahend = Cat(Const(1, 2), self.root)
        fits = Signal()
        m.d.comb += [
            trial.eq(Cat(self.pair, self.rem)),
            fits.eq(trial >= subtrahend),
            self.rem_out.eq(Mux(fits, trial - subtrahend, trial)),
            self.root_out.eq(Cat(fits, self.root)),
        ]
        return m


class SquareRoot(wiring.Component):
    """A pipelined integer square root, one result bit per stage: ``r = floor(sqrt(x))``,
    exactly ``golden.fixed.isqrt``.

    The restoring method, digit by digit: stage i brings down the next two bits of x into the
    partial remainder and subtracts 4·root + 1 where it fits, which sets the next bit of the
    root. The remainder never exceeds 2·root, so each stage needs a subtractor only two bits
    wider than the root so far. Latency ``root_bits`` = ceil(x_bits / 2) cycles; one result per
    clock.

    Parameters
    ----------
    x_bits : int
        Width of the unsigned radicand, at least 2.

    Members
    -------
    x : In(unsigned(x_bits))
    r : Out(unsigned(root_bits))
    """

    def __init__(self, *, x_bits):
        self._latency = self.latency_for(x_bits=x_bits)
        self._x_bits = x_bits
        super().__init__({
            "x": In(unsigned(x_bits)),
            "r": Out(unsigned(self.root_bits)),
        })

    @staticmethod
    def latency_for(*, x_bits):
        """The latency of a ``SquareRoot`` of ``x_bits``: a stage per bit of the root.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if not isinstance(x_bits, int) or x_bits < 2:
            raise ValueError(f"square-root width must be an integer of at least 2, "
                             f"not {x_bits!r}")
        return (x_bits + 1) // 2

    @property
    def root_bits(self):
        """The width of ``r``, ceil(x_bits / 2): a stage each, so also the latency."""
        return self._latency

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        n = self.root_bits
        # An even number of radicand bits, most significant pair first.
        x = Cat(self.x, Const(0, 2 * n - self._x_bits))
        low = x
        rem = Const(0, 1)
        root = Const(0, 1)
        for i in range(n):
            m.submodules[f"step{i}"] = step = RootStep(i=i)
            m.d.comb += [step.rem.eq(rem), step.root.eq(root), step.pair.eq(low[-2:])]
            n_rem = Signal(unsigned(i + 2), name=f"s{i}_rem")
            n_root = Signal(unsigned(i + 1), name=f"s{i}_root")
            m.d.sync += [n_rem.eq(step.rem_out), n_root.eq(step.root_out)]
            if i + 1 < n:
                # Only the pairs not yet brought down travel on.
                n_low = Signal(unsigned(2 * (n - i - 1)), name=f"s{i}_low")
                m.d.sync += n_low.eq(low[:-2])
                low = n_low
            rem, root = n_rem, n_root
        m.d.comb += self.r.eq(root)
        return m

from amaranth.hdl import Cat, Const, Module, Mux, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out


__all__ = ["SquareRoot"]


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
        if not isinstance(x_bits, int) or x_bits < 2:
            raise ValueError(f"square-root width must be an integer of at least 2, "
                             f"not {x_bits!r}")
        self._x_bits = x_bits
        super().__init__({
            "x": In(unsigned(x_bits)),
            "r": Out(unsigned(self.root_bits)),
        })

    @property
    def root_bits(self):
        return (self._x_bits + 1) // 2

    @property
    def latency(self):
        return self.root_bits

    def elaborate(self, platform):
        m = Module()
        n = self.root_bits
        # An even number of radicand bits, most significant pair first.
        x = Cat(self.x, Const(0, 2 * n - self._x_bits))
        low = x
        rem = Const(0, 1)
        root = Const(0, 1)
        for i in range(n):
            pair = low[-2:]
            trial = Signal(unsigned(i + 3), name=f"s{i}_trial")
            fits = Signal(name=f"s{i}_fits")
            m.d.comb += [
                trial.eq(Cat(pair, rem)),
                fits.eq(trial >= Cat(Const(1, 2), root)),
            ]
            n_rem = Signal(unsigned(i + 2), name=f"s{i}_rem")
            n_root = Signal(unsigned(i + 1), name=f"s{i}_root")
            m.d.sync += [
                n_rem.eq(Mux(fits, trial - Cat(Const(1, 2), root), trial)),
                n_root.eq(Cat(fits, root)),
            ]
            if i + 1 < n:
                # Only the pairs not yet brought down travel on.
                n_low = Signal(unsigned(2 * (n - i - 1)), name=f"s{i}_low")
                m.d.sync += n_low.eq(low[:-2])
                low = n_low
            rem, root = n_rem, n_root
        m.d.comb += self.r.eq(root)
        return m

from amaranth.hdl import Cat, Module, Mux, Signal, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .surface import ANSWER


__all__ = ["NearestHit"]


class NearestHit(wiring.Component):
    """Eq. 3: the nearest of the surfaces the ray meets, and its index.

    The units' answers are registered first, beside the comparators: the units lie apart on
    an FPGA, and the route from them would otherwise share a cycle with the comparison (on
    ECP5-85k it was the critical path, 6.1-6.7 ns of routing). Then a chain of K - 1
    comparators in one stage over the keys (overflow, q): an overflowing quotient, lambda
    beyond its range, counts as larger than every quotient. A strictly smaller key replaces the
    best so far, so the lowest index wins a tie, as ``golden.fixed.nearest``. Beside each
    comparator, whether that unit's answer is a hit's: no overflow, certain and no nearer than
    ``q_min`` (lambda_min, ``golden.bound``). Latency 2.

    Parameters
    ----------
    surfaces : int
        K, at least 1.
    q_bits : int
        Width of lambda.

    Members
    -------
    q : In(ArrayLayout(q_bits, K))
    meets, overflow, certain : In(K)
        Per unit, as ``hdl.divider.Divider`` and ``hdl.sphere.SphereUnit`` give them: q is 0
        on overflow, so that all overflows tie, as in the golden model.
    best_q : Out(q_bits)
    best_meets : Out(1)
        Some surface is met.
    q_min : In(q_bits)
        The smallest lambda of a hit (a frame register), registered beside the answers.
    best_ok : Out(1)
        The nearest neither overflows nor is uncertain, and its q is at least q_min.
    index : Out(index_bits)
    """

    latency = 2

    def __init__(self, surfaces, q_bits):
        if not isinstance(surfaces, int) or surfaces < 1:
            raise ValueError(f"the number of surfaces must be a positive integer, "
                             f"not {surfaces!r}")
        self._surfaces = surfaces
        super().__init__({
            "q": In(data.ArrayLayout(q_bits, surfaces)),
            "meets": In(surfaces),
            "overflow": In(surfaces),
            "certain": In(surfaces),
            "q_min": In(q_bits),
            "best_q": Out(q_bits),
            "best_meets": Out(1),
            "best_ok": Out(1),
            "index": Out(self.index_bits(surfaces)),
        })

    @staticmethod
    def index_bits(surfaces):
        return max(1, (surfaces - 1).bit_length())

    def elaborate(self, platform):
        m = Module()
        near = {}
        for name in ANSWER:
            near[name] = Signal.like(getattr(self, name), name=f"near_{name}", reset_less=True)
            m.d.sync += near[name].eq(getattr(self, name))
        q, meets, overflow, certain = near["q"], near["meets"], near["overflow"], near["certain"]
        q_min = Signal.like(self.q_min, name="near_q_min", reset_less=True)
        m.d.sync += q_min.eq(self.q_min)
        keys = [Cat(q[k], overflow[k]) for k in range(self._surfaces)]
        oks = [~overflow[k] & certain[k] & (q[k] >= q_min) for k in range(self._surfaces)]
        key, met, ok = keys[0], meets[0], oks[0]
        index = 0
        for k in range(1, self._surfaces):
            take = Signal(name=f"take{k}")
            n_key = Signal(len(key), name=f"key{k}")
            n_met = Signal(name=f"met{k}")
            n_ok = Signal(name=f"ok{k}")
            n_index = Signal(unsigned(self.index.shape().width), name=f"index{k}")
            m.d.comb += [
                take.eq(meets[k] & (~met | (keys[k] < key))),
                n_key.eq(Mux(take, keys[k], key)),
                n_met.eq(met | meets[k]),
                n_ok.eq(Mux(take, oks[k], ok)),
                n_index.eq(Mux(take, k, index)),
            ]
            key, met, ok, index = n_key, n_met, n_ok, n_index
        m.d.sync += [
            self.best_q.eq(key[:len(self.best_q)]),
            self.best_meets.eq(met),
            self.best_ok.eq(ok),
            self.index.eq(index),
        ]
        return m

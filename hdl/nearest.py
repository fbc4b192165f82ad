from amaranth.hdl import Module, Mux, Signal, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out


__all__ = ["NearestHit"]


class NearestHit(wiring.Component):
    """Eq. 3: the smallest lambda among the surfaces that are hit, and its index.

    A chain of K - 1 comparators in one stage; a strictly smaller lambda replaces the best so
    far, so the lowest index wins a tie, as ``golden.fixed.nearest``. Latency 1.

    Parameters
    ----------
    surfaces : int
        K, at least 1.
    q_bits : int
        Width of lambda.

    Members
    -------
    q : In(ArrayLayout(q_bits, K))
    hits : In(K)
    best_q : Out(q_bits)
    best_hit : Out(1)
    index : Out(index_bits)
    """

    latency = 1

    def __init__(self, surfaces, q_bits):
        if not isinstance(surfaces, int) or surfaces < 1:
            raise ValueError(f"the number of surfaces must be a positive integer, "
                             f"not {surfaces!r}")
        self._surfaces = surfaces
        super().__init__({
            "q": In(data.ArrayLayout(q_bits, surfaces)),
            "hits": In(surfaces),
            "best_q": Out(q_bits),
            "best_hit": Out(1),
            "index": Out(self.index_bits(surfaces)),
        })

    @staticmethod
    def index_bits(surfaces):
        return max(1, (surfaces - 1).bit_length())

    def elaborate(self, platform):
        m = Module()
        q, hit = self.q[0], self.hits[0]
        index = 0
        for k in range(1, self._surfaces):
            take = Signal(name=f"take{k}")
            n_q = Signal.like(self.best_q, name=f"q{k}")
            n_hit = Signal(name=f"hit{k}")
            n_index = Signal(unsigned(self.index.shape().width), name=f"index{k}")
            m.d.comb += [
                take.eq(self.hits[k] & (~hit | (self.q[k] < q))),
                n_q.eq(Mux(take, self.q[k], q)),
                n_hit.eq(hit | self.hits[k]),
                n_index.eq(Mux(take, k, index)),
            ]
            q, hit, index = n_q, n_hit, n_index
        m.d.sync += [
            self.best_q.eq(q),
            self.best_hit.eq(hit),
            self.index.eq(index),
        ]
        return m

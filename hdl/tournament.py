from amaranth.hdl import Module, Mux, Shape, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out


__all__ = ["Tournament"]


class Tournament(wiring.Component):
    """The best of ``count`` candidates, by a tree of pairwise matches: the smallest or the
    largest ``key`` among the valid ones, the lowest index on a tie.

    Candidates 0 and 1, 2 and 3, … meet, then the winners of the pairs, and so on; a candidate
    without a partner at its level goes through unopposed. In a match, the right candidate
    (the higher index) wins only if it is valid and the left one is not, or both are valid
    and the right key is strictly better, so that ties go to the lower index; the winner is
    valid if either is. Where no candidate is valid, ``best`` is candidate 0, invalid.

    Each level takes two cycles, the comparison and then the choice, so that no carry chain
    shares a cycle with a multiplexer's fan-out (the two together were the critical path on
    ECP5-85k): the comparison registers its outcome beside both candidates, and the choice
    registers the winner, except at the last level, whose choice is left to the caller to
    register together with what it makes of it. ``latency`` is 2·ceil(log2 count) - 1 (at
    least 1), with ``best`` combinational from the last registers; one result per clock. The
    registers have no reset.

    Parameters
    ----------
    layout : StructLayout
        A candidate: a ``key`` and a one-bit ``valid``, and any other fields, which travel with
        them.
    count : int
        The number of candidates, at least 1.
    pick : str
        ``"min"`` for the smallest key, ``"max"`` for the largest.

    Members
    -------
    candidates : In(ArrayLayout(layout, count))
    best : Out(layout)

    Raises
    ------
    ValueError
        If a parameter is out of its range.
    """

    def __init__(self, *, layout, count, pick):
        self._latency = self.latency_for(layout=layout, count=count, pick=pick)
        self._layout = layout
        self._pick = pick
        super().__init__({
            "candidates": In(data.ArrayLayout(layout, count)),
            "best": Out(layout),
        })

    @staticmethod
    def _levels(count):
        return max(1, (count - 1).bit_length())

    @staticmethod
    def latency_for(*, layout, count, pick):
        """The latency of a ``Tournament`` of these parameters.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if not isinstance(layout, data.StructLayout) or \
                not {"key", "valid"} <= set(layout.members) or \
                Shape.cast(layout.members["valid"]).width != 1:
            raise ValueError(f"a tournament's candidate must be a StructLayout with a key and "
                             f"a one-bit valid, not {layout!r}")
        if not isinstance(count, int) or isinstance(count, bool) or count < 1:
            raise ValueError(f"a tournament needs a positive integer of candidates, "
                             f"not {count!r}")
        if pick not in ("min", "max"):
            raise ValueError(f"a tournament picks 'min' or 'max', not {pick!r}")
        return 2 * Tournament._levels(count) - 1

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()

        def register(value, name):
            reg = Signal(self._layout, name=name, reset_less=True)
            m.d.sync += reg.eq(value)
            return reg

        def better(right, left):
            return right < left if self._pick == "min" else right > left

        cands = list(self.candidates)
        levels = self._levels(len(cands))
        for level in range(levels):
            last = level == levels - 1
            winners = []
            for j in range(0, len(cands), 2):
                left, *right = cands[j:j + 2]
                name = f"l{level}_{j // 2}"
                if not right:
                    won = register(left, f"{name}_a")
                else:
                    right, = right
                    take = Signal(name=f"{name}_take", reset_less=True)
                    m.d.sync += take.eq(right.valid & (~left.valid | better(right.key,
                                                                            left.key)))
                    left, right = register(left, f"{name}_left"), register(right, f"{name}_right")
                    won = Signal(self._layout, name=f"{name}_won")
                    m.d.comb += [won.eq(Mux(take, right, left)),
                                 won.valid.eq(left.valid | right.valid)]
                winners.append(won if last else register(won, name))
            cands = winners
        best, = cands
        m.d.comb += self.best.eq(best)
        return m

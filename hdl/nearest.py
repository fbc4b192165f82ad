from amaranth.hdl import Cat, Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .surface import ANSWER
from .tournament import Tournament


__all__ = ["NearestHit"]


class NearestHit(wiring.Component):
    """Eq. 3: the nearest of the surfaces the ray meets, and the pixel's answer from it.

    The units' answers are registered first, beside the comparators: the units lie apart on
    an FPGA, and the route from them would otherwise share a cycle with the comparison (on
    ECP5-85k it was the critical path, 6.1-6.7 ns of routing). Then a tournament
    (``hdl.tournament.Tournament``, two cycles a level) for the smallest key (overflow, q) of
    the units that meet: an overflowing quotient, lambda beyond its range, counts as larger
    than every quotient, and the lowest index wins a tie, as ``golden.nearest.nearest``. Beside
    the first comparisons, whether each unit's answer is a hit's: no overflow, certain and no
    nearer than ``q_min`` (lambda_min, ``golden.bound``). The register after the last choice
    holds the pixel's fields as the processor outputs them, so that they can travel to the
    output with no logic in front of the route.
    The object units (indices K to K + O - 1) stand first in the tournament, so that an object
    wins a tie with a surface (a runway on the ground), as ``golden.nearest.nearest``'s order.
    Latency 1 + 2·ceil(log2 (K + O)), at least 3.

    Parameters
    ----------
    surfaces : int
        K, at least 1.
    q_bits : int
        Width of lambda.
    objects : int
        O, the object units after the surface units (default 0).
    face_bits : int
        Width of an object's face (default 1).

    Members
    -------
    q : In(ArrayLayout(q_bits, K + O))
    meets, overflow, certain : In(K + O)
        Per unit, as ``hdl.divider.Divider`` and ``hdl.sphere.SphereUnit`` give them: q is 0
        on overflow, so that all overflows tie, as in the golden model.
    face : In(ArrayLayout(face_bits, K + O))
        Per unit its face: 0 for a surface.
    q_min : In(q_bits)
        The smallest lambda of a hit (a frame register), registered beside the answers.
    hit : Out(1)
        Some surface is met, and the nearest neither overflows nor is uncertain, and its q is
        at least q_min.
    oor : Out(1)
        Some surface is met, but the nearest gives no hit: out of range.
    best_q : Out(q_bits)
        The nearest's q on a hit, else 0.
    index : Out(index_bits(K))
        The nearest's index where it is a surface, else 0.
    object : Out(object_bits(O))
        j + 1 where the nearest is object j, else 0.
    best_face : Out(face_bits)
        The nearest's face where some surface is met, else 0.
    """

    def __init__(self, *, surfaces, q_bits, objects=0, face_bits=1):
        self._latency = self.latency_for(surfaces=surfaces, q_bits=q_bits, objects=objects,
                                         face_bits=face_bits)
        self._surfaces = surfaces
        self._objects = objects
        self._candidate = self._candidate_for(surfaces, q_bits, objects, face_bits)
        units = surfaces + objects
        super().__init__({
            "q": In(data.ArrayLayout(q_bits, units)),
            "meets": In(units),
            "overflow": In(units),
            "certain": In(units),
            "face": In(data.ArrayLayout(face_bits, units)),
            "q_min": In(q_bits),
            "hit": Out(1),
            "oor": Out(1),
            "best_q": Out(q_bits),
            "index": Out(self.index_bits(surfaces)),
            "object": Out(self.object_bits(objects)),
            "best_face": Out(face_bits),
        })

    @staticmethod
    def index_bits(surfaces):
        return max(1, (surfaces - 1).bit_length())

    @staticmethod
    def object_bits(objects):
        return max(1, objects.bit_length())

    @staticmethod
    def _candidate_for(surfaces, q_bits, objects, face_bits):
        """A unit's entry in the tournament: its key, whether it meets (``valid``), whether
        its answer is a hit's, and what the answer names."""
        return data.StructLayout({"key": q_bits + 1, "valid": 1, "ok": 1,
                                  "index": NearestHit.index_bits(surfaces),
                                  "object": NearestHit.object_bits(objects),
                                  "face": face_bits})

    @staticmethod
    def latency_for(*, surfaces, q_bits, objects=0, face_bits=1):
        """The latency of a ``NearestHit`` of these parameters: the answers' registers, the
        tournament's, and the output's registers.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if not isinstance(surfaces, int) or surfaces < 1:
            raise ValueError(f"the number of surfaces must be a positive integer, "
                             f"not {surfaces!r}")
        if not isinstance(objects, int) or objects < 0:
            raise ValueError(f"the number of objects must be a non-negative integer, "
                             f"not {objects!r}")
        layout = NearestHit._candidate_for(surfaces, q_bits, objects, face_bits)
        return 1 + Tournament.latency_for(layout=layout, count=surfaces + objects,
                                          pick="min") + 1

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        near = {}
        for name in ANSWER + ("face",):
            near[name] = Signal.like(getattr(self, name), name=f"near_{name}", reset_less=True)
            m.d.sync += near[name].eq(getattr(self, name))
        q_min = Signal.like(self.q_min, name="near_q_min", reset_less=True)
        m.d.sync += q_min.eq(self.q_min)

        # The leaves, the objects first: each unit's key and whether its answer is a hit's,
        # decided in the first level's comparison cycle.
        q, meets, overflow, certain = near["q"], near["meets"], near["overflow"], near["certain"]
        units = self._surfaces + self._objects
        m.submodules.tournament = tournament = Tournament(layout=self._candidate, count=units,
                                                          pick="min")
        order = [*range(self._surfaces, units), *range(self._surfaces)]
        for leaf, k in zip(tournament.candidates, order):
            m.d.comb += [leaf.key.eq(Cat(q[k], overflow[k])), leaf.valid.eq(meets[k]),
                         leaf.ok.eq(~overflow[k] & certain[k] & (q[k] >= q_min)),
                         leaf.index.eq(k if k < self._surfaces else 0),
                         leaf.object.eq(k - self._surfaces + 1 if k >= self._surfaces else 0),
                         leaf.face.eq(near["face"][k])]
        best = tournament.best
        hit = best.valid & best.ok
        m.d.sync += [
            self.hit.eq(hit),
            self.oor.eq(best.valid & ~best.ok),
            self.best_q.eq(Mux(hit, best.key[:len(self.best_q)], 0)),
            self.index.eq(Mux(best.valid, best.index, 0)),
            self.object.eq(Mux(best.valid, best.object, 0)),
            self.best_face.eq(Mux(best.valid, best.face, 0)),
        ]
        return m

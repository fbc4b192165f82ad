from amaranth.hdl import Module, Mux, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .dot import DotProduct
from .shapes import shape_of


__all__ = ["Intersect"]


class Intersect(wiring.Component):
    """Eq. 20: P = r_h + lambda·V_g, three multiply-adds, zero where there is no hit.

    Each coordinate is a one-term ``DotProduct`` whose bias is r_h·2**p_shift: the shift that
    truncates the product (``golden.fixed.intersect``) then leaves r_h whole, since the bias has
    no fractional bits to round. Where there is no hit, lambda is 0 already
    (``NearestHit.best_q``) and r_h is replaced by 0 before the multipliers, so that P leaves the
    last register with no logic behind it. Latency: the dot product's.

    Members
    -------
    lam : In(Formats.lam)
        0 where there is no hit.
    hit : In(1)
    vg : In(ArrayLayout(Formats.vg, 3))
    eye : In(ArrayLayout(Formats.pos, 3))
        r_h, from the frame registers.
    p : Out(ArrayLayout(Formats.point, 3))
    """

    def __init__(self, formats):
        self._latency = self.latency_for(formats)
        self._formats = formats
        super().__init__({
            "lam": In(shape_of(formats.lam)),
            "hit": In(1),
            "vg": In(data.ArrayLayout(shape_of(formats.vg), 3)),
            "eye": In(data.ArrayLayout(shape_of(formats.pos), 3)),
            "p": Out(data.ArrayLayout(shape_of(formats.point), 3)),
        })

    @staticmethod
    def _dot_parameters(formats):
        """The arguments of each coordinate's ``DotProduct``."""
        return dict(terms=1, a_shape=shape_of(formats.lam), b_shape=shape_of(formats.vg),
                    y_shape=shape_of(formats.point), shift=formats.p_shift,
                    bias_shape=signed(formats.pos.width + formats.p_shift))

    @staticmethod
    def latency_for(formats):
        """The latency of an ``Intersect`` of ``formats``."""
        return DotProduct.latency_for(**Intersect._dot_parameters(formats))

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        for i in range(3):
            m.submodules[f"p{i}"] = dot = DotProduct(**self._dot_parameters(self._formats))
            m.d.comb += [
                dot.a[0].eq(self.lam),
                dot.b[0].eq(self.vg[i]),
                dot.bias.eq(Mux(self.hit, self.eye[i], 0).shift_left(self._formats.p_shift)),
                self.p[i].eq(dot.y),
            ]
        return m

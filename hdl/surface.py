from amaranth.hdl import Module
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .divider import Divider
from .dot import DotProduct3
from .shapes import shape_of


__all__ = ["SurfaceUnit"]


class SurfaceUnit(wiring.Component):
    """One plane: G = n·V_g (a dot product), then lambda = F/G from the pipelined divider.

    F = d - n·r_h is a frame register, computed and quantized by the host once per frame; it
    is sampled as the pixel's G enters the divider. Latency: the dot product's plus the
    divider's.

    Members
    -------
    normal : In(ArrayLayout(Formats.coef, 3))
    f : In(Formats.offset)
    vg : In(ArrayLayout(Formats.vg, 3))
    q : Out(Formats.lam)
    hit : Out(1)
    """

    def __init__(self, formats):
        self._dot = DotProduct3(shape_of(formats.coef), shape_of(formats.vg),
                                shape_of(formats.g), formats.g_shift)
        self._div = Divider.for_formats(formats)
        super().__init__({
            "normal": In(data.ArrayLayout(shape_of(formats.coef), 3)),
            "f": In(shape_of(formats.offset)),
            "vg": In(data.ArrayLayout(shape_of(formats.vg), 3)),
            "q": Out(shape_of(formats.lam)),
            "hit": Out(1),
        })

    @property
    def latency(self):
        return self._dot.latency + self._div.latency

    def elaborate(self, platform):
        m = Module()
        m.submodules.dot = dot = self._dot
        m.submodules.div = div = self._div
        m.d.comb += [
            dot.a.eq(self.normal),
            dot.b.eq(self.vg),
            div.g.eq(dot.y),
            div.f.eq(self.f),
            self.q.eq(div.q),
            self.hit.eq(div.hit),
        ]
        return m

from amaranth.hdl import Module, Mux, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .delay import Delay
from . import multiply
from .multiply import registered_partial_products
from .shapes import shape_of


__all__ = ["Intersect"]


class Intersect(wiring.Component):
    """Eq. 20: P = r_h + lambda·V_g, three multiply-adds, zero where there is no hit.

    Latency 4: the operands and then the partial products of lambda·V_g registered
    (``hdl.multiply``), then the exact products, then truncated (>> p_shift), added to r_h and
    registered, as ``golden.fixed.intersect``.

    Members
    -------
    lam : In(Formats.lam)
    hit : In(1)
    vg : In(ArrayLayout(Formats.vg, 3))
    eye : In(ArrayLayout(Formats.pos, 3))
        r_h, from the frame registers.
    p : Out(ArrayLayout(Formats.point, 3))
    """

    latency = multiply.LATENCY + 2

    def __init__(self, formats):
        self._formats = formats
        super().__init__({
            "lam": In(shape_of(formats.lam)),
            "hit": In(1),
            "vg": In(data.ArrayLayout(shape_of(formats.vg), 3)),
            "eye": In(data.ArrayLayout(shape_of(formats.pos), 3)),
            "p": Out(data.ArrayLayout(shape_of(formats.point), 3)),
        })

    def elaborate(self, platform):
        m = Module()
        fm = self._formats
        m.submodules.hit_delay = hit = Delay(1, multiply.LATENCY + 1)
        m.d.comb += hit.i.eq(self.hit)
        for i in range(3):
            # lambda is unsigned: one more bit makes it a signed operand.
            product = Signal(signed(fm.lam.width + 1 + fm.vg.width), name=f"prod{i}")
            m.d.sync += product.eq(registered_partial_products(m, self.lam, self.vg[i], f"p{i}",
                                                               len(product), platform))
            m.d.sync += self.p[i].eq(Mux(hit.o, self.eye[i] + product.shift_right(fm.p_shift), 0))
        return m

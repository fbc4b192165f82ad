from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .dot import DotProduct3
from .shapes import shape_of


__all__ = ["ViewVector", "Rotation"]


class ViewVector(wiring.Component):
    """V_v = (U_3, V_0 - row·pitch, W_0 + col·pitch) for the pixel at the raster's counters.

    The products are never formed: V_v's second and third components are accumulators, reset to
    V_0 and W_0 on the first line and column and stepped by the pitch, so they are exact sums.
    Latency 1.

    Members
    -------
    first_col, first_row : In(1)
        From the raster, for the pixel entering.
    u3, v0, w0, pitch : In(Formats.view)
        Frame registers.
    vv : Out(ArrayLayout(Formats.view, 3))
    """

    latency = 1

    def __init__(self, formats):
        view = shape_of(formats.view)
        super().__init__({
            "first_col": In(1),
            "first_row": In(1),
            "u3": In(view), "v0": In(view), "w0": In(view), "pitch": In(view),
            "vv": Out(data.ArrayLayout(view, 3)),
        })

    def elaborate(self, platform):
        m = Module()
        # vv holds the previous pixel's vector: one column left, or the last column of the
        # previous line, whose V component is still that line's.
        m.d.sync += [
            self.vv[0].eq(self.u3),
            self.vv[1].eq(Mux(self.first_col,
                              Mux(self.first_row, self.v0, self.vv[1] - self.pitch),
                              self.vv[1])),
            self.vv[2].eq(Mux(self.first_col, self.w0, self.vv[2] + self.pitch)),
        ]
        return m


class Rotation(wiring.Component):
    """V_g = A·V_v (eqs. 19, 21): three 3-term dot products, one per row of A, the canonical
    form with nine multipliers. Latency 2, each component truncated as ``golden.fixed.rotate``.

    Members
    -------
    a : In(ArrayLayout(Formats.coef, 9))
        A, row-major, from the frame registers.
    vv : In(ArrayLayout(Formats.view, 3))
    vg : Out(ArrayLayout(Formats.vg, 3))
    """

    latency = DotProduct3.latency

    def __init__(self, formats):
        self._formats = formats
        super().__init__({
            "a": In(data.ArrayLayout(shape_of(formats.coef), 9)),
            "vv": In(data.ArrayLayout(shape_of(formats.view), 3)),
            "vg": Out(data.ArrayLayout(shape_of(formats.vg), 3)),
        })

    def elaborate(self, platform):
        m = Module()
        fm = self._formats
        for i in range(3):
            dot = DotProduct3(shape_of(fm.coef), shape_of(fm.view), shape_of(fm.vg),
                              fm.vg_shift)
            m.submodules[f"row{i}"] = dot
            m.d.comb += [
                dot.b.eq(self.vv),
                self.vg[i].eq(dot.y),
            ]
            for j in range(3):
                m.d.comb += dot.a[j].eq(self.a[3 * i + j])
        return m

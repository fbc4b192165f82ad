from contextlib import contextmanager

from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .dot import DotProduct
from .shapes import shape_of


__all__ = ["ROTATIONS", "ViewVector", "ViewUnit"]


#: The forms of V_g = A·V_v, all bit-identical (see ``ViewUnit``).
ROTATIONS = ("canonical", "first_column", "incremental")


class ViewVector(wiring.Component):
    """V_v = (U_3, V_0 - row·pitch, W_0 + col·pitch) for the pixel at the raster's counters.

    The products are never formed: V_v's second and third components are accumulators, reset to
    V_0 and W_0 on the first line and column and stepped by the pitch, so they are exact sums.
    Latency 1.

    Parameters
    ----------
    formats : golden.formats.Formats
    stepped : bool
        For a raster of several clocks per pixel: the accumulators take a pixel only where
        ``step`` is high, its first clock (default False, every clock).

    Members
    -------
    first_col, first_row : In(1)
        From the raster, for the pixel entering.
    step : In(1), ``stepped`` only
    u3, v0, w0, pitch : In(Formats.view)
        Frame registers.
    vv : Out(ArrayLayout(Formats.view, 3))
    """

    def __init__(self, formats, stepped=False):
        self._latency = self.latency_for(formats)
        view = shape_of(formats.view)
        super().__init__({
            "first_col": In(1),
            "first_row": In(1),
            **({"step": In(1)} if stepped else {}),
            "u3": In(view), "v0": In(view), "w0": In(view), "pitch": In(view),
            "vv": Out(data.ArrayLayout(view, 3)),
        })

    @staticmethod
    def latency_for(formats):
        """The latency of a ``ViewVector`` of ``formats``: the accumulators' register."""
        return 1

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        # vv holds the previous pixel's vector: one column left, or the last column of the
        # previous line, whose V component is still that line's.
        with _stepping(m, self):
            m.d.sync += [
                self.vv[0].eq(self.u3),
                self.vv[1].eq(Mux(self.first_col,
                                  Mux(self.first_row, self.v0, self.vv[1] - self.pitch),
                                  self.vv[1])),
                self.vv[2].eq(Mux(self.first_col, self.w0, self.vv[2] + self.pitch)),
            ]
        return m


@contextmanager
def _stepping(m, unit):
    """The block of ``unit``'s accumulators: under its ``step``, where it has one."""
    if "step" in unit.signature.members:
        with m.If(unit.step):
            yield
    else:
        yield


class ViewUnit(wiring.Component):
    """V_g = A·V_v (eqs. 19, 21) for the pixel at the raster's counters, in one of three
    bit-identical forms. Every form truncates the same exact sum S_i = sum_j A_ij·V_j, which
    is what makes them identical:

    - ``canonical``: the view-vector accumulators, then three 3-term dot products (nine
      multipliers). Latency: the accumulators' cycle and the dot products' (``DotProduct``).
    - ``first_column``: V_v's first component U_3 is constant through a frame, so the host
      loads A_i0·U_3 and each row of A needs two products (six multipliers). Latency as the
      canonical form's.
    - ``incremental``: S_i itself is stepped, by -A_i1·pitch per line and A_i2·pitch per pixel,
      constants the host loads (no multiplier). Latency 1.

    Parameters
    ----------
    register_map : hdl.regs.RegisterMap
        Gives the formats, the form (``register_map.rotation``) and the registers it reads.
    stepped : bool
        ``ViewVector``'s: with a ``step`` port, for a raster of several clocks per pixel.

    Members
    -------
    first_col, first_row : In(1)
    step : In(1), ``stepped`` only
    regs : In(register_map.layout)
        The active frame registers.
    vg : Out(ArrayLayout(Formats.vg, 3))
    """

    def __init__(self, register_map, stepped=False):
        self._latency = self.latency_for(register_map)
        self._map = register_map
        self._formats = fm = register_map.formats
        self._stepped = stepped
        super().__init__({
            "first_col": In(1),
            "first_row": In(1),
            **({"step": In(1)} if stepped else {}),
            "regs": In(register_map.layout),
            "vg": Out(data.ArrayLayout(shape_of(fm.vg), 3)),
        })

    @staticmethod
    def _dot_parameters(register_map):
        """The arguments of each row's ``DotProduct``, in the forms with multipliers."""
        fm = register_map.formats
        terms = 3 if register_map.rotation == "canonical" else 2
        bias = None if terms == 3 else register_map.exact_sum_shape(terms=1)
        return dict(terms=terms, a_shape=shape_of(fm.coef), b_shape=shape_of(fm.view),
                    y_shape=shape_of(fm.vg), shift=fm.vg_shift, bias_shape=bias)

    @staticmethod
    def latency_for(register_map):
        """The latency of a ``ViewUnit`` of ``register_map``."""
        if register_map.rotation == "incremental":
            return 1
        return ViewVector.latency_for(register_map.formats) + \
            DotProduct.latency_for(**ViewUnit._dot_parameters(register_map))

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        regs, rm = self.regs, self._map
        if self._map.rotation == "incremental":
            self._elaborate_incremental(m)
            return m
        m.submodules.view = view = ViewVector(self._formats, self._stepped)
        if self._stepped:
            m.d.comb += view.step.eq(self.step)
        m.d.comb += [
            view.first_col.eq(self.first_col), view.first_row.eq(self.first_row),
            view.v0.eq(regs.v0), view.w0.eq(regs.w0), view.pitch.eq(regs.pitch),
        ]
        canonical = self._map.rotation == "canonical"
        if canonical:
            m.d.comb += view.u3.eq(regs.u3)
        for i in range(3):
            m.submodules[f"row{i}"] = dot = DotProduct(**self._dot_parameters(self._map))
            columns = range(3) if canonical else range(1, 3)
            for t, j in enumerate(columns):
                m.d.comb += [dot.a[t].eq(regs[rm.a(3 * i + j)]), dot.b[t].eq(view.vv[j])]
            if not canonical:
                m.d.comb += dot.bias.eq(regs[rm.col0(i)])
            m.d.comb += self.vg[i].eq(dot.y)
        return m

    def _elaborate_incremental(self, m):
        regs, rm = self.regs, self._map
        shift = self._formats.vg_shift
        for i in range(3):
            line = Signal(self._map.exact_sum_shape(), name=f"line{i}")
            total = Signal(self._map.exact_sum_shape(), name=f"sum{i}")
            # Outside the active area the sums run past the screen and may wrap; both are
            # reloaded at the next line and frame, so active pixels are always exact.
            with _stepping(m, self):
                with m.If(self.first_col):
                    with m.If(self.first_row):
                        m.d.sync += [line.eq(regs[rm.base(i)]), total.eq(regs[rm.base(i)])]
                    with m.Else():
                        m.d.sync += [line.eq(line - regs[rm.drow(i)]),
                                     total.eq(line - regs[rm.drow(i)])]
                with m.Else():
                    m.d.sync += total.eq(total + regs[rm.dcol(i)])
            m.d.comb += self.vg[i].eq(total.shift_right(shift))

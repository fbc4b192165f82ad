from amaranth.hdl import Module
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .divider import Divider
from .delay import Delay
from .dot import DotProduct
from .shapes import shape_of


__all__ = ["ANSWER", "answer_members", "NormalDot", "SurfaceUnit"]


#: The fields of a surface unit's answer, as ``hdl.divider.Divider`` gives them, and whether the
#: hit is certain (a plane's always is; a sphere's not near its horizon).
ANSWER = ("q", "meets", "overflow", "certain")


def answer_members(formats):
    """The output ports of every surface unit, plane or sphere: its answer."""
    return {"q": Out(shape_of(formats.lam)), "meets": Out(1), "overflow": Out(1),
            "certain": Out(1)}


class NormalDot(wiring.Component):
    """G = n·V_g for one plane, truncated to ``Formats.g``.

    A ``"plane"`` forms it with a dot product; a ``"horizontal"`` one draws only
    n = (0, 1, 0) and takes G = V_y (eq. 13), the same bits as the dot product with that
    normal gives, through registers instead of multipliers, so that both kinds have the same
    latency.

    Members
    -------
    normal : In(ArrayLayout(Formats.coef, 3)), ``"plane"`` only
    vg : In(ArrayLayout(Formats.vg, 3))
    g : Out(Formats.g)
    """

    def __init__(self, formats, kind="plane"):
        self._latency = self.latency_for(formats, kind)
        self._formats = formats
        self._kind = kind
        ports = {"normal": In(data.ArrayLayout(shape_of(formats.coef), 3))} \
            if kind == "plane" else {}
        super().__init__({
            **ports,
            "vg": In(data.ArrayLayout(shape_of(formats.vg), 3)),
            "g": Out(shape_of(formats.g)),
        })

    @staticmethod
    def _dot_parameters(formats):
        """The arguments of a plane's ``DotProduct``."""
        return dict(terms=3, a_shape=shape_of(formats.coef), b_shape=shape_of(formats.vg),
                    y_shape=shape_of(formats.g), shift=formats.g_shift)

    @staticmethod
    def latency_for(formats, kind="plane"):
        """The latency of a ``NormalDot`` of these parameters: the dot product's, for either
        kind.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if kind not in ("plane", "horizontal"):
            raise ValueError(f"a plane's G is 'plane' or 'horizontal', not {kind!r}")
        return DotProduct.latency_for(**NormalDot._dot_parameters(formats))

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        if self._kind == "plane":
            m.submodules.dot = dot = DotProduct(**self._dot_parameters(self._formats))
            m.d.comb += [dot.a.eq(self.normal), dot.b.eq(self.vg), self.g.eq(dot.y)]
        else:
            # (V_y·2**coef_frac) >> g_shift, without the product, delayed as a plane's.
            fm = self._formats
            up = fm.g_frac - fm.vg_frac
            g = self.vg[1].shift_left(up) if up >= 0 else self.vg[1].shift_right(-up)
            m.submodules.g_delay = g_delay = Delay(shape_of(fm.g), self.latency)
            m.d.comb += [g_delay.i.eq(g), self.g.eq(g_delay.o)]
        return m


class SurfaceUnit(wiring.Component):
    """One plane: G = n·V_g (``NormalDot``), then lambda = F/G from the pipelined divider.

    F = d - n·r_h is a frame register, computed and quantized by the host once per frame; it
    is sampled as the pixel's G enters the divider.

    Parameters
    ----------
    formats : golden.formats.Formats
    kind : str
        ``"plane"`` or ``"horizontal"`` (``NormalDot``).

    Members
    -------
    normal : In(ArrayLayout(Formats.coef, 3)), ``"plane"`` units only
    f : In(Formats.offset)
    vg : In(ArrayLayout(Formats.vg, 3))
    q : Out(Formats.lam)
    meets, overflow, certain : Out(1)
        As ``hdl.divider.Divider``; a plane's hit is always certain.
    """

    def __init__(self, formats, kind="plane"):
        self._latency = self.latency_for(formats, kind)
        self._formats = formats
        self._kind = kind
        ports = {"normal": In(data.ArrayLayout(shape_of(formats.coef), 3))} \
            if kind == "plane" else {}
        super().__init__({
            **ports,
            "f": In(shape_of(formats.offset)),
            "vg": In(data.ArrayLayout(shape_of(formats.vg), 3)),
            **answer_members(formats),
        })

    @staticmethod
    def latency_for(formats, kind="plane"):
        """The latency of a ``SurfaceUnit`` of these parameters: G's and the divider's.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if kind not in ("plane", "horizontal"):
            raise ValueError(f"a surface unit is 'plane' or 'horizontal', not {kind!r}")
        return NormalDot.latency_for(formats, kind) + \
            Divider.latency_for(**Divider.parameters_for(formats))

    @staticmethod
    def register_stages(formats, kind="plane"):
        """{port: the cycle after ``vg`` at which the unit samples it}, for each of its frame
        registers' ports: a processor of several clocks per pixel feeds a unit one face a
        clock, and each port must see the face whose pixel is at its stage."""
        return {"normal": 0, "f": NormalDot.latency_for(formats, kind)}

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        m.submodules.g = g = NormalDot(self._formats, self._kind)
        m.submodules.div = div = Divider.for_formats(self._formats)
        if "normal" in self.signature.members:
            m.d.comb += g.normal.eq(self.normal)
        m.d.comb += [
            g.vg.eq(self.vg),
            div.g.eq(g.g),
            div.f.eq(self.f),
            self.q.eq(div.q),
            self.meets.eq(div.meets),
            self.overflow.eq(div.overflow),
            self.certain.eq(1),
        ]
        return m

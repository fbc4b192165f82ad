from amaranth.hdl import Module, Mux, Signal, signed, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In

from .delay import Delay
from .divider import Divider
from .dot import DotProduct
from .shapes import shape_of
from .sqrt import SquareRoot
from .surface import answer_members


__all__ = ["SphereUnit"]


class SphereUnit(wiring.Component):
    """The sphere of Example 1 in the unified form lambda = F/G (eq. 15), to the horizon.

    With w = -u, the local vertical at the eye pointing down, and k = a(2R + a)/rho^2 loaded by
    the host once per frame, per pixel:

    - s = (w·V_g) >> s_shift, the plane unit's dot product, and |V_g|^2 = (V_g·V_g) >> v2_shift
      beside it;
    - disc = s^2 - (k·|V_g|^2) >> kv2_shift, both products exact (one DSP per partial product);
    - G = s + floor(sqrt(disc)) from the pipelined square root, zero unless s > 0 and
      disc >= 0 (the ray points below the horizon);
    - lambda = floor(F·2**sphere_div_shift / G), F = a(2R + a)/rho a frame register, from the
      plane unit's divider.

    ``certain`` is disc >= (s << e_shift) + d0 (``golden.bound``): where it holds, the ray meets
    the exact sphere and lambda keeps the accuracy rule's bound. Exactly
    ``golden.fixed.sphere_unit``. Latency: the two dot products' and then the products', the later of the two paths; one
    for disc, the square root's, one for G, and the divider's.

    Parameters
    ----------
    formats : golden.formats.Formats

    Members
    -------
    w : In(ArrayLayout(Formats.u, 3))
    k : In(Formats.k)
    f : In(Formats.offset)
    d0 : In(Formats.disc)
    vg : In(ArrayLayout(Formats.vg, 3))
    q : Out(Formats.lam)
    meets, overflow, certain : Out(1)
    """

    def __init__(self, formats):
        self._latency = self.latency_for(formats)
        self._formats = fm = formats
        super().__init__({
            "w": In(data.ArrayLayout(shape_of(fm.u), 3)),
            "k": In(shape_of(fm.k)),
            "f": In(shape_of(fm.offset)),
            "d0": In(shape_of(fm.disc)),
            "vg": In(data.ArrayLayout(shape_of(fm.vg), 3)),
            **answer_members(fm),
        })

    @staticmethod
    def _dot_parameters(formats):
        """The arguments of the ``DotProduct``s: s, |V_g|^2, s^2 and k·|V_g|^2."""
        fm = formats
        return {
            "dot": dict(terms=3, a_shape=shape_of(fm.u), b_shape=shape_of(fm.vg),
                        y_shape=shape_of(fm.s), shift=fm.s_shift),
            "norm": dict(terms=3, a_shape=shape_of(fm.vg), b_shape=shape_of(fm.vg),
                         y_shape=signed(fm.v2.width + 1), shift=fm.v2_shift),
            "s2": dict(terms=1, a_shape=shape_of(fm.s), b_shape=shape_of(fm.s),
                       y_shape=signed(2 * fm.s.width), shift=0),
            "kv2": dict(terms=1, a_shape=shape_of(fm.k), b_shape=unsigned(fm.v2.width),
                        y_shape=unsigned(fm.k.width + fm.v2.width), shift=0),
        }

    @staticmethod
    def _path_latencies(formats):
        """Cycles to s, |V_g|^2, s^2 and k·|V_g|^2, by name, the products' along their paths."""
        latency = {name: DotProduct.latency_for(**parameters)
                   for name, parameters in SphereUnit._dot_parameters(formats).items()}
        return {"dot": latency["dot"], "norm": latency["norm"],
                "s2": latency["dot"] + latency["s2"], "kv2": latency["norm"] + latency["kv2"]}

    @staticmethod
    def _sqrt_bits(formats):
        """The width of the square root's radicand: disc's bits but its sign (the root is
        used only where disc >= 0)."""
        return formats.disc.width - 1

    @staticmethod
    def latency_for(formats):
        """The latency of a ``SphereUnit`` of ``formats``."""
        paths = SphereUnit._path_latencies(formats)
        return max(paths["s2"], paths["kv2"]) + 1 + \
            SquareRoot.latency_for(x_bits=SphereUnit._sqrt_bits(formats)) + 1 + \
            Divider.latency_for(**Divider.parameters_for(formats, "sphere"))

    @staticmethod
    def register_stages(formats):
        """{port: the cycle after ``vg`` at which the unit samples it}, as
        ``SurfaceUnit.register_stages``: w into the dot product, k into its product with
        |V_g|^2, d0 beside disc, F into the divider with G."""
        paths = SphereUnit._path_latencies(formats)
        disc = max(paths["s2"], paths["kv2"]) + 1
        return {"w": 0, "k": paths["norm"], "d0": disc,
                "f": disc + SquareRoot.latency_for(x_bits=SphereUnit._sqrt_bits(formats)) + 1}

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        fm = self._formats
        dots = {name: DotProduct(**parameters)
                for name, parameters in self._dot_parameters(fm).items()}
        paths = self._path_latencies(fm)
        products = max(paths["s2"], paths["kv2"])
        m.submodules.dot = dot = dots["dot"]
        m.submodules.norm = norm = dots["norm"]
        m.d.comb += [dot.a.eq(self.w), dot.b.eq(self.vg), norm.a.eq(self.vg), norm.b.eq(self.vg)]

        # The two exact products, the earlier one waiting for the other.
        m.submodules.s2 = s2_dot = dots["s2"]
        m.submodules.kv2 = kv2_dot = dots["kv2"]
        m.d.comb += [s2_dot.a[0].eq(dot.y), s2_dot.b[0].eq(dot.y),
                     kv2_dot.a[0].eq(self.k), kv2_dot.b[0].eq(norm.y[:fm.v2.width])]
        m.submodules.s2_delay = s2 = Delay(s2_dot.y.shape(), products - paths["s2"])
        m.submodules.kv2_delay = kv2 = Delay(kv2_dot.y.shape(), products - paths["kv2"])
        m.submodules.s_delay = s_delay = Delay(dot.y.shape(), products - paths["dot"])
        m.d.comb += [s2.i.eq(s2_dot.y), kv2.i.eq(kv2_dot.y), s_delay.i.eq(dot.y)]

        disc = Signal(shape_of(fm.disc), name="disc")
        s = Signal(dot.y.shape(), name="s")
        m.d.sync += [disc.eq(s2.o - kv2.o.shift_right(fm.kv2_shift)), s.eq(s_delay.o)]

        # The square root of disc; s and the flags wait for it. Where the ray does not point
        # below the horizon (not toward) the root is of disc's low bits and unused, G being 0:
        # no multiplexer in front of the root, which was the critical path on ECP5-85k
        # (9.4 ns, 7.3 of it routing).
        toward = Signal(name="toward")
        m.d.comb += toward.eq((s > 0) & (disc >= 0))
        m.submodules.sqrt = sqrt = SquareRoot(x_bits=self._sqrt_bits(fm))
        m.d.comb += sqrt.x.eq(disc)
        certain = Signal(name="certain_now")
        m.d.comb += certain.eq(disc >= s.shift_left(fm.e_shift) + self.d0)
        flags = data.StructLayout({"s": s.shape(), "toward": 1, "certain": 1})
        m.submodules.flag_delay = flag_delay = Delay(flags, sqrt.latency)
        m.d.comb += [flag_delay.i.s.eq(s), flag_delay.i.toward.eq(toward),
                     flag_delay.i.certain.eq(certain)]

        g = Signal(shape_of(fm.sphere_g), name="g")
        m.d.sync += g.eq(Mux(flag_delay.o.toward, flag_delay.o.s + sqrt.r, 0))
        div = Divider.for_formats(fm, "sphere")
        m.submodules.certain_delay = certain_delay = Delay(1, 1 + div.latency)
        m.d.comb += certain_delay.i.eq(flag_delay.o.certain)

        m.submodules.div = div
        m.d.comb += [
            div.f.eq(self.f),
            div.g.eq(g),
            self.q.eq(div.q),
            self.meets.eq(div.meets),
            self.overflow.eq(div.overflow),
            self.certain.eq(certain_delay.o),
        ]
        return m

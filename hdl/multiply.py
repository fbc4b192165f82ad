"""Wide multiplications split for the FPGA's 18x18 multipliers, with a register after them.

Elaborated without a platform, or for any family but ECP5, a product is Amaranth's ``*`` between
fabric registers. For ECP5 (a platform whose ``family`` is ``"ecp5"``) each partial product is a
MULT18X18D with its input and output registers in use: the same two cycles and the same bits,
but no route between the multiplier and a fabric flip-flop, which bounds the fabric version at
about 140 MHz (nextpnr's delay for an unregistered MULT18X18D) against about 500 MHz for the
block with its own registers.
"""

from amaranth.hdl import Cat, ClockSignal, Const, Instance, Module, Shape, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out


__all__ = ["CHUNK_BITS", "PartialProducts"]

#: The low pieces of an operand are unsigned and this wide, so that with the sign bit of an
#: 18-bit signed multiplier they fit one MULT18X18D or SB_MAC16.
CHUNK_BITS = 17
#: The width of the hardware multiplier's operands.
OPERAND_BITS = CHUNK_BITS + 1


def _shifts(width):
    """Where the pieces of a ``width``-bit operand begin: the low pieces ``CHUNK_BITS`` wide,
    the top one at most ``OPERAND_BITS``."""
    shifts = [0]
    while width - shifts[-1] > OPERAND_BITS:
        shifts.append(shifts[-1] + CHUNK_BITS)
    return shifts


def _pieces(value):
    """``value`` as (piece, shift) with value = sum(piece << shift): the low pieces unsigned
    ``CHUNK_BITS`` wide, the top one keeping the value's signedness."""
    *low, top = _shifts(len(value))
    pieces = [(value[shift:shift + CHUNK_BITS], shift) for shift in low]
    high = value[top:]
    pieces.append((high.as_signed() if value.shape().signed else high, top))
    return pieces


def _mult18x18d(m, a, b, product, name):
    """``product`` (a signal) is ``a·b`` two cycles later, from a MULT18X18D with its input and
    output registers."""
    ports = {}
    for port, operand in (("A", a), ("B", b)):
        wide = Signal(signed(OPERAND_BITS) if operand.shape().signed else
                      unsigned(OPERAND_BITS), name=f"{name}_{port.lower()}")
        m.d.comb += wide.eq(operand)
        ports.update({f"i_{port}{k}": wide[k] for k in range(OPERAND_BITS)})
        ports[f"i_SIGNED{port}"] = Const(int(operand.shape().signed), 1)
    p = Signal(2 * OPERAND_BITS, name=f"{name}_p")
    ports.update({f"o_P{k}": p[k] for k in range(2 * OPERAND_BITS)})
    m.submodules[f"{name}_dsp"] = Instance(
        "MULT18X18D",
        p_REG_INPUTA_CLK="CLK0", p_REG_INPUTB_CLK="CLK0", p_REG_OUTPUT_CLK="CLK0",
        p_REG_PIPELINE_CLK="NONE", p_CLK0_DIV="ENABLED", p_GSR="DISABLED",
        p_SOURCEB_MODE="B_SHIFT", p_RESETMODE="SYNC",
        i_CLK0=ClockSignal("sync"), i_CE0=Const(1, 1), i_RST0=Const(0, 1),
        **ports)
    m.d.comb += product.eq(p[:len(product)])


class PartialProducts(wiring.Component):
    """The product ``a·b`` as registered partial products, each small enough for one hardware
    multiplier, for the caller's adder tree to sum: ``terms`` are Values whose sum modulo
    2**``width`` is the product of the operands ``latency`` cycles before.

    The operands are registered beside the multipliers, then every partial product, so that
    no wide fan-out or long route is in front of the multipliers and the wide additions come
    after them, in the caller's tree. On ECP5 both registers are the multiplier block's own
    (see the module's docstring). Every term is ``width`` bits wide at most, instead of letting
    the shifts grow it: the caller keeps sums modulo 2**``width``, which hold the exact
    result when it fits, and the simulators' arithmetic stays within 64 bits. The registers
    have no reset: a product of data from before a reset is never used.

    Parameters
    ----------
    a_shape, b_shape : shapes
    width : int

    Members
    -------
    a : In(a_shape)
    b : In(b_shape)
    p{i}_{j} : Out
        The partial product of piece i of ``a`` and piece j of ``b``.
    """

    def __init__(self, *, a_shape, b_shape, width):
        self._latency = self.latency_for(a_shape=a_shape, b_shape=b_shape, width=width)
        self._width = width
        self._pieces = [(i, j, pa * pb, sa + sb)
                        for i, (pa, sa) in enumerate(_pieces(Signal(a_shape)))
                        for j, (pb, sb) in enumerate(_pieces(Signal(b_shape)))]
        super().__init__({
            "a": In(a_shape),
            "b": In(b_shape),
            **{f"p{i}_{j}": Out(product.shape()) for i, j, product, _ in self._pieces},
        })

    @staticmethod
    def latency_for(*, a_shape, b_shape, width):
        """The latency of ``PartialProducts`` of these parameters: the operands' registers and
        the products'."""
        return 2

    @staticmethod
    def count_for(*, a_shape, b_shape):
        """The number of partial products of operands of these shapes."""
        return len(_shifts(Shape.cast(a_shape).width)) * len(_shifts(Shape.cast(b_shape).width))

    @property
    def latency(self):
        return self._latency

    @property
    def count(self):
        """The number of partial products, one hardware multiplier each."""
        return self.count_for(a_shape=self.a.shape(), b_shape=self.b.shape())

    @property
    def terms(self):
        width = self._width
        terms = []
        for i, j, _, shift in self._pieces:
            partial = getattr(self, f"p{i}_{j}")
            if shift + len(partial) <= width:
                terms.append(partial.shift_left(shift))
            elif shift < width:
                # Only the low bits count modulo 2**width.
                terms.append(Cat(Const(0, shift), partial[:width - shift]))
        return terms

    def elaborate(self, platform):
        m = Module()
        a, b = self.a, self.b
        ecp5 = getattr(platform, "family", None) == "ecp5"
        if not ecp5:
            a_near = Signal.like(a, name="a_near", reset_less=True)
            b_near = Signal.like(b, name="b_near", reset_less=True)
            m.d.sync += [a_near.eq(a), b_near.eq(b)]
            a, b = a_near, b_near
        pieces_a, pieces_b = _pieces(a), _pieces(b)
        for i, j, _, _ in self._pieces:
            (pa, _), (pb, _) = pieces_a[i], pieces_b[j]
            name = f"p{i}_{j}"
            if ecp5:
                _mult18x18d(m, pa, pb, getattr(self, name), name)
            else:
                partial = Signal.like(getattr(self, name), name=f"{name}_q", reset_less=True)
                m.d.sync += partial.eq(pa * pb)
                m.d.comb += getattr(self, name).eq(partial)
        return m

"""Wide multiplications split for the FPGA's 18x18 multipliers, with a register after them.

Elaborated without a platform, or for any family but ECP5, a product is Amaranth's ``*`` between
fabric registers. For ECP5 (a platform whose ``family`` is ``"ecp5"``) each partial product is a
MULT18X18D with its input and output registers in use: the same two cycles and the same bits,
but no route between the multiplier and a fabric flip-flop, which bounds the fabric version at
about 140 MHz (nextpnr's delay for an unregistered MULT18X18D) against about 500 MHz for the
block with its own registers.
"""

from amaranth.hdl import Cat, ClockSignal, Const, Instance, Signal, signed, unsigned


__all__ = ["CHUNK_BITS", "LATENCY", "partial_products", "registered_partial_products"]

#: The low pieces of an operand are unsigned and this wide, so that with the sign bit of an
#: 18-bit signed multiplier they fit one MULT18X18D or SB_MAC16.
CHUNK_BITS = 17
#: The width of the hardware multiplier's operands.
OPERAND_BITS = CHUNK_BITS + 1


def _pieces(value):
    """``value`` as (piece, shift) with value = sum(piece << shift): the low pieces unsigned
    ``CHUNK_BITS`` wide, the top one keeping the value's signedness."""
    width = len(value)
    pieces = []
    shift = 0
    while width - shift > CHUNK_BITS + 1:
        pieces.append((value[shift:shift + CHUNK_BITS], shift))
        shift += CHUNK_BITS
    top = value[shift:]
    pieces.append((top.as_signed() if value.shape().signed else top, shift))
    return pieces


#: Cycles from the operands to the registered partial products.
LATENCY = 2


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


def registered_partial_products(m, a, b, name, width, platform=None):
    """Register the operands beside the multipliers, then every partial product of ``a·b``,
    each small enough for one hardware multiplier, and return them as terms whose sum modulo
    2**``width`` is the product: ``LATENCY`` cycles, with no wide fan-out or long route in
    front of the multipliers and the wide additions left for the caller's adder tree instead
    of behind them. On ECP5 both registers are the multiplier block's own (see the module's
    docstring).

    Every term is ``width`` bits wide at most, instead of letting the shifts grow it: the
    caller keeps sums modulo 2**``width``, which hold the exact result when it fits, and the
    simulators' arithmetic stays within 64 bits. The registers have no reset: a product of
    data from before a reset is never used."""
    ecp5 = getattr(platform, "family", None) == "ecp5"
    if not ecp5:
        a_near = Signal.like(a, name=f"{name}_a", reset_less=True)
        b_near = Signal.like(b, name=f"{name}_b", reset_less=True)
        m.d.sync += [a_near.eq(a), b_near.eq(b)]
        a, b = a_near, b_near
    terms = []
    for i, (pa, sa) in enumerate(_pieces(a)):
        for j, (pb, sb) in enumerate(_pieces(b)):
            product = pa * pb
            partial = Signal(product.shape(), name=f"{name}_pp{i}{j}", reset_less=True)
            if ecp5:
                _mult18x18d(m, pa, pb, partial, f"{name}_pp{i}{j}")
            else:
                m.d.sync += partial.eq(product)
            shift = sa + sb
            if shift + len(partial) <= width:
                terms.append(partial.shift_left(shift))
            elif shift < width:
                # Only the low bits count modulo 2**width.
                terms.append(Cat(Const(0, shift), partial[:width - shift]))
    return terms


def partial_products(a_shape, b_shape):
    """How many partial products ``registered_partial_products`` makes of operands of these
    shapes."""
    return len(_pieces(Signal(a_shape))) * len(_pieces(Signal(b_shape)))

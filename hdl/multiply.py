"""Wide multiplications split for the FPGA's 18x18 multipliers, with a register after them."""

from amaranth.hdl import Cat, Const, Signal


__all__ = ["CHUNK_BITS", "LATENCY", "registered_partial_products"]

#: The low pieces of an operand are unsigned and this wide, so that with the sign bit of an
#: 18-bit signed multiplier they fit one MULT18X18D or SB_MAC16.
CHUNK_BITS = 17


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


def registered_partial_products(m, a, b, name, width):
    """Register the operands beside the multipliers, then every partial product of ``a·b``,
    each small enough for one hardware multiplier, and return an expression for their sum
    modulo 2**``width``: ``LATENCY`` cycles, with no wide fan-out or long route in front of
    the multipliers and the wide additions left for the next stage instead of behind them.

    The caller assigns the sum to a signal of ``width`` bits that holds the exact product, so
    the modular sum is exact; keeping every term ``width`` bits wide, instead of letting the
    shifts grow it, also keeps the simulators' arithmetic within 64 bits."""
    a_near, b_near = Signal.like(a, name=f"{name}_a"), Signal.like(b, name=f"{name}_b")
    m.d.sync += [a_near.eq(a), b_near.eq(b)]
    terms = []
    for i, (pa, sa) in enumerate(_pieces(a_near)):
        for j, (pb, sb) in enumerate(_pieces(b_near)):
            product = pa * pb
            partial = Signal(product.shape(), name=f"{name}_pp{i}{j}")
            m.d.sync += partial.eq(product)
            shift = sa + sb
            if shift + len(partial) <= width:
                terms.append(partial.shift_left(shift))
            elif shift < width:
                # Only the low bits count modulo 2**width.
                terms.append(Cat(Const(0, shift), partial[:width - shift]))
    return sum(terms)

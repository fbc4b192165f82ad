"""A read-only block RAM whose word leaves through a register: ``data`` is the word at ``addr``
two cycles before.

Elaborated without a platform, or for any family but ECP5, it is an Amaranth ``Memory`` with a
synchronous read and a fabric register after it. For ECP5 (a platform whose ``family`` is
``"ecp5"``) it is DP16KD blocks of 2,048 x 9 bits side by side, each with its own output
register (``REGMODE_A = "OUTREG"``): the same two cycles and the same bits, but no route from
the block's data to a fabric flip-flop. Yosys maps a ``Memory`` to DP16KD without that register,
and the block's clock-to-output, 5.8 ns, then begins every path that leaves it.
"""

from amaranth.hdl import ClockSignal, Const, Instance, Module, Signal, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out


__all__ = ["ROM", "DEPTH", "initvals"]

#: The words of one DP16KD at 9 bits: its 18,432 bits as 2,048 words.
DEPTH = 2048
_WIDTH = 9
#: INITVAL_00 to INITVAL_3F, each 16 slots of 20 bits, each slot two 9-bit words.
_ROWS, _SLOTS, _SLOT_BITS = 64, 16, 20


def initvals(words):
    """The DP16KD's ``INITVAL_xx`` parameters (name -> 320-bit int) holding ``words`` (at most
    :data:`DEPTH` of 9 bits) in 9-bit mode: slot i of row r holds word 32·r + 2·i in its bits
    0 to 8 and the next word in bits 9 to 17, as yosys lays out a ``Memory`` it maps."""
    if len(words) > DEPTH:
        raise ValueError(f"a DP16KD holds {DEPTH} 9-bit words, not {len(words)}")
    padded = list(words) + [0] * (DEPTH - len(words))
    params = {}
    for r in range(_ROWS):
        value = 0
        for i in range(_SLOTS):
            low, high = padded[2 * (_SLOTS * r + i)], padded[2 * (_SLOTS * r + i) + 1]
            value |= (low | high << _WIDTH) << (_SLOT_BITS * i)
        params[f"INITVAL_{r:02X}"] = value
    return params


class ROM(wiring.Component):
    """``init``'s word at ``addr``, two cycles later.

    Parameters
    ----------
    init : sequence of int
        The words, at most :data:`DEPTH`.
    width : int
        Bits of a word.

    Members
    -------
    addr : In(range(DEPTH))
    data : Out(width)
    """

    latency = 2

    def __init__(self, init, width):
        if not 1 <= len(init) <= DEPTH:
            raise ValueError(f"a ROM holds 1 to {DEPTH} words, not {len(init)}")
        self._init = tuple(init)
        self._width = width
        super().__init__({"addr": In(range(DEPTH)), "data": Out(width)})

    def elaborate(self, platform):
        m = Module()
        if getattr(platform, "family", None) != "ecp5":
            m.submodules.memory = memory = Memory(shape=unsigned(self._width),
                                                  depth=len(self._init), init=self._init)
            port = memory.read_port(domain="sync")
            m.d.comb += port.addr.eq(self.addr)
            m.d.sync += self.data.eq(port.data)
            return m
        for k, low in enumerate(range(0, self._width, _WIDTH)):
            bits = min(_WIDTH, self._width - low)
            words = [(word >> low) & ((1 << bits) - 1) for word in self._init]
            out = Signal(18, name=f"do{k}")
            m.submodules[f"bram{k}"] = Instance(
                "DP16KD",
                p_DATA_WIDTH_A=_WIDTH, p_REGMODE_A="OUTREG", p_CSDECODE_A="0b000",
                p_WRITEMODE_A="NORMAL", p_RESETMODE="SYNC", p_GSR="DISABLED",
                **{f"p_{name}": Const(value, _SLOTS * _SLOT_BITS)
                   for name, value in initvals(words).items()},
                i_CLKA=ClockSignal("sync"), i_CEA=Const(1, 1), i_OCEA=Const(1, 1),
                i_WEA=Const(0, 1), i_RSTA=Const(0, 1),
                **{f"i_CSA{n}": Const(0, 1) for n in range(3)},
                # In 9-bit mode the word's address is ADA3 to ADA13.
                **{f"i_ADA{n}": Const(0, 1) for n in range(3)},
                **{f"i_ADA{3 + n}": self.addr[n] for n in range(len(self.addr))},
                **{f"i_DIA{n}": Const(0, 1) for n in range(18)},
                **{f"o_DOA{n}": out[n] for n in range(18)})
            m.d.comb += self.data[low:low + bits].eq(out[:bits])
        return m

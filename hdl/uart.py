"""The serial line's receiver, for the register bridge (``hdl.bridge``)."""

from amaranth.hdl import Cat, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.wiring import In, Out


__all__ = ["UARTReceiver"]


class UARTReceiver(wiring.Component):
    """An 8N1 serial receiver: a start bit, eight data bits least significant first, a stop
    bit, each ``divisor`` clock cycles long.

    ``rx`` comes from a pin, so it passes through a two-flip-flop synchronizer first. The
    receiver waits for a falling edge of the line, then samples each bit ``divisor // 2``
    cycles after its nominal start, timed by its own counter from that edge: the start bit
    (high there, it was a glitch, and the receiver waits for the next edge), eight data bits,
    and the stop bit. A high stop bit puts the byte on ``data`` and raises ``valid`` for one
    cycle; a low one (a framing error) raises ``error`` for one cycle instead. From the stop
    bit's sample on, the receiver waits for the next falling edge, so bytes may follow back to
    back in frames of at least ``9·divisor + divisor // 2 + 1`` cycles, from a sender a little
    fast; after a framing error the line must go high before it falls again, so a held-low
    line (a break) gives a single error.

    Latency: with the start bit's first low cycle at ``rx`` in cycle f, ``valid`` (or
    ``error``) is high in cycle f + ``latency``, ``latency = 9·divisor + divisor // 2 + 3``:
    two cycles through the synchronizer, ``divisor // 2`` from seeing the edge to the start
    bit's sample, nine bit times more to the stop bit's, and one to register the outcome.
    ``data`` holds the byte from ``valid`` until the next byte's.

    Parameters
    ----------
    divisor : int
        Clock cycles per bit, at least 4.

    Members
    -------
    rx : In(1, init=1)
        The serial line; it idles high.
    data : Out(8)
    valid : Out(1)
    error : Out(1)

    Raises
    ------
    ValueError
        If ``divisor`` is not an integer of at least 4.
    """

    def __init__(self, *, divisor):
        self._latency = self.latency_for(divisor=divisor)
        self._divisor = divisor
        super().__init__({
            "rx": In(1, init=1),
            "data": Out(8),
            "valid": Out(1),
            "error": Out(1),
        })

    @property
    def divisor(self):
        return self._divisor

    @staticmethod
    def latency_for(*, divisor):
        """The latency of a ``UARTReceiver`` of ``divisor``.

        Raises
        ------
        ValueError
            As the constructor, which calls it.
        """
        if not isinstance(divisor, int) or isinstance(divisor, bool) or divisor < 4:
            raise ValueError(f"UART divisor must be an integer of at least 4 cycles per bit, "
                             f"not {divisor!r}")
        return 9 * divisor + divisor // 2 + 3

    @property
    def latency(self):
        return self._latency

    def elaborate(self, platform):
        m = Module()
        divisor = self._divisor
        line = Signal(init=1)
        m.submodules.rx_sync = FFSynchronizer(self.rx, line, init=1)
        prev = Signal(init=1)
        m.d.sync += prev.eq(line)
        busy = Signal()
        timer = Signal(range(divisor))
        bit = Signal(range(10))
        shift = Signal(8)
        m.d.sync += [self.valid.eq(0), self.error.eq(0)]
        with m.If(~busy):
            with m.If(prev & ~line):
                m.d.sync += [busy.eq(1), timer.eq(divisor // 2 - 1), bit.eq(0)]
        with m.Elif(timer != 0):
            m.d.sync += timer.eq(timer - 1)
        with m.Else():
            m.d.sync += [timer.eq(divisor - 1), bit.eq(bit + 1)]
            with m.If(bit == 0):
                with m.If(line):
                    m.d.sync += busy.eq(0)
            with m.Elif(bit == 9):
                m.d.sync += busy.eq(0)
                with m.If(line):
                    m.d.sync += [self.data.eq(shift), self.valid.eq(1)]
                with m.Else():
                    m.d.sync += self.error.eq(1)
            with m.Else():
                m.d.sync += shift.eq(Cat(shift[1:], line))
        return m

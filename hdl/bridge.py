# amaranth: UnusedElaboratable=no
# (The receiver is built in __init__, for its checks and latency; a bridge whose parameters are
# refused, or one only described, is never elaborated.)
"""The register bridge: frame registers from a serial line to the register port, whole packets
only (``golden.bridge`` specifies the protocol)."""

from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.bridge import CRC_INIT, CRC_POLY, PREAMBLE, Protocol

from .uart import UARTReceiver


__all__ = ["RegisterBridge"]


class RegisterBridge(wiring.Component):
    """The register bridge: a serial receiver, a packet parser that buffers a packet's writes
    while it checks them, and a replay of an accepted packet's writes into the register port.

    The parser follows ``golden.bridge`` byte by byte, the bytes coming from the receiver
    (``UARTReceiver``: a byte's ``valid`` is ``rx_latency`` cycles after the first low cycle of
    its start bit at ``rx``; a byte with a framing error is lost, and its packet then fails its
    CRC or times out). It writes each complete write into a buffer of ``max_writes`` entries
    (block RAM on an FPGA), and runs the CRC over the count, the writes and the CRC's own two
    bytes, which leave the register at zero exactly when the CRC matches (CRC-16 with no final
    xor). With a packet's last byte so far in cycle p, the packet is dropped at the edge ending
    cycle p + ``timeout`` if no byte has come by then: a byte in that cycle is still on time.

    Latency: with the last CRC byte's ``valid`` of an accepted packet of n writes in cycle L,
    its writes are on the register port in cycles L + ``latency`` to L + ``latency`` + n - 1,
    one per clock, and its commit (``register_map.commit_address``, data 0) in cycle
    L + ``latency`` + n; ``latency`` = 3: the replay starts at the edge ending L, the buffer's
    read takes an edge, and the port is registered. ``accepted`` counts the packet from cycle
    L + 1; ``dropped`` counts a dropped packet from the cycle after its last byte's or its
    timeout's. The replay reads the buffer in cycles L + 1 to L + n, fewer than the two byte
    times of the next packet's preamble, which writes the buffer at the earliest with its fifth
    byte (preamble, count and a write of two bytes or more): a packet that follows at once is
    parsed and buffered while the previous one is replayed.

    Parameters
    ----------
    register_map : hdl.regs.RegisterMap
    divisor : int
        Clock cycles per bit of the serial line, at least 4.
    timeout : int
        The longest gap, in cycles, between two bytes of a packet (``golden.bridge.parse``), at
        least 11·divisor: packets sent back to back from a slightly slow sender must pass.
    max_writes : int
        The most writes a packet may hold, 1 to 255, and fewer than 20·divisor - 1.

    Members
    -------
    rx : In(1, init=1)
        The serial line, from a pin; it idles high.
    reg_addr : Out(register_map.addr_bits)
    reg_data : Out(register_map.data_bits)
    reg_we : Out(1)
        The register write port, to ``Processor``'s or ``RegisterFile``'s.
    accepted, dropped : Out(16)
        The packets accepted and dropped so far; they saturate.

    Raises
    ------
    ValueError
        If a parameter is out of its range.
    """

    def __init__(self, register_map, *, divisor, timeout, max_writes):
        self._receiver = UARTReceiver(divisor=divisor)
        if not isinstance(timeout, int) or isinstance(timeout, bool) or timeout < 11 * divisor:
            raise ValueError(f"bridge timeout must be an integer of at least 11 * divisor = "
                             f"{11 * divisor} cycles, a byte and a bit, not {timeout!r}")
        self._protocol = Protocol(register_map.addr_bits, register_map.data_bits,
                                  register_map.commit_address, max_writes)
        if max_writes + 1 >= 20 * divisor:
            raise ValueError(f"a replay of max_writes + 1 = {max_writes + 1} cycles must be "
                             f"shorter than the preamble's two byte times, 20 * divisor = "
                             f"{20 * divisor} cycles")
        self._timeout = timeout
        super().__init__({
            "rx": In(1, init=1),
            "reg_addr": Out(register_map.addr_bits),
            "reg_data": Out(register_map.data_bits),
            "reg_we": Out(1),
            "accepted": Out(16),
            "dropped": Out(16),
        })

    @property
    def protocol(self):
        """The ``golden.bridge.Protocol`` the bridge receives, for the host's encoder."""
        return self._protocol

    @property
    def timeout(self):
        return self._timeout

    @property
    def rx_latency(self):
        """Cycles from the first low cycle of a byte's start bit at ``rx`` to its ``valid``."""
        return self._receiver.latency

    @property
    def latency(self):
        return 3

    def elaborate(self, platform):
        m = Module()
        protocol = self._protocol
        addr_bits, data_bits = protocol.addr_bits, protocol.data_bits
        addr_width = 8 * protocol.addr_bytes
        max_writes = protocol.max_writes

        m.submodules.receiver = receiver = self._receiver
        m.d.comb += receiver.rx.eq(self.rx)
        valid, byte = receiver.valid, receiver.data

        m.submodules.buffer = buffer = Memory(
            shape=data.StructLayout({"addr": addr_bits, "data": data_bits}),
            depth=max_writes, init=[])
        write = buffer.write_port()
        read = buffer.read_port()

        # Cycles left for the next byte of a packet: reloaded by every byte; a cycle without
        # one, the last cycle left, ends the packet (or the preamble).
        left = Signal(range(self._timeout + 1))
        with m.If(valid):
            m.d.sync += left.eq(self._timeout)
        with m.Elif(left != 0):
            m.d.sync += left.eq(left - 1)
        expired = ~valid & (left == 1)

        # The CRC register after one more byte (``golden.bridge.crc16``), its eight shifts
        # unrolled, each into a signal of its own: as one expression, each shift would copy
        # the whole network before it twice.
        crc = Signal(16)
        crc_next = crc ^ Cat(Const(0, 8), byte)
        for i in range(8):
            shifted = Signal(16, name=f"crc_shift{i}")
            m.d.comb += shifted.eq(Cat(Const(0, 1), crc_next[:15]) ^
                                   Mux(crc_next[15], CRC_POLY, 0))
            crc_next = shifted
        count = Signal(8)
        index = Signal(range(max_writes))
        position = Signal(range(protocol.write_bytes))
        assembled = Signal(8 * protocol.write_bytes)
        # The write completed by this byte: the earlier bytes shifted down, little-endian.
        word = Cat(assembled[8:], byte)
        bad_addr = Signal()
        accept = Signal()
        drop = Signal()
        with m.FSM(name="parser"):
            with m.State("OUTSIDE"):
                with m.If(valid & (byte == PREAMBLE[0])):
                    m.next = "PREAMBLE"
            with m.State("PREAMBLE"):
                with m.If(valid):
                    with m.If(byte == PREAMBLE[1]):
                        m.d.sync += crc.eq(CRC_INIT)
                        m.next = "COUNT"
                    with m.Elif(byte != PREAMBLE[0]):
                        m.next = "OUTSIDE"
                with m.Elif(expired):
                    m.next = "OUTSIDE"
            with m.State("COUNT"):
                with m.If(valid):
                    m.d.sync += [crc.eq(crc_next), count.eq(byte),
                                 index.eq(0), position.eq(0), bad_addr.eq(0)]
                    with m.If((byte == 0) | (byte > max_writes)):
                        m.d.comb += drop.eq(1)
                        m.next = "OUTSIDE"
                    with m.Else():
                        m.next = "WRITES"
                with m.Elif(expired):
                    m.d.comb += drop.eq(1)
                    m.next = "OUTSIDE"
            with m.State("WRITES"):
                with m.If(valid):
                    m.d.sync += [crc.eq(crc_next), assembled.eq(word)]
                    with m.If(position == protocol.write_bytes - 1):
                        # Only addresses below commit_address are replayed: addr_bits hold
                        # them. Data bits beyond data_bits are dropped here.
                        m.d.comb += [
                            write.en.eq(1),
                            write.addr.eq(index),
                            write.data.addr.eq(word[:addr_bits]),
                            write.data.data.eq(word[addr_width:]),
                        ]
                        with m.If(word[:addr_width] >= protocol.commit_address):
                            m.d.sync += bad_addr.eq(1)
                        m.d.sync += [position.eq(0), index.eq(index + 1)]
                        with m.If(index == count - 1):
                            m.next = "CRC_HIGH"
                    with m.Else():
                        m.d.sync += position.eq(position + 1)
                with m.Elif(expired):
                    m.d.comb += drop.eq(1)
                    m.next = "OUTSIDE"
            with m.State("CRC_HIGH"):
                with m.If(valid):
                    m.d.sync += crc.eq(crc_next)
                    m.next = "CRC_LOW"
                with m.Elif(expired):
                    m.d.comb += drop.eq(1)
                    m.next = "OUTSIDE"
            with m.State("CRC_LOW"):
                with m.If(valid):
                    with m.If((crc_next == 0) & ~bad_addr):
                        m.d.comb += accept.eq(1)
                    with m.Else():
                        m.d.comb += drop.eq(1)
                    m.next = "OUTSIDE"
                with m.Elif(expired):
                    m.d.comb += drop.eq(1)
                    m.next = "OUTSIDE"

        for counter, event in ((self.accepted, accept), (self.dropped, drop)):
            with m.If(event & (counter != 0xFFFF)):
                m.d.sync += counter.eq(counter + 1)

        # The replay: slots 0 .. length - 1 read the buffer, slot length is the commit.
        replaying = Signal()
        slot = Signal(range(max_writes + 1))
        length = Signal(range(max_writes + 1))
        with m.If(accept):
            m.d.sync += [replaying.eq(1), slot.eq(0), length.eq(count)]
        with m.Elif(replaying):
            m.d.sync += slot.eq(slot + 1)
            with m.If(slot == length):
                m.d.sync += replaying.eq(0)
        m.d.comb += read.addr.eq(slot)
        read_write = Signal()
        read_commit = Signal()
        m.d.sync += [
            read_write.eq(replaying & (slot != length)),
            read_commit.eq(replaying & (slot == length)),
            self.reg_we.eq(read_write | read_commit),
            self.reg_addr.eq(Mux(read_commit, protocol.commit_address, read.data.addr)),
            self.reg_data.eq(Mux(read_commit, 0, read.data.data)),
        ]
        return m

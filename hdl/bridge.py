"""The register bridge: frame registers from a serial line to the register port, whole packets
only (``golden.bridge`` specifies the protocol)."""

from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.memory import Memory, ReadPort, WritePort
from amaranth.lib.wiring import In, Out
from amaranth.utils import ceil_log2

from golden.bridge import CRC_INIT, CRC_POLY, PREAMBLE, Protocol

from .uart import UARTReceiver


__all__ = ["CRC16", "WriteAssembler", "PacketParser", "Replay", "RegisterBridge"]


def _entry_layout(protocol):
    """An entry of the bridge's buffer: one write."""
    return data.StructLayout({"addr": protocol.addr_bits, "data": protocol.data_bits})


def _write_port(protocol):
    """The signature of the buffer's write port."""
    return WritePort.Signature(addr_width=ceil_log2(protocol.max_writes),
                               shape=_entry_layout(protocol))


class CRC16(wiring.Component):
    """The CRC register of ``golden.bridge.crc16``: CRC-16 of ``CRC_POLY``, the most
    significant bit first, with no final xor.

    ``next`` is the register with ``byte`` taken in, combinational; at the clock edge ``start``
    loads ``CRC_INIT`` into the register, and ``update`` loads ``next``.

    Members
    -------
    byte : In(8)
    start, update : In(1)
    value : Out(16)
        The register.
    next : Out(16)
    """

    byte: In(8)
    start: In(1)
    update: In(1)
    value: Out(16)
    next: Out(16)

    def elaborate(self, platform):
        m = Module()
        # The eight shifts unrolled, each into a signal of its own: as one expression, each
        # shift would copy the whole network before it twice.
        crc = self.value ^ Cat(Const(0, 8), self.byte)
        for i in range(8):
            shifted = Signal(16, name=f"shift{i}")
            m.d.comb += shifted.eq(Cat(Const(0, 1), crc[:15]) ^ Mux(crc[15], CRC_POLY, 0))
            crc = shifted
        m.d.comb += self.next.eq(crc)
        with m.If(self.start):
            m.d.sync += self.value.eq(CRC_INIT)
        with m.Elif(self.update):
            m.d.sync += self.value.eq(self.next)
        return m


class WriteAssembler(wiring.Component):
    """A packet's writes from its bytes, into the bridge's buffer.

    ``begin``, with the count byte, starts a packet. Each ``take`` shifts ``byte`` in; the byte
    that completes a write (``golden.bridge``: address then data, both little-endian) stores it
    in the buffer's next entry in the same cycle, its address's ``addr_bits`` and its data's
    ``data_bits`` (the bits beyond them are dropped), and ``bad`` is set from the next cycle
    if its address is ``commit_address`` or above: only addresses below it are replayed.
    ``last`` is high with the byte that completes the ``count``-th write.

    Parameters
    ----------
    protocol : golden.bridge.Protocol

    Members
    -------
    byte : In(8)
    begin, take : In(1)
    count : In(8)
        The packet's count, from the cycle after ``begin``.
    last : Out(1)
    bad : Out(1)
    write : In(WritePort.Signature(..))
        The buffer's write port, which the assembler drives.
    """

    def __init__(self, protocol):
        self._protocol = protocol
        super().__init__({
            "byte": In(8),
            "begin": In(1),
            "take": In(1),
            "count": In(8),
            "last": Out(1),
            "bad": Out(1),
            "write": In(_write_port(protocol)),
        })

    def elaborate(self, platform):
        m = Module()
        protocol = self._protocol
        write_bytes = protocol.write_bytes
        addr_width = 8 * protocol.addr_bytes
        index = Signal(range(protocol.max_writes))
        position = Signal(range(write_bytes))
        assembled = Signal(8 * write_bytes)
        # The write completed by this byte: the earlier bytes shifted down, little-endian.
        word = Cat(assembled[8:], self.byte)
        complete = Signal()
        m.d.comb += [
            complete.eq(self.take & (position == write_bytes - 1)),
            self.last.eq(complete & (index == self.count - 1)),
            self.write.en.eq(complete),
            self.write.addr.eq(index),
            self.write.data.addr.eq(word[:protocol.addr_bits]),
            self.write.data.data.eq(word[addr_width:]),
        ]
        with m.If(self.begin):
            m.d.sync += [index.eq(0), position.eq(0), self.bad.eq(0)]
        with m.Elif(self.take):
            m.d.sync += assembled.eq(word)
            with m.If(complete):
                with m.If(word[:addr_width] >= protocol.commit_address):
                    m.d.sync += self.bad.eq(1)
                m.d.sync += [position.eq(0), index.eq(index + 1)]
            with m.Else():
                m.d.sync += position.eq(position + 1)
        return m


class PacketParser(wiring.Component):
    """The packets of ``golden.bridge`` from the receiver's bytes, byte by byte.

    After the preamble, the count, the writes into the buffer (``WriteAssembler``) and the
    CRC's two bytes; the CRC (``CRC16``) runs over the count, the writes and its own two bytes,
    which leave the register at zero exactly when the CRC matches. ``accept`` or ``drop`` is
    high for one cycle with the ``valid`` of a packet's last byte; with a packet's last byte
    so far in cycle p, the packet is dropped (``drop`` in cycle p + ``timeout``) if no byte has
    come by then: a byte in that cycle is still on time.

    Parameters
    ----------
    protocol : golden.bridge.Protocol
    timeout : int
        The longest gap, in cycles, between two bytes of a packet.

    Members
    -------
    valid : In(1)
    byte : In(8)
        From the receiver: ``byte`` is a byte of the line where ``valid`` is high.
    count : Out(8)
        The packet's count, from the cycle after its byte.
    accept, drop : Out(1)
    write : In(WritePort.Signature(..))
        The buffer's write port, which the parser drives.
    """

    def __init__(self, protocol, *, timeout):
        self._protocol = protocol
        self._timeout = timeout
        super().__init__({
            "valid": In(1),
            "byte": In(8),
            "count": Out(8),
            "accept": Out(1),
            "drop": Out(1),
            "write": In(_write_port(protocol)),
        })

    def elaborate(self, platform):
        m = Module()
        valid, byte = self.valid, self.byte
        m.submodules.crc = crc = CRC16()
        m.submodules.writes = writes = WriteAssembler(self._protocol)
        m.d.comb += [crc.byte.eq(byte), writes.byte.eq(byte), writes.count.eq(self.count)]
        wiring.connect(m, wiring.flipped(self.write), writes.write)

        # Cycles left for the next byte of a packet: reloaded by every byte; a cycle without
        # one, the last cycle left, ends the packet (or the preamble).
        left = Signal(range(self._timeout + 1))
        with m.If(valid):
            m.d.sync += left.eq(self._timeout)
        with m.Elif(left != 0):
            m.d.sync += left.eq(left - 1)
        expired = ~valid & (left == 1)

        with m.FSM(name="parser"):
            with m.State("OUTSIDE"):
                with m.If(valid & (byte == PREAMBLE[0])):
                    m.next = "PREAMBLE"
            with m.State("PREAMBLE"):
                with m.If(valid):
                    with m.If(byte == PREAMBLE[1]):
                        m.d.comb += crc.start.eq(1)
                        m.next = "COUNT"
                    with m.Elif(byte != PREAMBLE[0]):
                        m.next = "OUTSIDE"
                with m.Elif(expired):
                    m.next = "OUTSIDE"
            with m.State("COUNT"):
                with m.If(valid):
                    m.d.comb += [crc.update.eq(1), writes.begin.eq(1)]
                    m.d.sync += self.count.eq(byte)
                    with m.If((byte == 0) | (byte > self._protocol.max_writes)):
                        m.d.comb += self.drop.eq(1)
                        m.next = "OUTSIDE"
                    with m.Else():
                        m.next = "WRITES"
                with m.Elif(expired):
                    m.d.comb += self.drop.eq(1)
                    m.next = "OUTSIDE"
            with m.State("WRITES"):
                with m.If(valid):
                    m.d.comb += [crc.update.eq(1), writes.take.eq(1)]
                    with m.If(writes.last):
                        m.next = "CRC_HIGH"
                with m.Elif(expired):
                    m.d.comb += self.drop.eq(1)
                    m.next = "OUTSIDE"
            with m.State("CRC_HIGH"):
                with m.If(valid):
                    m.d.comb += crc.update.eq(1)
                    m.next = "CRC_LOW"
                with m.Elif(expired):
                    m.d.comb += self.drop.eq(1)
                    m.next = "OUTSIDE"
            with m.State("CRC_LOW"):
                with m.If(valid):
                    with m.If((crc.next == 0) & ~writes.bad):
                        m.d.comb += self.accept.eq(1)
                    with m.Else():
                        m.d.comb += self.drop.eq(1)
                    m.next = "OUTSIDE"
                with m.Elif(expired):
                    m.d.comb += self.drop.eq(1)
                    m.next = "OUTSIDE"
        return m


class Replay(wiring.Component):
    """An accepted packet's writes, from the buffer onto the register port one per clock, then
    its commit (``commit_address``, data 0).

    ``start`` in cycle L takes ``count``; the replay reads the buffer's entries 0 to count - 1
    in cycles L + 1 to L + count, one a cycle, the read takes an edge, and the port is
    registered: write i is on the port in cycle L + 3 + i, and the commit in L + 3 + count.

    Parameters
    ----------
    protocol : golden.bridge.Protocol

    Members
    -------
    start : In(1)
    count : In(8)
    read : In(ReadPort.Signature(..))
        The buffer's read port, which the replay drives.
    reg_addr : Out(protocol.addr_bits)
    reg_data : Out(protocol.data_bits)
    reg_we : Out(1)
    """

    def __init__(self, protocol):
        self._protocol = protocol
        super().__init__({
            "start": In(1),
            "count": In(8),
            "read": In(ReadPort.Signature(addr_width=ceil_log2(protocol.max_writes),
                                          shape=_entry_layout(protocol))),
            "reg_addr": Out(protocol.addr_bits),
            "reg_data": Out(protocol.data_bits),
            "reg_we": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        protocol = self._protocol
        # Slots 0 .. length - 1 read the buffer, slot length is the commit.
        replaying = Signal()
        slot = Signal(range(protocol.max_writes + 1))
        length = Signal(range(protocol.max_writes + 1))
        with m.If(self.start):
            m.d.sync += [replaying.eq(1), slot.eq(0), length.eq(self.count)]
        with m.Elif(replaying):
            m.d.sync += slot.eq(slot + 1)
            with m.If(slot == length):
                m.d.sync += replaying.eq(0)
        m.d.comb += self.read.addr.eq(slot)
        read_write = Signal()
        read_commit = Signal()
        m.d.sync += [
            read_write.eq(replaying & (slot != length)),
            read_commit.eq(replaying & (slot == length)),
            self.reg_we.eq(read_write | read_commit),
            self.reg_addr.eq(Mux(read_commit, protocol.commit_address, self.read.data.addr)),
            self.reg_data.eq(Mux(read_commit, 0, self.read.data.data)),
        ]
        return m


#: A packet's last byte's ``valid`` to its first write: the replay's start, the buffer's read
#: and the registered port take an edge each.
_LATENCY = 3


class RegisterBridge(wiring.Component):
    """The register bridge: a serial receiver, a packet parser that buffers a packet's writes
    while it checks them, and a replay of an accepted packet's writes into the register port.

    The parser (``PacketParser``) follows ``golden.bridge`` byte by byte, the bytes coming from
    the receiver (``UARTReceiver``: a byte's ``valid`` is ``rx_latency`` cycles after the first
    low cycle of its start bit at ``rx``; a byte with a framing error is lost, and its packet
    then fails its CRC or times out). It writes each complete write into a buffer of
    ``max_writes`` entries (block RAM on an FPGA), and checks the CRC (CRC-16 with no final
    xor). With a packet's last byte so far in cycle p, the packet is dropped at the edge ending
    cycle p + ``timeout`` if no byte has come by then: a byte in that cycle is still on time.
    The replay (``Replay``) reads an accepted packet's writes back from the buffer.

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
        self._protocol = self.protocol_for(register_map, divisor=divisor, timeout=timeout,
                                           max_writes=max_writes)
        self._divisor = divisor
        self._timeout = timeout
        super().__init__({
            "rx": In(1, init=1),
            "reg_addr": Out(register_map.addr_bits),
            "reg_data": Out(register_map.data_bits),
            "reg_we": Out(1),
            "accepted": Out(16),
            "dropped": Out(16),
        })

    @staticmethod
    def protocol_for(register_map, *, divisor, timeout, max_writes):
        """The ``golden.bridge.Protocol`` that a ``RegisterBridge`` of these parameters
        receives, the parameters checked.

        Raises
        ------
        ValueError
            If a parameter is out of its range, as the constructor, which calls it.
        """
        UARTReceiver.latency_for(divisor=divisor)      # which checks the divisor
        if not isinstance(timeout, int) or isinstance(timeout, bool) or timeout < 11 * divisor:
            raise ValueError(f"bridge timeout must be an integer of at least 11 * divisor = "
                             f"{11 * divisor} cycles, a byte and a bit, not {timeout!r}")
        protocol = Protocol(register_map.addr_bits, register_map.data_bits,
                            register_map.commit_address, max_writes)
        if max_writes + 1 >= 20 * divisor:
            raise ValueError(f"a replay of max_writes + 1 = {max_writes + 1} cycles must be "
                             f"shorter than the preamble's two byte times, 20 * divisor = "
                             f"{20 * divisor} cycles")
        return protocol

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
        return UARTReceiver.latency_for(divisor=self._divisor)

    @staticmethod
    def latency_for(register_map, *, divisor, timeout, max_writes):
        """The ``latency`` of a ``RegisterBridge`` of these parameters, which it does not depend
        on.

        Raises
        ------
        ValueError
            As :meth:`protocol_for`, which it calls.
        """
        RegisterBridge.protocol_for(register_map, divisor=divisor, timeout=timeout,
                                    max_writes=max_writes)
        return _LATENCY

    @property
    def latency(self):
        return _LATENCY

    def elaborate(self, platform):
        m = Module()
        protocol = self._protocol
        m.submodules.receiver = receiver = UARTReceiver(divisor=self._divisor)
        m.submodules.parser = parser = PacketParser(protocol, timeout=self._timeout)
        m.submodules.buffer = buffer = Memory(shape=_entry_layout(protocol),
                                              depth=protocol.max_writes, init=[])
        m.submodules.replay = replay = Replay(protocol)
        m.d.comb += [
            receiver.rx.eq(self.rx),
            parser.valid.eq(receiver.valid),
            parser.byte.eq(receiver.data),
            replay.start.eq(parser.accept),
            replay.count.eq(parser.count),
            self.reg_addr.eq(replay.reg_addr),
            self.reg_data.eq(replay.reg_data),
            self.reg_we.eq(replay.reg_we),
        ]
        wiring.connect(m, parser.write, buffer.write_port())
        wiring.connect(m, replay.read, buffer.read_port())
        for counter, event in ((self.accepted, parser.accept), (self.dropped, parser.drop)):
            with m.If(event & (counter != 0xFFFF)):
                m.d.sync += counter.eq(counter + 1)
        return m

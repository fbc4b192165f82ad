"""The register bridge's protocol: frame registers sent over a serial line, applied only whole.

Specification.

**The line.** The host sends bytes over an 8N1 serial line (a start bit, eight data bits least
significant first, a stop bit). The receiver hands each byte over in one clock cycle, the cycle
its ``valid`` is high; cycles here are those.

**A packet**, in order:

- the preamble, ``PREAMBLE`` = 0x55 0xC3;
- the count n, one byte, 1 to ``max_writes``;
- n writes, each ``addr_bytes`` = ceil(addr_bits / 8) bytes of register address, then
  ``data_bytes`` = ceil(data_bits / 8) bytes of data, both little-endian; the data is the
  register's two's-complement low bits (``sim.host.registers.register_writes``); data bits
  above ``data_bits`` are ignored, the port has no room for them;
- the CRC-16/CCITT-FALSE (``crc16``) of the count and the writes, high byte first.

A packet's length is fixed by its count: it ends with its CRC's second byte.

**Receiving.** Outside a packet, bytes are skipped until a preamble: a 0x55 followed by 0xC3
(in a run of 0x55, the last one counts). The byte after the preamble is the count. A packet is
dropped, counted once, and none of its writes applied, when:

- its count is 0 or more than ``max_writes``: dropped at the count, and the bytes after it
  are skipped as outside a packet;
- its CRC differs from its count's and writes', or one of its write addresses is at or beyond
  ``commit_address``: dropped at its last byte;
- it is cut short: a byte comes more than ``timeout`` cycles after the byte before it (the
  difference of their cycles exceeds ``timeout``), the earlier one being the preamble's 0xC3 or
  a later byte of the packet. The packet is dropped, and the late byte is examined as outside a
  packet: it may begin a preamble. The stream is taken to end in a silence longer than
  ``timeout``, so a packet unfinished at its end is dropped. The same rule holds between the
  preamble's bytes: a 0x55 more than ``timeout`` cycles before the 0xC3 begins no packet, and
  nothing is dropped.

A packet that is not dropped is accepted: its writes are applied to the register port in
order, then a write to ``commit_address`` commits them (``golden.frames``), and no other write
comes between them. (``hdl.bridge.RegisterBridge`` gives the cycles.)
"""

import numbers
from dataclasses import dataclass


__all__ = ["PREAMBLE", "CRC_POLY", "CRC_INIT", "Protocol", "crc16", "packet", "parse"]


#: The two bytes that begin every packet.
PREAMBLE = bytes([0x55, 0xC3])

CRC_POLY = 0x1021
CRC_INIT = 0xFFFF


def crc16(data, crc=CRC_INIT):
    """The CRC-16/CCITT-FALSE of the bytes ``data``: polynomial 0x1021, register initially
    ``crc`` (0xFFFF), each byte's bits most significant first into the register's top, no
    reflection and no final xor."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY if crc & 0x8000 else crc << 1) & 0xFFFF
    return crc


def _check_int(name, value, lo, hi):
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or \
            not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], not {value!r}")


@dataclass(frozen=True)
class Protocol:
    """The packet format for one register port.

    Parameters
    ----------
    addr_bits, data_bits : int
        Widths of the register port's address and data.
    commit_address : int
        The address whose write commits the shadow bank; writes below it are registers.
    max_writes : int
        The most writes a packet may hold, at most 255 (the count is one byte).

    Raises
    ------
    ValueError
        If a width is not a positive integer, ``commit_address`` is not in
        [1, 2**addr_bits - 1], or ``max_writes`` not in [1, 255].
    """
    addr_bits: int
    data_bits: int
    commit_address: int
    max_writes: int

    def __post_init__(self):
        for name in ("addr_bits", "data_bits"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be a positive integer, not {value!r}")
        _check_int("commit_address", self.commit_address, 1, (1 << self.addr_bits) - 1)
        _check_int("max_writes", self.max_writes, 1, 255)

    @property
    def addr_bytes(self):
        return (self.addr_bits + 7) // 8

    @property
    def data_bytes(self):
        return (self.data_bits + 7) // 8

    @property
    def write_bytes(self):
        """Bytes per write: its address's and its data's."""
        return self.addr_bytes + self.data_bytes

    def packet_bytes(self, n):
        """The length of a packet of ``n`` writes, preamble and CRC included."""
        return len(PREAMBLE) + 1 + n * self.write_bytes + 2


def packet(protocol, writes):
    """The bytes of a packet of ``writes`` [(address, data)], the host's encoder.

    Raises
    ------
    ValueError
        If there are no writes or more than ``protocol.max_writes``, an address is not a
        register's (below ``protocol.commit_address``), or data is not a ``data_bits``-bit
        pattern.
    """
    writes = list(writes)
    if not 1 <= len(writes) <= protocol.max_writes:
        raise ValueError(f"a packet holds 1 to {protocol.max_writes} writes, not {len(writes)}")
    body = bytearray([len(writes)])
    for addr, data in writes:
        _check_int("a write's address", addr, 0, protocol.commit_address - 1)
        _check_int("a write's data", data, 0, (1 << protocol.data_bits) - 1)
        body += int(addr).to_bytes(protocol.addr_bytes, "little")
        body += int(data).to_bytes(protocol.data_bytes, "little")
    return PREAMBLE + bytes(body) + crc16(body).to_bytes(2, "big")


def _packet_writes(protocol, body):
    """The writes of a complete packet's ``body`` (count, writes, CRC), or None if it is
    dropped at its end."""
    if crc16(body[:-2]) != int.from_bytes(body[-2:], "big"):
        return None
    writes = []
    size, split = protocol.write_bytes, protocol.addr_bytes
    for start in range(1, len(body) - 2, size):
        addr = int.from_bytes(body[start:start + split], "little")
        data = int.from_bytes(body[start + split:start + size], "little")
        if addr >= protocol.commit_address:
            return None
        writes.append((addr, data & ((1 << protocol.data_bits) - 1)))
    return writes


def parse(protocol, byte_cycles, timeout):
    """The golden model of the bridge: what a stream of received bytes applies.

    Parameters
    ----------
    protocol : Protocol
    byte_cycles : iterable of (int, int)
        (cycle, byte) of each byte received, in order: the cycle its ``valid`` is high.
    timeout : int
        The longest gap, in cycles, between two bytes of a packet.

    Returns
    -------
    packets : list of list of (int, int)
        The accepted packets' writes [(address, data)], in order.
    dropped : int
        The packets dropped.

    Raises
    ------
    ValueError
        If ``timeout`` is not a positive integer, a byte is not in [0, 255], or the cycles do
        not increase.
    """
    if not isinstance(timeout, int) or isinstance(timeout, bool) or timeout < 1:
        raise ValueError(f"timeout must be a positive integer, not {timeout!r}")
    packets, dropped = [], 0
    state, body, last = "outside", bytearray(), None
    for cycle, byte in byte_cycles:
        _check_int("a byte", byte, 0, 255)
        if last is not None and cycle <= last:
            raise ValueError(f"byte cycles must increase, not {last} then {cycle}")
        if last is not None and cycle - last > timeout:
            dropped += state == "packet"
            state = "outside"
        last = cycle
        if state == "outside":
            if byte == PREAMBLE[0]:
                state = "preamble"
        elif state == "preamble":
            if byte == PREAMBLE[1]:
                state, body = "packet", bytearray()
            elif byte != PREAMBLE[0]:
                state = "outside"
        else:
            body.append(byte)
            n = body[0]
            if not 1 <= n <= protocol.max_writes:
                dropped += 1
                state = "outside"
            elif len(body) == protocol.packet_bytes(n) - len(PREAMBLE):
                writes = _packet_writes(protocol, bytes(body))
                if writes is None:
                    dropped += 1
                else:
                    packets.append(writes)
                state = "outside"
    dropped += state == "packet"
    return packets, dropped

# amaranth: UnusedElaboratable=no
# (The bridge is built in __init__, for its checks and protocol; a core only described, for its
# build key or protocol, is never elaborated.)
"""The processor behind its serial register bridge: the board's core, between the pins' clocks
and the serializers."""

from amaranth.hdl import Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .bridge import RegisterBridge


__all__ = ["SerialProcessor"]


class SerialProcessor(wiring.Component):
    """A :class:`hdl.processor.Processor` whose frame registers come over a serial line
    through a :class:`hdl.bridge.RegisterBridge`: a packet's writes and its commit reach the
    processor's write port ``bridge.latency`` cycles after the packet's last byte's ``valid``,
    as ``golden.bridge`` and the bridge specify, and a frame shows only whole committed sets.

    Parameters
    ----------
    processor : hdl.processor.Processor
    divisor, timeout, max_writes : int
        The bridge's (``hdl.bridge.RegisterBridge``).

    Members
    -------
    rx : In(1, init=1)
    run : In(1)
    out : Out(processor.out's shape)
    accepted, dropped : Out(16)
        The bridge's packet counts.
    """

    def __init__(self, processor, *, divisor, timeout, max_writes):
        self._processor = processor
        self._bridge = RegisterBridge(processor.register_map, divisor=divisor, timeout=timeout,
                                      max_writes=max_writes)
        self._serial = dict(divisor=divisor, timeout=timeout, max_writes=max_writes)
        super().__init__({
            "rx": In(1, init=1),
            "run": In(1),
            "out": Out(processor.out.shape()),
            "accepted": Out(16),
            "dropped": Out(16),
        })

    @property
    def processor(self):
        return self._processor

    @property
    def bridge(self):
        return self._bridge

    @property
    def parameters(self):
        return {**self._processor.parameters, "serial": dict(self._serial)}

    # What a simulator backend asks of the processor it runs.
    @property
    def formats(self):
        return self._processor.formats

    @property
    def register_map(self):
        return self._processor.register_map

    @property
    def latency(self):
        return self._processor.latency

    @property
    def texture(self):
        return self._processor.texture

    @property
    def video_latency(self):
        return self._processor.video_latency

    def elaborate(self, platform):
        m = Module()
        m.submodules.bridge = bridge = self._bridge
        m.submodules.processor = processor = self._processor
        m.d.comb += [
            bridge.rx.eq(self.rx),
            processor.reg_addr.eq(bridge.reg_addr),
            processor.reg_data.eq(bridge.reg_data),
            processor.reg_we.eq(bridge.reg_we),
            processor.run.eq(self.run),
            self.out.eq(processor.out),
            self.accepted.eq(bridge.accepted),
            self.dropped.eq(bridge.dropped),
        ]
        return m

"""The processor behind its serial register bridge: the board's core, between the pins' clocks
and the serializers."""

from amaranth.hdl import Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .bridge import RegisterBridge
from .processor import ProcessorConfig
from .uart import UARTReceiver


__all__ = ["SerialConfig", "SerialProcessor"]


class SerialConfig:
    """A :class:`SerialProcessor`'s parameters and what follows from them, without building it:
    the processor's configuration, and the bridge's protocol, timeout and latency.

    It answers what a simulator backend and the host ask of a design as a
    ``hdl.processor.ProcessorConfig`` does (``formats``, ``register_map``, ``latency``,
    ``texture``, ``video_latency``, ``output_layout``, ``signature``, ``parameters``), and a
    design with ``rx`` among its ports is driven through it.

    Parameters
    ----------
    processor : hdl.processor.ProcessorConfig
    divisor, timeout, max_writes : int
        The bridge's (``hdl.bridge.RegisterBridge``).

    Raises
    ------
    ValueError
        If ``processor`` is not a ``ProcessorConfig``, or the bridge refuses a parameter.
    """

    def __init__(self, processor, *, divisor, timeout, max_writes):
        if not isinstance(processor, ProcessorConfig):
            raise ValueError(f"a serial core's processor is a ProcessorConfig, "
                             f"not {processor!r}")
        self._processor = processor
        self._serial = dict(divisor=divisor, timeout=timeout, max_writes=max_writes)
        self._protocol = RegisterBridge.protocol_for(processor.register_map, **self._serial)

    def __eq__(self, other):
        return isinstance(other, SerialConfig) and self.parameters == other.parameters

    def __hash__(self):
        return hash((self._processor, tuple(self._serial.items())))

    def __repr__(self):
        shown = ", ".join(f"{name}={value!r}" for name, value in self._serial.items())
        return f"SerialConfig({self._processor!r}, {shown})"

    @property
    def processor(self):
        return self._processor

    @property
    def serial(self):
        """The bridge's parameters: divisor, timeout and max_writes."""
        return dict(self._serial)

    @property
    def protocol(self):
        """The ``golden.bridge.Protocol`` the bridge receives, for the host's encoder."""
        return self._protocol

    @property
    def timeout(self):
        return self._serial["timeout"]

    @property
    def rx_latency(self):
        """Cycles from the first low cycle of a byte's start bit at ``rx`` to its ``valid``."""
        return UARTReceiver.latency_for(divisor=self._serial["divisor"])

    @property
    def bridge_latency(self):
        """Cycles from a packet's last byte's ``valid`` to its first write at the processor."""
        return RegisterBridge.latency_for(self._processor.register_map, **self._serial)

    @property
    def parameters(self):
        return {**self._processor.parameters, "serial": dict(self._serial)}

    @property
    def formats(self):
        return self._processor.formats

    @property
    def register_map(self):
        return self._processor.register_map

    @property
    def clocks_per_pixel(self):
        return self._processor.clocks_per_pixel

    @property
    def latency(self):
        return self._processor.latency

    @property
    def texture(self):
        return self._processor.texture

    @property
    def taps(self):
        return self._processor.taps

    @property
    def video_latency(self):
        return self._processor.video_latency

    @property
    def output_layout(self):
        return self._processor.output_layout

    @property
    def signature(self):
        """The ports of the :class:`SerialProcessor` this configuration builds."""
        return wiring.Signature({
            "rx": In(1, init=1),
            "run": In(1),
            "out": Out(self.output_layout),
            "accepted": Out(16),
            "dropped": Out(16),
        })

    def build(self):
        return SerialProcessor(self)


class SerialProcessor(wiring.Component):
    """A :class:`hdl.processor.Processor` whose frame registers come over a serial line
    through a :class:`hdl.bridge.RegisterBridge`: a packet's writes and its commit reach the
    processor's write port ``bridge_latency`` cycles after the packet's last byte's ``valid``,
    as ``golden.bridge`` and the bridge specify, and a frame shows only whole committed sets.

    Parameters
    ----------
    config : SerialConfig

    Members
    -------
    rx : In(1, init=1)
    run : In(1)
    out : Out(config.output_layout)
    accepted, dropped : Out(16)
        The bridge's packet counts.
    """

    def __init__(self, config):
        if not isinstance(config, SerialConfig):
            raise ValueError(f"a serial core is built from a SerialConfig, not {config!r}")
        self._config = config
        super().__init__(config.signature)

    @property
    def config(self):
        return self._config

    def elaborate(self, platform):
        m = Module()
        config = self._config
        m.submodules.bridge = bridge = RegisterBridge(config.register_map, **config.serial)
        m.submodules.processor = processor = config.processor.build()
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

"""The platform the hardware is elaborated for, where no board is involved."""

from dataclasses import dataclass


__all__ = ["Family"]


@dataclass(frozen=True)
class Family:
    """Stands in for an Amaranth platform when only the FPGA family matters: the out-of-context
    synthesis of ``cpproc synth`` and the simulation of the vendor-primitive netlist. The
    hardware reads nothing of a platform but ``family`` (``"ecp5"``: MULT18X18D blocks with
    their registers, ``hdl.multiply``), as it would of a board's platform."""
    family: str

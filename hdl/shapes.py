"""Amaranth shapes of golden's Q formats."""

from amaranth.hdl import signed, unsigned


__all__ = ["shape_of"]


def shape_of(fmt):
    """The Amaranth shape holding the raw integers of Q format ``fmt``."""
    return signed(fmt.width) if fmt.signed else unsigned(fmt.width)

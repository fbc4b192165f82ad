"""The processor's video output as a monitor would see it: the DVI link's TMDS lanes decoded
and checked against the specification alone, and the timing and frames they carry."""

from .dvi import (CONTROL_SYMBOLS, DATA_SYMBOLS, DISPARITY_BOUND, DecodeError, Decoded,
                  VideoTiming, decode, frames, recover_timing)


__all__ = ["CONTROL_SYMBOLS", "DATA_SYMBOLS", "DISPARITY_BOUND", "DecodeError", "Decoded",
           "decode", "VideoTiming", "recover_timing", "frames"]

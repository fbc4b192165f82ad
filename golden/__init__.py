"""The specification of the processor: scenes, fixed-point formats, the float reference and the
bit-exact integer model."""

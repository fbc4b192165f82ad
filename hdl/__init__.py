"""The processor in Amaranth HDL, parameterized by golden.formats.Formats."""

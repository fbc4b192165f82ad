"""The FPGA flow: synthesis, placement and routing with the YoWASP tools, and the sweep over
targets, forms and formats that writes docs/synthesis.md."""

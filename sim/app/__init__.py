"""The ``cpproc`` command-line application, on top of the simulation library and the FPGA
flow: its commands, the pictures it draws, the fly-through and the terminal's progress bar."""

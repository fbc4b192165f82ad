"""Everything around the hardware and its specification: the host driver (``host``), the
simulation library (``simulation``), the FPGA flow (``fpga``), the ``cpproc`` command
(``app``) and the generated documents (``reports``), with ``machine``, the description of the
machine a measurement ran on. Each depends only on those before it, ``app`` and ``reports``
excepted, which use the others."""

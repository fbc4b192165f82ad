"""Simulation, comparison against the golden model, reports and the cpproc command."""

"""Symbolic derivation of the helicopter model (SymPy). Not imported by the numeric runtime."""

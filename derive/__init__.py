"""Symbolic derivations (SymPy/CasADi) and the C emitter of the toolchain."""

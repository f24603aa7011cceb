"""Generic planar multibody path: description files -> SymPy dynamics."""

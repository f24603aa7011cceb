"""C backend: printer (scalar type aware), function model, template rendering."""
from .cprinter import Precision, PRECISIONS, CPrinter
from .cfunction import Arg, CAbs, CFunction, build_function, finite_condition
from .render import EmittedFile, render_template, write_atomic

__all__ = ["Precision", "PRECISIONS", "CPrinter", "Arg", "CAbs", "CFunction", "build_function", "finite_condition",
           "EmittedFile", "render_template", "write_atomic"]

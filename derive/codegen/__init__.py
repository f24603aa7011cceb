"""C backend: printer (scalar type aware), function model, template rendering."""
from .cprinter import Precision, PRECISIONS, CPrinter
from .cfunction import Arg, CFunction, build_function
from .render import EmittedFile, render_template, write_atomic

__all__ = ["Precision", "PRECISIONS", "CPrinter", "Arg", "CFunction", "build_function",
           "EmittedFile", "render_template", "write_atomic"]

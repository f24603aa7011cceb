"""Load a planar robot's host library (build/<precision>/lib<name>.so) with cffi.

The cdef is the generated headers themselves, with comments and preprocessor
lines removed, so it cannot drift from the C.  ``call`` wraps a function with
numpy in and out (arrays sized from the prototype).
"""
from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import cffi
import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _prototypes(header: Path) -> str:
    text = re.sub(r"/\*.*?\*/", "", header.read_text(), flags=re.S)
    return "\n".join(line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#"))


def _defines(header: Path) -> dict[str, str]:
    return dict(re.findall(r"^#define (\w+) (\S+)", header.read_text(), flags=re.M))


class Lib:
    def __init__(self, name: str, precision: str, headers: list[str], lib: str | None = None,
                 folder: Path | None = None, build: Path | None = None):
        folder = folder or ROOT / "generated" / precision / name
        self.ffi = cffi.FFI()
        ctype = "double" if precision == "double" else "float"
        self.dtype = np.float64 if precision == "double" else np.float32
        self.ffi.cdef(f"typedef {ctype} ipc_real_t;\n" + "\n".join(_prototypes(folder / h) for h in headers))
        self.lib = self.ffi.dlopen(str((build or ROOT / "build" / precision) / f"lib{lib or name}.so"))
        self.defines = {}
        for h in headers:
            self.defines.update(_defines(folder / h))
        self.ctype = ctype
        self._protos_text = "\n".join(_prototypes(folder / h) for h in headers)

    def call(self, fname: str, *args):
        """Call fname with inputs ``args`` (scalars or arrays); returns (outputs..., status or None)."""
        f = getattr(self.lib, fname)
        t = self.ffi.typeof(f)
        cargs, outs = [], []
        for k, at in enumerate(t.args):
            if k < len(args):
                a = args[k]
                if at.kind == "pointer":
                    cargs.append(self.ffi.new(f"ipc_real_t[{len(a)}]", [float(x) for x in a]))
                else:
                    cargs.append(float(a))
            else:
                size = self._size(fname, k)
                buf = self.ffi.new(f"ipc_real_t[{size}]")
                cargs.append(buf)
                outs.append((buf, size))
        r = f(*cargs)
        res = [np.array([b[i] for i in range(s)], dtype=np.float64) for b, s in outs]
        res = [x[0] if s == 1 else x for x, (_, s) in zip(res, outs)]
        return (*res, r) if t.result.kind == "primitive" and t.result.cname != "void" else tuple(res)

    def _size(self, fname, k):
        proto = re.search(rf"\b{fname}\((.*?)\);", self._protos_text, flags=re.S).group(1)
        arg = proto.split(",")[k]
        m = re.search(r"\[(\d+)\]", arg)
        return int(m.group(1)) if m else 1


@lru_cache(maxsize=None)
def load(name: str, precision: str, headers: tuple[str, ...], lib: str | None = None,
         folder: str | None = None, build: str | None = None) -> Lib:
    return Lib(name, precision, list(headers), lib, Path(folder) if folder else None, Path(build) if build else None)


def biped_full(precision: str = "double") -> Lib:
    return load("biped_full", precision, ("biped_full_constants.h", "biped_full.h", "biped_full_model.h"))

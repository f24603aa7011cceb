"""Command line: derive and emit C into generated/.

    python -m derive.generate [--params DIR] [--out DIR] [--module wip ...]

Modules: common (ipc_real.h), wip, biped, biped_full (the seven-link full
model), robots (every other robot description params/<name>.toml).

All texts are rendered in memory first; only if every module succeeds are
the files written (each atomically), so a bad parameter file leaves
generated/ untouched.  Exit 2 with a one-line message on bad input.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .codegen import PRECISIONS, EmittedFile, render_template, write_atomic
from .params import ParamError, file_hash


MATH = [("SIN", "sin"), ("COS", "cos"), ("TAN", "tan"), ("FABS", "fabs"), ("SQRT", "sqrt"),
        ("FLOOR", "floor"), ("EXP", "exp"), ("SINH", "sinh"), ("COSH", "cosh"), ("ATAN2", "atan2"),
        ("FMIN", "fmin"), ("FMAX", "fmax")]


def _common(params_dir: Path):
    """generated/<precision>/ipc_real.h: the scalar type shared by all modules."""
    for precision in PRECISIONS.values():
        yield EmittedFile(f"{precision.name}/ipc_real.h", "common/ipc_real.h.jinja",
                          {"precision": precision, "source": "derive/codegen/cprinter.py", "math": MATH}), None


def _wip(params_dir: Path):
    from .wip import emit as wip_emit, params as wip_params
    path = params_dir / "wip.toml"
    params = wip_params.load(path)
    for precision in PRECISIONS.values():
        for f in wip_emit.files(params, precision):
            yield f, path


def _biped(params_dir: Path):
    from .biped import emit as biped_emit
    yield from biped_emit.generate_files(params_dir)


def _biped_full(params_dir: Path):
    from .biped import emit_full
    yield from emit_full.generate_files(params_dir)


# Descriptions that a robot-specific module emits (with its generic functions).
SPECIFIC = {"biped_full.toml": "biped_full", "wip.toml": "wip"}


def _robots(params_dir: Path):
    """Every other robot description in the parameter folder (a TOML file with a [robot]
    table, named after its robot.name): the generic planar functions, nothing else."""
    from .mechanics import description, emit as mech_emit
    from .params import read_toml
    for path in sorted(Path(params_dir).glob("*.toml")):
        if path.name in SPECIFIC or "robot" not in read_toml(path):
            continue
        desc = description.load(path)
        if desc.name != path.stem:
            raise ParamError(f"{path}: key 'robot.name': value {desc.name!r} is not allowed; "
                             f"allowed: the file's name, {path.stem!r}")
        for precision in PRECISIONS.values():
            for f in mech_emit.files(desc, precision):
                yield f, path


MODULES = {"common": _common, "wip": _wip, "biped": _biped, "biped_full": _biped_full, "robots": _robots}


def write_texts(texts: dict, out: Path) -> int:
    """Write every rendered file (each atomically: temporary file, then rename) and say so; exit status 0.
    Called only after every file rendered, so a bad input leaves the output folder untouched."""
    for path, text in sorted(texts.items()):
        write_atomic(path, text)
    print(f"generated {len(texts)} files into {out}/")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive.generate", description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=Path("params"), help="folder of the parameter files")
    ap.add_argument("--out", type=Path, default=Path("generated"), help="output folder")
    ap.add_argument("--module", action="append", choices=sorted(MODULES),
                    help="module(s) to emit (default: all)")
    args = ap.parse_args(argv)
    texts: dict[Path, str] = {}
    try:
        for name in args.module or sorted(MODULES):
            for f, path in MODULES[name](args.params):
                ctx = {"params_file": f"params/{path.name}" if path else "none",
                       "params_hash": file_hash(path) if path else "-", **f.context}
                texts[args.out / f.relpath] = render_template(f.template, **ctx)
    except ParamError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return write_texts(texts, args.out)


if __name__ == "__main__":
    sys.exit(main())

"""invpend-generate: C for a planar robot of your own, from its description file.

    invpend-generate ROBOT.toml --out DIR [--precision double|float|both]
                     [--parameters folded|runtime] [--ignore-section NAME ...]

writes DIR/<precision>/ipc_real.h and DIR/<precision>/<name>/<name>.{h,c}
(<name> = robot.name of the file): kinematics, M, h, inverse and forward
dynamics, energy, momentum, linearization, and for a floating base the
ground reaction (docs/mechanics.md).  ``--parameters runtime`` keeps every
physical parameter of the file (masses, CoMs, inertias, points, lengths,
joint origins, damping, transmissions, gravity) as a field of a struct
``<name>_params_t`` passed to each function (``<NAME>_PARAMS_DEFAULT``
initializes it with the file's values); ``folded`` (default) folds them in.

``--ignore-section NAME`` (repeatable) skips a top-level table that another
tool reads from the same file, e.g. ``--ignore-section control`` ... for
params/wip.toml, whose control, sensor, motor, case tables are the WIP
module's; any other unknown table stays an error.

The file gets the same checks and one-line errors as the repository's own
robots (file, key, value, what is allowed; exit 2); nothing is written then,
and what is written is written atomically.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .codegen import PRECISIONS, render_template
from .params import ParamError, file_hash


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="invpend-generate", description=__doc__.splitlines()[0])
    ap.add_argument("description", type=Path, help="robot description (TOML, docs/mechanics.md)")
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--precision", choices=["double", "float", "both"], default="both")
    ap.add_argument("--parameters", choices=["folded", "runtime"], default="folded",
                    help="fold the physical parameters into the C, or pass them at run time")
    ap.add_argument("--ignore-section", action="append", default=[], metavar="NAME",
                    help="a top-level table of the file that is not part of the description (repeatable)")
    args = ap.parse_args(argv)
    from . import generate
    from .mechanics import description, emit as mech_emit
    precisions = [p for n, p in PRECISIONS.items() if args.precision in (n, "both")]
    texts: dict[Path, str] = {}
    try:
        desc = description.load(args.description, ignore=tuple(args.ignore_section))
        ctx0 = {"params_file": args.description.name, "params_hash": file_hash(args.description)}
        for precision in precisions:
            texts[args.out / precision.name / "ipc_real.h"] = render_template(
                "common/ipc_real.h.jinja", precision=precision, source="derive/codegen/cprinter.py",
                math=generate.MATH, params_file="none", params_hash="-")
            for f in mech_emit.files(desc, precision, runtime=args.parameters == "runtime"):
                texts[args.out / f.relpath] = render_template(f.template, **{**ctx0, **f.context})
    except ParamError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return generate.write_texts(texts, args.out)


if __name__ == "__main__":
    sys.exit(main())

"""Jinja2 rendering of templates/ and atomic writes into generated/."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from dataclasses import dataclass

import jinja2

TEMPLATES = Path(__file__).resolve().parents[2] / "templates"


@dataclass
class EmittedFile:
    """One file to write: path under generated/, template, template context."""
    relpath: str
    template: str
    context: dict


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def render_template(name: str, **context) -> str:
    text = environment().get_template(name).render(template=name, **context)
    # One newline at the end, no trailing blanks: byte-stable output.
    return "\n".join(line.rstrip() for line in text.splitlines()).rstrip("\n") + "\n"


def write_atomic(path: Path, text: str) -> None:
    """Write via a temporary file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise

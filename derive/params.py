"""Parameter files: TOML in SI units, checked against a schema.

A schema maps ``section.key`` to a :class:`Key` (unit, description, allowed
range).  Any problem -- missing key, unknown key, wrong type, NaN, value out of
range -- raises :class:`ParamError` whose message names the file, the key, the
value and what is allowed, in one line.
"""
from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any


class ParamError(ValueError):
    """A parameter file that cannot be used (one-line message)."""


# Every number of every parameter file is 0 or has a magnitude in [REAL_MIN, REAL_MAX] (session 9, hostile
# input): the SI values of these robots lie far inside (1e-6 .. 1e4), and outside it the derived constants
# overflow or underflow (float precision first) or the derivations fail instead of naming the key.
REAL_MIN, REAL_MAX = 1e-12, 1e9


@dataclass(frozen=True)
class Key:
    unit: str
    doc: str
    kind: str = "real"          # "real", "int", "str" or "table"
    minimum: float | None = None
    exclusive_min: bool = False  # minimum itself not allowed (strictly positive)
    maximum: float | None = None

    def allowed(self) -> str:
        what = {"real": "a finite number", "int": "an integer", "str": "a string", "table": "a table"}[self.kind]
        if self.minimum is not None:
            what += f" {'>' if self.exclusive_min else '>='} {self.minimum:g}"
        if self.maximum is not None:
            what += f" and <= {self.maximum:g}"
        return what + (f" [{self.unit}]" if self.unit else "")


def positive(unit: str, doc: str, **kw) -> Key:
    return Key(unit, doc, minimum=0.0, exclusive_min=True, **kw)


def nonnegative(unit: str, doc: str, **kw) -> Key:
    return Key(unit, doc, minimum=0.0, **kw)


def check_value(path: Path, name: str, key: Key, value: Any) -> Any:
    def fail(reason: str) -> ParamError:
        return ParamError(f"{path}: key '{name}': value {value!r} {reason}; allowed: {key.allowed()}")

    if key.kind in ("str", "table"):
        if not isinstance(value, str if key.kind == "str" else dict):
            raise fail("has the wrong type")
        return dict(value) if key.kind == "table" else value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail("has the wrong type")
    if key.kind == "int" and not isinstance(value, int):
        raise fail("is not an integer")
    if isinstance(value, float) and not math.isfinite(value):
        raise fail("is not finite")
    if key.minimum is not None:
        if value < key.minimum or (key.exclusive_min and value == key.minimum):
            raise fail("is out of range")
    if key.maximum is not None and value > key.maximum:
        raise fail("is out of range")
    if value != 0 and not REAL_MIN <= abs(value) <= REAL_MAX:
        raise ParamError(f"{path}: key '{name}': value {value!r} is out of range; allowed: {key.allowed()}, "
                         f"and 0 or {REAL_MIN:g} <= |value| <= {REAL_MAX:g} for every number of a parameter file")
    return int(value) if key.kind == "int" else float(value)


def check_table(path: Path, prefix: str, table: Any, schema: dict[str, Key]) -> dict[str, Any]:
    """Check one TOML table against ``schema`` (keys without the prefix)."""
    if not isinstance(table, dict):
        raise ParamError(f"{path}: key '{prefix}': value {table!r} has the wrong type; allowed: a table")
    out: dict[str, Any] = {}
    for name in table:
        if name not in schema:
            raise ParamError(
                f"{path}: key '{prefix}.{name}': unknown key; allowed keys: {', '.join(sorted(schema))}")
    for name, key in schema.items():
        if name not in table:
            raise ParamError(f"{path}: key '{prefix}.{name}': missing; expected {key.allowed()} ({key.doc})")
        out[name] = check_value(path, f"{prefix}.{name}", key, table[name])
    return out


def check_sections(path: Path, data: dict, schema: dict[str, dict[str, Key]],
                   extra: tuple[str, ...] = ()) -> dict[str, dict[str, Any]]:
    """Check every section of ``schema`` in ``data``; ``extra`` names sections the caller checks."""
    for name in data:
        if name not in schema and name not in extra:
            raise ParamError(f"{path}: key '{name}': unknown section; allowed: "
                             f"{', '.join(sorted([*schema, *extra]))}")
    sections = {}
    for sec, sec_schema in schema.items():
        if sec not in data:
            raise ParamError(f"{path}: key '{sec}': missing section")
        sections[sec] = check_table(path, sec, data[sec], sec_schema)
    return sections


def read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ParamError(f"{path}: no such parameter file") from None
    except tomllib.TOMLDecodeError as e:
        raise ParamError(f"{path}: not valid TOML: {e}") from None
    except UnicodeDecodeError as e:
        data = Path(path).read_bytes()
        line = data[:e.start].count(b"\n") + 1
        raise ParamError(f"{path}: line {line}: byte 0x{data[e.start]:02x} is not UTF-8; "
                         f"allowed: a UTF-8 text file (TOML)") from None
    except OSError as e:
        raise ParamError(f"{path}: cannot be read ({e.strerror}); allowed: a readable TOML file") from None


def file_hash(path: Path) -> str:
    """Short SHA-256 of a parameter file, stamped into generated files."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]

"""Hostile parameter files (session 9): EVERY params/*.toml, every key, hostile values.

Each numeric entry of every file in turn gets NaN, +-inf, a huge (1e300, 1e10) and a tiny (1e-300) value and a
string; every string entry a number; every mass a negative value; every positive number its negative (an error
or a sign the schema allows); every entry is removed in turn; each file also
gets an unknown key, a non-UTF-8 byte, no content and broken TOML.  The file's own loader (the checks the
generator and the gait tool run before any derivation) must answer a bad value with a ParamError whose one line
names the file, the key, the value and what is allowed -- never another exception; a removed entry is either
such an error or an optional key.  Then the command lines themselves (python -m derive.generate, python -m
derive.biped.gait) on one bad file each: exit 2, one line, the output folder untouched (nothing half-written).
In-process and without derivations: a few seconds for the whole matrix.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from derive.params import REAL_MAX, REAL_MIN, ParamError
from verify.tests.conftest import ROOT, assert_generation_rejected, tree_hash

FILES = sorted(p.name for p in (ROOT / "params").glob("*.toml"))
BAD_NUMBERS = (math.nan, math.inf, -math.inf, 1e300, 10 * REAL_MAX, 1e-300, REAL_MIN / 10, "hostile")


def loader(name: str):
    """The checks a file goes through before anything is derived from it."""
    from derive.biped import gait, params as biped_params
    from derive.mechanics import description
    from derive.wip import params as wip_params
    if name == "wip.toml":
        return wip_params.load
    if name == "biped.toml":
        return biped_params.load
    if name == "biped_gait.toml":
        return lambda p: gait.load(p, p.parent / "biped.toml", p.parent / "biped_full.toml")
    return lambda p: description.load(p, check_regular=False)


def test_every_params_file_has_a_loader():
    """A new params file joins this matrix by itself: it must be a robot description or have a loader here."""
    assert {"wip.toml", "biped.toml", "biped_full.toml", "biped_gait.toml", "dpcart.toml"} <= set(FILES)
    for name in FILES:
        data = tomllib.loads((ROOT / "params" / name).read_text())
        assert name in ("wip.toml", "biped.toml", "biped_gait.toml") or "robot" in data, name


# --- a small TOML writer (the files hold tables, arrays of tables, scalars, arrays and inline tables) ---------
def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else "inf" if v == math.inf else "-inf" if v == -math.inf else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return "{" + ", ".join(f"{k} = {_fmt(x)}" for k, x in v.items()) + "}"


def _tables(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dump(d: dict, prefix: str = "") -> str:
    out = [f"{k} = {_fmt(v)}" for k, v in d.items() if not isinstance(v, dict) and not _tables(v)]
    for k, v in d.items():
        name = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out += [f"\n[{name}]", dump(v, name)]
        elif _tables(v):
            for x in v:
                out += [f"\n[[{name}]]", dump(x, name)]
    return "\n".join(out)


def leaves(d, path=()):
    """(path, value) of every entry; the elements of a list of numbers too."""
    for k, v in d.items():
        if isinstance(v, dict):
            yield from leaves(v, path + (k,))
        elif _tables(v):
            for i, x in enumerate(v):
                yield from leaves(x, path + (k, i))
        else:
            yield path + (k,), v
            if isinstance(v, list):
                for i, x in enumerate(v):
                    if isinstance(x, (int, float)) and not isinstance(x, bool):
                        yield path + (k, i), x


def mutated(d: dict, path, value=None, delete=False) -> dict:
    d = json.loads(json.dumps(d, allow_nan=True))
    node = d
    for p in path[:-1]:
        node = node[p]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


def setup_folder(tmp_path: Path, name: str, text) -> Path:
    folder = tmp_path / "params"
    folder.mkdir(exist_ok=True)
    for f in FILES:
        (folder / f).write_bytes((ROOT / "params" / f).read_bytes())
    (folder / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    return folder / name


def rejected(fn, path: Path) -> str:
    """The one-line ParamError of loading path (any other exception fails the test)."""
    with pytest.raises(ParamError) as e:
        fn(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg, msg
    return msg


def _leaf_name(path) -> str:
    return next(str(p) for p in reversed(path) if not isinstance(p, int))


@pytest.mark.parametrize("name", FILES)
def test_writer_round_trip_and_the_good_file_loads(tmp_path, name):
    d = tomllib.loads((ROOT / "params" / name).read_text())
    assert tomllib.loads(dump(d)) == d
    loader(name)(setup_folder(tmp_path, name, dump(d)))


@pytest.mark.parametrize("name", FILES)
def test_hostile_values_are_named(tmp_path, name):
    """Every numeric entry x each hostile number, every string entry a number, every mass negative: one line
    naming file, key, value and what is allowed."""
    d = tomllib.loads((ROOT / "params" / name).read_text())
    load = loader(name)
    n = 0
    for path, v in leaves(d):
        if isinstance(v, bool):
            bads = ("yes",)
        elif isinstance(v, (int, float)):
            bads = BAD_NUMBERS + ((-1.0,) if "mass" in _leaf_name(path) or _leaf_name(path).startswith("m_") else ())
        elif isinstance(v, str):
            bads = (3,)
        else:
            continue
        for bad in bads:
            msg = rejected(load, setup_folder(tmp_path, name, dump(mutated(d, path, bad))))
            where = f"{'.'.join(map(str, path))} <- {bad!r}: {msg}"
            assert _leaf_name(path) in msg.split(": value")[0] and "key '" in msg, where
            assert (repr(bad) in msg or _fmt(bad) in msg or str(bad) in msg) and "allowed" in msg, where
            n += 1
    assert n >= 50, n


@pytest.mark.parametrize("name", FILES)
def test_removed_entries_are_named_or_optional(tmp_path, name):
    """Each entry removed in turn: a one-line ParamError naming the key, or the entry is optional (the file loads);
    never another exception."""
    d = tomllib.loads((ROOT / "params" / name).read_text())
    load = loader(name)
    missing = 0
    for path, _ in list(leaves(d)):
        if isinstance(path[-1], int):
            continue
        p = setup_folder(tmp_path, name, dump(mutated(d, path, delete=True)))
        try:
            load(p)
        except ParamError as e:
            msg = str(e)
            assert "\n" not in msg and str(p) in msg and "key '" in msg, msg
            missing += 1
    assert missing >= 5, missing


@pytest.mark.parametrize("name", FILES)
def test_negated_entries_are_named_or_allowed(tmp_path, name):
    """Every positive number negated in turn (a negative where a positive is required): a one-line ParamError
    naming the key and the value, or a sign the schema allows; never another exception."""
    d = tomllib.loads((ROOT / "params" / name).read_text())
    load = loader(name)
    refused = 0
    for path, v in list(leaves(d)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            continue
        p = setup_folder(tmp_path, name, dump(mutated(d, path, -v)))
        try:
            load(p)
        except ParamError as e:
            msg = str(e)
            assert "\n" not in msg and str(p) in msg and _leaf_name(path) in msg and repr(-v) in msg, msg
            refused += 1
    assert refused >= 3, refused


@pytest.mark.parametrize("name", FILES)
def test_broken_files_are_named(tmp_path, name):
    text = (ROOT / "params" / name).read_text()
    load = loader(name)
    msg = rejected(load, setup_folder(tmp_path, name, text.replace("\n[", "\nzz_hostile_key = 1\n[", 1)))
    assert "zz_hostile_key" in msg and "allowed" in msg
    msg = rejected(load, setup_folder(tmp_path, name, text.encode().replace(b"\n", b"\n# \xff\xfe\n", 3)))
    assert "line 2" in msg and "0xff" in msg and "UTF-8" in msg and "allowed" in msg
    rejected(load, setup_folder(tmp_path, name, ""))
    assert "not valid TOML" in rejected(load, setup_folder(tmp_path, name, text + "\n[[[\n"))


@pytest.mark.parametrize("name", [f for f in FILES if f != "biped_gait.toml"])
def test_generator_exits_2_nothing_written(tmp_path, name):
    """python -m derive.generate on a NaN and on a non-UTF-8 byte of each file: exit 2, one line naming the
    file, the output folder untouched."""
    d = tomllib.loads((ROOT / "params" / name).read_text())
    path, _ = next((p, v) for p, v in leaves(d) if isinstance(v, float))
    files = {f: (ROOT / "params" / f).read_text() for f in FILES}
    files[name] = dump(mutated(d, path, math.nan))
    (tmp_path / "nan").mkdir()
    module = {"wip.toml": "wip", "biped.toml": "biped", "biped_full.toml": "biped_full"}.get(name, "robots")
    assert_generation_rejected(tmp_path / "nan", files, name, None, "is not finite", (module,))
    (tmp_path / "utf").mkdir()
    folder = tmp_path / "utf" / "params"
    folder.mkdir()
    for f in FILES:
        (folder / f).write_bytes((ROOT / "params" / f).read_bytes())
    (folder / name).write_bytes((ROOT / "params" / name).read_bytes().replace(b"\n", b"\n# \xff\n", 1))
    out = tmp_path / "utf" / "generated"
    out.mkdir()
    (out / "sentinel.txt").write_text("untouched\n")
    before = tree_hash(out)
    r = subprocess.run([sys.executable, "-m", "derive.generate", "--params", str(folder), "--out", str(out),
                        "--module", module], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "UTF-8" in r.stderr, r.stderr
    assert tree_hash(out) == before and sorted(p.name for p in out.iterdir()) == ["sentinel.txt"]


def test_gait_tool_exits_2_nothing_written(tmp_path):
    d = tomllib.loads((ROOT / "params" / "biped_gait.toml").read_text())
    path, _ = next((p, v) for p, v in leaves(d) if isinstance(v, float))
    bad = setup_folder(tmp_path, "biped_gait.toml", dump(mutated(d, path, math.inf)))
    out = tmp_path / "gait"
    out.mkdir()
    (out / "sentinel.txt").write_text("untouched\n")
    before = tree_hash(out)
    r = subprocess.run([sys.executable, "-m", "derive.biped.gait", "--params", str(bad), "--biped",
                        str(bad.parent / "biped.toml"), "--full", str(bad.parent / "biped_full.toml"), "--out", str(out)],
                       cwd=ROOT, capture_output=True, text=True)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and str(bad) in lines[0] and "inf" in lines[0], r.stderr
    assert tree_hash(out) == before and sorted(p.name for p in out.iterdir()) == ["sentinel.txt"]



@pytest.mark.parametrize("foot", [0, 1])
def test_full_model_without_a_sole_point_is_named(tmp_path, foot):
    """A foot's sole point is optional in a description but the biped full model needs it (its
    simple-model constants measure h from the sole): the generator names the key, exits 2, writes nothing."""
    files = {f: (ROOT / "params" / f).read_text() for f in FILES}
    d = tomllib.loads(files["biped_full.toml"])
    body = next(b for b in d["body"] if b["name"] == f"foot_{foot}")
    del body["points"]["sole"]
    files["biped_full.toml"] = dump(d)
    assert_generation_rejected(tmp_path, files, "biped_full.toml", f"body.foot_{foot}.points.sole", "missing",
                               ("biped_full",))

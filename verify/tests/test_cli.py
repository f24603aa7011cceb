"""The console entry point (invpend-generate, derive/cli.py): a robot outside the repository
gets its C in a folder of its own, in both precisions and both parameter modes, with the
same checks and one-line errors; the run-time-parameter C with the default parameters
equals the folded C."""
from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import pytest

from verify.clib import planar as cplanar
from verify.reference import dpcart_textbook as tb
from verify.tests.conftest import ROOT, tree_hash

WARN = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wdouble-promotion", "-Werror"]


def run(args, cwd):
    exe = shutil.which("invpend-generate", path=str(ROOT / ".venv" / "bin"))
    cmd = [exe] if exe else [sys.executable, "-m", "derive.cli"]
    return subprocess.run(cmd + args, cwd=cwd, capture_output=True, text=True)


def test_console_script_is_installed():
    assert (ROOT / ".venv" / "bin" / "invpend-generate").exists()


@pytest.fixture(scope="module")
def user_robot(tmp_path_factory):
    """A user's folder, outside the repository, with a renamed copy of the third robot."""
    d = tmp_path_factory.mktemp("user")
    (d / "mycart.toml").write_text((ROOT / "params" / "dpcart.toml").read_text().replace('"dpcart"', '"mycart"'))
    return d


@pytest.mark.parametrize("mode", ["folded", "runtime"])
def test_generates_compilable_c_into_a_user_folder(user_robot, mode):
    out = user_robot / f"out_{mode}"
    r = run(["mycart.toml", "--out", str(out), "--parameters", mode], user_robot)
    assert r.returncode == 0, r.stderr
    for precision in ("double", "float"):
        src = out / precision / "mycart" / "mycart.c"
        assert src.exists() and (out / precision / "ipc_real.h").exists()
        for cc in ("gcc", "clang"):
            lib = out / precision / f"libmycart_{cc}.so"
            subprocess.run([cc, *WARN, "-O2", "-fPIC", "-shared", str(src), "-lm", "-o", str(lib)], check=True)
        shutil.copy(out / precision / "libmycart_gcc.so", out / precision / "libmycart.so")


def test_runtime_parameters_equal_folded(user_robot):
    """Both modes, double: with MYCART_PARAMS_DEFAULT the run-time C equals the folded C and the textbook."""
    folded = cplanar.load("mycart", "double", ("mycart.h",), folder=str(user_robot / "out_folded" / "double" / "mycart"),
                          build=str(user_robot / "out_folded" / "double"))
    rt_dir = user_robot / "out_runtime" / "double" / "mycart"
    header = (rt_dir / "mycart.h").read_text()
    assert "mycart_params_t" in header and "MYCART_PARAMS_DEFAULT" in header
    import cffi
    ffi = cffi.FFI()
    text = cplanar._prototypes(rt_dir / "mycart.h")
    ffi.cdef("typedef double ipc_real_t;\n" + text)
    lib = ffi.dlopen(str(user_robot / "out_runtime" / "double" / "libmycart.so"))
    init = header.split("#define MYCART_PARAMS_DEFAULT {")[1].split("}")[0]
    vals = [float(v) for v in init.split(",")]
    prm = ffi.new("mycart_params_t *")
    fields = [f for f, _ in ffi.typeof("mycart_params_t").fields]
    assert len(fields) == len(vals)
    for f, v in zip(fields, vals):
        setattr(prm, f, v)
    rng = np.random.default_rng(3)
    for _ in range(50):
        q, dq, u = rng.normal(0, 1, 3), rng.normal(0, 2, 3), rng.normal(0, 3, 2)
        dd_f, st = folded.call("mycart_forward_dynamics", q, dq, u)
        out = ffi.new("double[3]")
        assert lib.mycart_forward_dynamics(prm, ffi.new("double[3]", list(q)), ffi.new("double[3]", list(dq)),
                                           ffi.new("double[2]", list(u)), out) == 0
        dd_r = np.array(list(out))
        ref = tb.forward_dynamics(q, dq, u)
        scale = np.max(np.abs(ref))
        assert np.max(np.abs(dd_r - dd_f)) < 1e-12 * scale and np.max(np.abs(dd_r - ref)) < 1e-12 * scale
    # a changed parameter changes the dynamics as the textbook says: heavier cart
    prm.cart_mass = tb.m_c * 2
    q, dq, u = np.array([0.0, 0.2, -0.1]), np.zeros(3), np.array([1.0, 0.0])
    out = ffi.new("double[3]")
    lib.mycart_forward_dynamics(prm, ffi.new("double[3]", list(q)), ffi.new("double[3]", list(dq)),
                                ffi.new("double[2]", list(u)), out)
    old = tb.m_c
    try:
        tb.m_c = old * 2
        assert np.allclose(list(out), tb.forward_dynamics(q, dq, u), rtol=1e-12, atol=1e-12)
    finally:
        tb.m_c = old


@pytest.mark.parametrize("edit,key,reason", [
    (lambda s: s.replace("mass    = 0.5", "mass    = -0.5"), "body.link_1.mass", "out of range"),
    (lambda s: s.replace('parent  = "link_1"', 'parent  = "link_9"'), "joint.pivot_2.parent", "names no body"),
    (lambda s: s.replace('type    = "prismatic_x"', 'type    = "slider"'), "joint.rail.type", "unknown joint type"),
])
def test_bad_user_file_one_line_error_nothing_written(tmp_path, edit, key, reason):
    f = tmp_path / "mycart.toml"
    text = edit((ROOT / "params" / "dpcart.toml").read_text())
    f.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    (out / "sentinel.txt").write_text("untouched\n")
    before = tree_hash(out)
    r = run([str(f), "--out", str(out)], tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(f) in lines[0] and f"key '{key}'" in lines[0] and reason in lines[0], r.stderr
    assert tree_hash(out) == before


WIP_TABLES = ("control", "sensors", "motor", "case", "simulation", "limits", "realism", "mismatch")


def test_wip_file_through_the_console_script(tmp_path):
    """params/wip.toml is a description too: with its WIP-module tables named by --ignore-section
    the console script emits its generic C, whose mass matrix is Kimura's (20) of the independent
    reference (trace and determinant: invariant to the coordinates' order); without them the
    first foreign table is the one-line error, and a misspelt table stays an error."""
    wip = ROOT / "params" / "wip.toml"
    r = run([str(wip), "--out", str(tmp_path / "bad")], tmp_path)
    assert r.returncode == 2 and "key 'control': unknown section" in r.stderr and not (tmp_path / "bad").exists()
    ignore = [a for t in WIP_TABLES for a in ("--ignore-section", t)]
    typo = tmp_path / "typo.toml"
    typo.write_text(wip.read_text() + "\n[[bodie]]\nname = \"x\"\n")
    r = run([str(typo), "--out", str(tmp_path / "typo"), *ignore], tmp_path)
    assert r.returncode == 2 and "key 'bodie': unknown section" in r.stderr
    out = tmp_path / "out"
    r = run([str(wip), "--out", str(out), "--precision", "double", *ignore], tmp_path)
    assert r.returncode == 0, r.stderr
    src = out / "double" / "wip" / "wip.c"
    lib = out / "double" / "libwip.so"
    subprocess.run(["cc", *WARN, "-O2", "-fPIC", "-shared", str(src), "-lm", "-o", str(lib)], check=True)
    c = cplanar.load("wip", "double", ("wip.h",), folder=str(out / "double" / "wip"), build=str(out / "double"))
    from verify.reference import wip as ref
    p = ref.load_params()
    for psi in np.linspace(-0.6, 0.6, 7):
        q = np.array([psi, 0.3])     # (psi, theta_w) or (theta_w, psi): both orders are tried
        best = None
        for qq in (q, q[::-1]):
            (M,) = c.call("wip_mass_matrix", qq)
            M = np.asarray(M).reshape(2, 2)
            Mr = np.asarray(ref.mass_matrix(p, psi))
            err = max(abs(np.trace(M) - np.trace(Mr)), abs(np.linalg.det(M) - np.linalg.det(Mr)) / np.trace(Mr))
            best = err if best is None else min(best, err)
        assert best < 1e-12 * np.trace(Mr)

"""Emitted and hand-written C: strict warnings under gcc and clang, allowed
headers only, no mutable globals, float build free of double arithmetic."""
import re
import shutil
import subprocess

import pytest

from verify.tests.conftest import ROOT

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wdouble-promotion", "-Werror"]
ALLOWED_SYSTEM = {"math.h", "stdint.h", "stdbool.h", "stddef.h"}
PRECISIONS = ["double", "float"]


def sources(precision):
    gen = sorted((ROOT / "generated" / precision).rglob("*.c"))
    runtime = sorted(p for p in (ROOT / "runtime_c").rglob("*.c") if not p.name.startswith("sim_"))
    return gen, runtime


def include_flags(precision):
    dirs = [ROOT / "generated" / precision] + sorted(p for p in (ROOT / "generated" / precision).iterdir() if p.is_dir())
    dirs += sorted(p for p in (ROOT / "runtime_c").iterdir() if p.is_dir())
    return [f"-I{d}" for d in dirs]


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("precision", PRECISIONS)
def test_compiles_warning_free(compiler, precision):
    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} not installed")
    gen, runtime = sources(precision)
    assert gen, "no generated C found"
    for src in gen + runtime:
        r = subprocess.run([compiler, *STRICT, "-O2", *include_flags(precision), "-fsyntax-only", str(src)],
                           capture_output=True, text=True)
        assert r.returncode == 0, f"{compiler} {src.relative_to(ROOT)}:\n{r.stderr}"


@pytest.mark.parametrize("precision", PRECISIONS)
def test_generated_includes_only_allowed_headers(precision):
    for f in (ROOT / "generated" / precision).rglob("*.[ch]"):
        for name in re.findall(r'#include\s*<([^>]+)>', f.read_text()):
            assert name in ALLOWED_SYSTEM, f"{f.relative_to(ROOT)} includes <{name}>"
        for name in re.findall(r'#include\s*"([^"]+)"', f.read_text()):
            # Quoted includes resolve next to the file, inside its own precision folder.
            target = (f.parent / name).resolve()
            assert target.is_file(), f"{f} includes missing {name}"
            assert (ROOT / "generated" / precision) in target.parents, f"{f} includes {name} from elsewhere"


@pytest.mark.parametrize("precision", PRECISIONS)
def test_no_mutable_globals(tmp_path, precision):
    """Objects of generated/ and runtime_c/ define no writable data (.data/.bss symbols)."""
    gen, runtime = sources(precision)
    for src in gen + runtime:
        obj = tmp_path / (src.stem + ".o")
        subprocess.run(["gcc", *STRICT, "-O2", *include_flags(precision), "-c", str(src), "-o", str(obj)], check=True)
        out = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
        writable = [l for l in out.splitlines() if re.match(r"^\S*\s+[bBdDcC]\s", l)]
        assert not writable, f"{src.relative_to(ROOT)} has mutable globals: {writable}"


def test_float_build_has_no_double_literals_or_calls():
    """Every literal of the float build carries its f suffix; no double libm call."""
    double_call = re.compile(r"\b(sin|cos|tan|exp|log|sqrt|pow|fabs|floor|sinh|cosh|tanh|atan2|fmin|fmax)\(")
    literal = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][-+]?\d+)?|\d+[eE][-+]?\d+)(?![\w.])")
    for f in (ROOT / "generated" / "float").rglob("*.[ch]"):
        code = re.sub(r"/\*.*?\*/", "", f.read_text(), flags=re.S)
        code = re.sub(r"//[^\n]*", "", code)
        assert not double_call.search(code), f"{f.relative_to(ROOT)}: {double_call.search(code).group(0)}"
        bad = literal.findall(code)
        assert not bad, f"{f.relative_to(ROOT)}: unsuffixed double literals {bad[:5]}"


def test_python_is_pyflakes_clean():
    """derive/ and verify/: no unused import or variable, no undefined name."""
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "pyflakes", "derive", "verify"], cwd=ROOT, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stdout + r.stderr

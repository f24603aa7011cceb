"""wip_model_prepare rounds each derived constant once (derive/codegen/derived.py DerivedSet.compensated).

The exact value of each field is its expression in wip_model_t's header
comment (the contract: "the expressions in the raw parameters"), evaluated by
mpmath at 50 digits in the parameters as the C received them.  Correct
rounding to nearest means |c - exact| <= u |exact| (u = 2^-53 or 2^-24).  Plain
evaluation broke this (c6 = d11 d22 up to 3.3 u, c14 = c_w / d22 3.3 u).
"""
import random
import re
import subprocess
from pathlib import Path

import mpmath
import numpy as np
import pytest

from verify.clib.wip import STATUS, WipLib
from verify.reference import wip as R
from verify.tests.conftest import build_target

ROOT = Path(__file__).resolve().parents[2]
FIELDS = ("M_g", "m_w", "l_g", "r_w", "I_yy", "I_wa", "I_ra", "gamma", "c_w", "g")
UNIT = {"double": 2.0 ** -53, "float": 2.0 ** -24}


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


def _field_expressions(precision):
    h = (ROOT / "generated" / precision / "wip" / "wip_dynamics_params.h").read_text()
    block = h[h.index("} wip_model_params_t;"):h.index("} wip_model_t;")]
    found = re.findall(r"ipc_real_t (c\d+); /\*\*< (.*?) \*/", block)
    assert len(found) > 10
    return found


def _exact(expr, values, precision):
    """The C expression of a field in mpmath; its literals as the C compiler reads them."""
    def literal(m):
        v = float(m.group(1))
        return f"mpf({float(np.float32(v)) if precision == 'float' else v!r})"
    text = re.sub(r"(?<![\w.])(\d+\.\d*(?:e[-+]?\d+)?)f?", literal, expr)
    env = {"mpf": mpmath.mpf, "fabs": abs, "fabsf": abs, **{k: mpmath.mpf(v) for k, v in values.items()}}
    with mpmath.workdps(50):
        return eval(text, {"__builtins__": {}}, env)


def _prepared(lib, values):
    mp = lib.ffi.new("wip_model_params_t *")
    for k, v in values.items():
        setattr(mp, k, v)
    st, model = lib.prepare(mp)
    assert st == STATUS["WIP_OK"]
    values = {k: float(getattr(mp, k)) for k in FIELDS}       # as the C received them (float: rounded)
    return values, {name: float(getattr(model, name)) for name, _ in _field_expressions(lib.precision)}


def _worst(lib, values):
    values, got = _prepared(lib, values)
    worst = {}
    for name, expr in _field_expressions(lib.precision):
        exact = _exact(expr, values, lib.precision)
        worst[name] = float(abs(mpmath.mpf(got[name]) - exact) / abs(exact)) if exact else abs(got[name])
    return worst


def test_every_field_correctly_rounded(lib):
    """The file's set and 40 random sets (each parameter x 0.3..3): every field within u |exact|."""
    p = R.load_params()
    rng = random.Random(7)
    u = UNIT[lib.precision]
    for trial in range(41):
        values = {k: getattr(p, k) * (1.0 if trial == 0 else rng.uniform(0.3, 3.0)) for k in FIELDS}
        worst = _worst(lib, values)
        bad = {k: v / u for k, v in worst.items() if v > u}
        assert not bad, f"set {trial}: fields beyond 1/2 ulp (in u): {bad}"


def test_value_beyond_the_split_range_rounds_plainly(lib):
    """I_yy beyond the split's range (1e300 double, 8e34 float): not split, still finite and within a few u."""
    p = R.load_params()
    values = {k: getattr(p, k) for k in FIELDS}
    values["I_yy"] = 1e301 if lib.precision == "double" else 1e35
    worst = _worst(lib, values)
    assert max(worst.values()) <= 4 * UNIT[lib.precision], worst


WARN = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wdouble-promotion", "-Werror"]
BUILDS = [("gcc", "-O2"), ("gcc", "-O0"), ("gcc", "-O2 -fno-inline"), ("clang", "-O2")]


def _sets():
    """The 41 sets of test_every_field_correctly_rounded, then each field at the edges of its range:
    zero (where >= 0 is allowed), -0.0, beyond the split's range, tiny, and values the guard rejects."""
    p = R.load_params()
    rng = random.Random(7)
    base = {k: getattr(p, k) for k in FIELDS}
    out = [{k: base[k] * (1.0 if t == 0 else rng.uniform(0.3, 3.0)) for k in FIELDS} for t in range(41)]
    for k in FIELDS:
        for v in (0.0, -0.0, 1e-30, 1e-300, 1e35, 1e301, 1e308, -1.0, float("nan"), float("inf")):
            out.append({**base, k: v})
    return out


def test_prepare_same_bits_in_every_build(tmp_path):
    """The prepare's fields do not depend on the optimizer or on inlining of its double-word helpers
    (gcc -O0 / -O2 / -O2 -fno-inline, clang -O2): no contraction, no excess precision, bit for bit."""
    import ctypes
    import shutil
    results = {}
    for precision in ("double", "float"):
        real = ctypes.c_double if precision == "double" else ctypes.c_float
        n = len(_field_expressions(precision))
        for cc, flags in BUILDS:
            if not shutil.which(cc):
                continue
            so = tmp_path / f"{precision}_{cc}_{flags.replace(' ', '')}.so"
            subprocess.run([cc, *WARN, *flags.split(), "-shared", "-fPIC", f"-I{ROOT / 'generated' / precision}",
                            str(ROOT / "generated" / precision / "wip" / "wip_dynamics_params.c"), "-lm", "-o",
                            str(so)], check=True)
            lib = ctypes.CDLL(str(so))
            rows = []
            for values in _sets():
                mp = (real * len(FIELDS))(*[values[k] for k in FIELDS])
                model = (real * n)()
                rows.append((lib.wip_model_prepare(mp, model), bytes(model)))
            results.setdefault(precision, {})[(cc, flags)] = rows
        first, *others = results[precision].items()
        assert sum(st == STATUS["WIP_OK"] for st, _ in first[1]) > 41
        for build, rows in others:
            bad = [k for k, (a, b) in enumerate(zip(first[1], rows)) if a != b]
            assert not bad, f"{precision}: {build} differs from {first[0]} on sets {bad[:10]}"


def test_prepare_arithmetic_lives_in_its_helpers():
    """The double-word arithmetic is written once, in the static helpers wip_dw_*: the split constant
    stands only in wip_dw_split; each field is one block opened by a comment naming it; every helper
    defined is called."""
    for precision in ("double", "float"):
        c = (ROOT / "generated" / precision / "wip" / "wip_dynamics_params.c").read_text()
        splitter = "134217729.0" if precision == "double" else "4097.0f"
        code = re.sub(r"/\*.*?\*/", "", c, flags=re.S)
        assert code.count(splitter) == 1 and re.search(r"wip_dw_split\(const ipc_real_t a\)\n\{\n[^}]*" +
                                                     re.escape(splitter), code)
        body = c[c.index("int wip_model_prepare("):c.index("void wip_forward_dynamics_params(")]
        for name, _ in _field_expressions(precision):
            assert re.search(rf"/\* {name}\b(?s:.*?)\*/\n(?:    const wip_dw_t _dw\d+ = wip_dw_\w+\(.*\);.*\n)*"
                             rf"    const ipc_real_t _{name} = ", body), name
        helpers = re.findall(r"^static \w+ (wip_\w+)\(", c, flags=re.M)
        assert len(helpers) >= 5
        for h in helpers:
            assert len(re.findall(rf"\b{h}\(", c)) >= 2, f"{h} defined but never called"

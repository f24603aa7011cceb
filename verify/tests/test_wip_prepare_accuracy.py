"""wip_model_prepare rounds each derived constant once (derive/codegen/derived.py DerivedSet.compensated).

The exact value of each field is its expression in wip_model_t's header
comment (the contract: "the expressions in the raw parameters"), evaluated by
mpmath at 50 digits in the parameters as the C received them.  Correct
rounding to nearest means |c - exact| <= u |exact| (u = 2^-53 or 2^-24).  Plain
evaluation broke this (c6 = d11 d22 up to 3.3 u, c14 = c_w / d22 3.3 u).
"""
import random
import re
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

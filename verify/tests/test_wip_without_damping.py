"""A documented corner of params/wip.toml: damping = 0 (c_w of Kimura (11), allowed: c_w >= 0).
Kimura (21) then does not depend on theta_w', so the emitted wip_inverse_dynamics_unchecked has an
unused parameter; the emitter names it void, and the C still compiles under the project's
-Werror flags (a firmware build with -Wextra) with gcc and clang, folded and run-time."""
from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from verify.tests.conftest import ROOT

WARN = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wdouble-promotion", "-Werror"]


@pytest.fixture(scope="module")
def undamped(tmp_path_factory):
    d = tmp_path_factory.mktemp("undamped")
    for f in (ROOT / "params").glob("*.toml"):
        shutil.copy(f, d / f.name)
    text = (d / "wip.toml").read_text()
    lines = [("damping = 0.0" + ln[ln.index("#") - 1:] if ln.startswith("damping =") and "#" in ln else
              "damping = 0.0" if ln.startswith("damping =") else ln) for ln in text.splitlines()]
    assert sum(ln.startswith("damping = 0.0") for ln in lines) == 1
    (d / "wip.toml").write_text("\n".join(lines) + "\n")
    out = d / "gen"
    for module in ("common", "wip"):
        r = subprocess.run([sys.executable, "-m", "derive.generate", "--params", str(d), "--module", module,
                            "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    return out


@pytest.mark.parametrize("cc", [c for c in ("gcc", "clang") if shutil.which(c)])
@pytest.mark.parametrize("precision", ["double", "float"])
def test_undamped_wip_c_compiles_warning_free(undamped, cc, precision, tmp_path):
    src = undamped / precision / "wip"
    core = (src / "wip_dynamics.c").read_text()
    assert "(void)dtheta_w;" in core          # (21) without c_w: theta_w' unused, and said so
    for c in sorted(src.glob("*.c")):
        r = subprocess.run([cc, *WARN, "-c", f"-I{undamped / precision}", f"-I{src}", str(c),
                            "-o", str(tmp_path / (c.stem + ".o"))], capture_output=True, text=True)
        assert r.returncode == 0, f"{cc} {c.name}: {r.stderr}"

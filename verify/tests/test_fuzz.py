"""Bounded contract fuzzing (issue 9): verify/fuzz/ under ASan + UBSan
(-fno-sanitize-recover=all), both precisions, and under valgrind memcheck.

The driver aborts on any violated contract; here we also check that it
reached every public function declared in the headers, that the BIPED loop's
long run stayed bounded where the request can be met and latched
BIPED_ERR_DIVERGED where it cannot, and that every expected failure is named
after the issue item (and helper) that fixes it.  `make fuzz SECONDS=...`
runs the same driver longer, the BIPED loop for 10^6 cycles, and libFuzzer.
"""
import re
import shutil
import subprocess

import pytest

from verify.tests.conftest import ROOT, build_target

PRECISIONS = ("double", "float")
HEADERS = ["generated/{p}/wip/wip_dynamics.h", "generated/{p}/wip/wip_dynamics_params.h",
           "generated/{p}/wip/wip_trajectory.h", "generated/{p}/wip/wip_exact.h", "runtime_c/wip/wip_stop.h",
           "generated/{p}/biped/biped_kernels.h",
           "generated/{p}/biped_full/biped_full.h", "generated/{p}/biped_full/biped_full_model.h",
           "runtime_c/wip/wip_controller.h", "runtime_c/biped/biped_comp.h"]
XFAIL_NAME = re.compile(r"^issue9(-item[0-9])?/H[0-9]+:[a-z0-9_]+:[a-z0-9_-]+$", re.I)


def public_functions(precision):
    names = set()
    for h in HEADERS:
        text = (ROOT / h.format(p=precision)).read_text()
        text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
        names.update(re.findall(r"^(?:void|int|int32_t)\s+([a-z_0-9]+)\s*\(", text, flags=re.M))
    return names


def run(cmd, timeout=300):
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{' '.join(cmd)} exit {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout


def parse(out):
    calls = {m[0]: int(m[1]) for m in re.findall(r"^\s+calls (\S+)\s+(\d+)$", out, flags=re.M)}
    xf = {m[1]: (m[0], int(m[2]), int(m[3]))
          for m in re.findall(r"^\s+(XFAIL|XPASS) (\S+): (\d+) violations in (\d+) checks$", out, flags=re.M)}
    return calls, xf


@pytest.mark.parametrize("precision", PRECISIONS)
def test_fuzz_under_sanitizers(precision):
    exe = build_target(f"build/{precision}/fuzz")
    out = run([str(exe), "--seed", "9", "--rounds", "20000", "--long-cycles", "200000"])
    print(out)
    calls, xf = parse(out)
    total = int(re.search(r"(\d+) calls, (\d+) contract checks", out).group(1))
    checks = int(re.search(r"(\d+) calls, (\d+) contract checks", out).group(2))
    assert total > 1_000_000 and checks > 2_000_000
    missing = sorted(n for n in public_functions(precision) if calls.get(n, 0) == 0)
    assert not missing, f"public functions the fuzzer never called: {missing}"
    # the long BIPED run: bounded where the request can be met, latched where it cannot
    m = re.search(r"biped long run: (\d+) feasible cycles, max \|x_pend\| (\S+) m, max \|theta_wheel\| (\S+) rad, "
                  r"(\d+) diverged; (\d+) infeasible requests, (\d+) latched", out)
    feasible, x_max, th_max, diverged, infeasible, latched = m.groups()
    assert int(feasible) >= 150_000 and int(diverged) == 0
    assert float(x_max) < 0.5 and float(th_max) < 0.8          # well inside limits.x_pend_max, theta_wheel_max
    assert int(infeasible) >= 5 and int(latched) == int(infeasible)
    for name in xf:
        assert XFAIL_NAME.match(name), f"expected failure {name!r} not named after its issue item"


@pytest.mark.parametrize("precision", PRECISIONS)
def test_fuzz_other_seeds_agree_on_contracts(precision):
    exe = build_target(f"build/{precision}/fuzz")
    for seed in ("1", "12345"):
        run([str(exe), "--seed", seed, "--rounds", "5000"])


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
@pytest.mark.parametrize("precision", PRECISIONS)
def test_fuzz_memcheck_clean(precision):
    """Without sanitizers, under valgrind: the stages and controllers initialized over
    memory never written (malloc) read nothing uninitialized, also after a bad init."""
    exe = build_target(f"build/{precision}/fuzz_plain")
    run(["valgrind", "-q", "--error-exitcode=9", "--leak-check=full", str(exe), "--seed", "3", "--rounds", "300"],
        timeout=600)

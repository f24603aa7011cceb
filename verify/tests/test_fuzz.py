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
# Every public header: generated/<p>/*.h, generated/<p>/*/*.h and runtime_c/*/*.h (a new module's header is in
# by itself, so its functions must be fuzzed before this test passes).
HEADER_GLOBS = ("generated/{p}/*.h", "generated/{p}/*/*.h", "runtime_c/*/*.h")
# Declared here, defined elsewhere: not the project's code to fuzz.
NOT_OURS = {
    "runtime_c/wip/wip_hw.h": "the hardware interface the firmware implements (firmware/example/board_hil.c)",
}
XFAIL_NAME = re.compile(r"^issue9(-item[0-9])?/H[0-9]+:[a-z0-9_]+:[a-z0-9_-]+$", re.I)
_DECL = re.compile(r"^[ \t]*(?:static[ \t]+)?(?:inline[ \t]+|IPC_INLINE[ \t]+)?(?:const[ \t]+)?[A-Za-z_][A-Za-z_0-9]*"
                   r"[ \t*]+([a-z_][a-z_0-9]*)[ \t]*\([^;{)]*(?:\)[^;{]*)?[;{]", re.M)


def headers(precision):
    out = []
    for g in HEADER_GLOBS:
        out += sorted(p for p in ROOT.glob(g.format(p=precision)) if str(p.relative_to(ROOT)) not in NOT_OURS)
    return out


def declared_functions(path):
    """Every function a header declares or defines (prototypes and static inline definitions), comments and
    preprocessor lines removed."""
    text = re.sub(r"/\*.*?\*/", "", path.read_text(), flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"^[ \t]*#(?:[^\n]*\\\n)*[^\n]*", "", text, flags=re.M)
    text = re.sub(r"^[ \t]*typedef[^;]*;", "", text, flags=re.M)      # function-pointer typedefs are no functions
    return {n for n in _DECL.findall(text) if n not in ("if", "while", "for", "switch", "return", "sizeof")}


def public_functions(precision):
    names = set()
    for h in headers(precision):
        names |= declared_functions(h)
    return names


def test_header_scan_finds_every_kind_of_declaration(tmp_path):
    """The scan sees prototypes of any return type, multi-line parameter lists, static inline definitions and
    function-pointer-free typedef'd results, and not the macros, comments or typedefs around them."""
    h = tmp_path / "x.h"
    h.write_text("/* void not_me(void); */\n#define NOT_A_FN(x) (x)\n#define LONG \\\n  int nor_me(void);\n"
                 "typedef struct { int a; } x_t;\nint32_t a_fn(const double q[3],\n    double out[2]);\n"
                 "x_t b_fn(x_t *m);\nstatic inline void c_fn(double *o) { *o = 1.0; }\nIPC_INLINE int d_fn(void) { return 0; }\n"
                 "const char *e_fn(void);\nvoid (*not_fn_ptr)(void);\n")
    assert declared_functions(h) == {"a_fn", "b_fn", "c_fn", "d_fn", "e_fn"}
    # and on the real headers: the session-8 list of ten headers is a strict subset of what is scanned now
    found = public_functions("double")
    for n in ("wip_inverse_dynamics_unchecked", "biped_comp_pose_next", "dpcart_linearize", "wip_plant_sense",
              "wip_standup_run_config", "wip_plant_model_ops", "wip_nominal_plant_ops", "biped_full_leg_ik"):
        assert n in found, n
    assert not found & {"wip_hw_read_gyro", "wip_hw_read_encoder", "wip_hw_set_motor_voltage"}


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

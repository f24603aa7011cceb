"""Static and dynamic analysis of the C (shared/EMBEDDED.md: what was seen to be useful).

cppcheck on generated/ and runtime_c/ in both precisions; the simulations
built with AddressSanitizer + UndefinedBehaviorSanitizer run clean and give
the same numbers as the plain build (no out-of-bounds access, no overflow,
no uninitialized read that would change a result).
"""
import shutil
import subprocess

import numpy as np
import pytest

from verify.tests.conftest import ROOT, build_target
from verify.wip_runs import read_run

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wdouble-promotion", "-Werror"]


def includes(precision):
    return [f"-I{ROOT / d}" for d in (f"generated/{precision}", f"generated/{precision}/wip",
                                      f"generated/{precision}/biped", "runtime_c/wip", "runtime_c/biped",
                                      "runtime_c/common")]


@pytest.mark.parametrize("precision", ["double", "float"])
def test_cppcheck_is_clean(precision):
    if shutil.which("cppcheck") is None:
        pytest.skip("cppcheck not installed")
    r = subprocess.run(["cppcheck", "--enable=warning,style,performance,portability", "--error-exitcode=1",
                        "--std=c99", "-q", *includes(precision), str(ROOT / "generated" / precision),
                        str(ROOT / "runtime_c")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def sanitized(tmp_path, precision, name, sources):
    exe = tmp_path / f"{name}_{precision}_asan"
    cmd = ["gcc", *STRICT, "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
           "-fno-omit-frame-pointer", *includes(precision), *map(str, sources), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True, cwd=ROOT)
    return exe


@pytest.mark.parametrize("precision", ["double", "float"])
def test_sim_wip_under_sanitizers(tmp_path, precision):
    g = ROOT / "generated" / precision / "wip"
    w = ROOT / "runtime_c" / "wip"
    exe = sanitized(tmp_path, precision, "sim_wip",
                    [g / "wip_dynamics.c", g / "wip_trajectory.c", g / "wip_dynamics_params.c", g / "wip_exact.c",
                     w / "wip_controller.c", w / "wip_stop.c", w / "wip_plant.c", w / "wip_standup.c", w / "wip_plant_model.c",
                     w / "sim_wip.c", ROOT / "runtime_c/common/cli_parse.c"])
    plain = read_run(build_target(f"build/runs/{precision}/simulation_order6.csv"))
    out = tmp_path / "run.csv"
    r = subprocess.run([str(exe), "--psi0", "-0.349", "--tf", "0.5", "--t-end", "1.5", "--order", "6",
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    run = read_run(out)
    for col in ("psi", "theta_w", "tau_w", "theta_w_ref"):
        assert np.array_equal(run[col], plain[col]), col
    # the mismatch plant (function pointers, 5-state RK4) too, and the exact stand-up (Newton at init)
    for extra in (["--scale", "c_w=3", "--motor-lag", "0.01"], ["--order", "exact"]):
        r = subprocess.run([str(exe), *extra, "--out", str(out)], capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr == "", r.stderr


@pytest.mark.parametrize("precision", ["double", "float"])
def test_sim_biped_under_sanitizers(tmp_path, precision):
    g = ROOT / "generated" / precision / "biped"
    b = ROOT / "runtime_c" / "biped"
    exe = sanitized(tmp_path, precision, "sim_biped", [g / "biped_kernels.c", b / "biped_comp.c", b / "sim_biped.c",
                                                               ROOT / "runtime_c/common/cli_parse.c"])
    plain = read_run(build_target(f"build/runs/{precision}/biped_scenario.csv"))
    out = tmp_path / "biped.csv"
    r = subprocess.run([str(exe), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    run = read_run(out)
    for col in plain:
        assert np.allclose(run[col], plain[col], rtol=0, atol=0, equal_nan=True), col


@pytest.mark.parametrize("precision", ["double", "float"])
def test_theta_reference_off_changes_no_control_output(tmp_path, precision):
    """-DWIP_THETA_REFERENCE=0 drops the logged theta_w reference; torque and voltages stay bit for bit."""
    g = ROOT / "generated" / precision / "wip"
    w = ROOT / "runtime_c" / "wip"
    exe = tmp_path / "sim_wip_noref"
    subprocess.run(["gcc", *STRICT, "-O2", "-DWIP_THETA_REFERENCE=0", *includes(precision),
                    *map(str, [g / "wip_dynamics.c", g / "wip_trajectory.c", g / "wip_dynamics_params.c",
                               g / "wip_exact.c", w / "wip_controller.c", w / "wip_stop.c", w / "wip_plant.c", w / "wip_standup.c",
                               w / "wip_plant_model.c", w / "sim_wip.c", ROOT / "runtime_c/common/cli_parse.c"]),
                    "-lm", "-o", str(exe)], check=True)
    plain = read_run(build_target(f"build/runs/{precision}/experiment_order6.csv"))
    out = tmp_path / "run.csv"
    subprocess.run([str(exe), "--psi0", "-0.253", "--tf", "1.5", "--t-end", "3.0", "--order", "6",
                    "--out", str(out)], check=True)
    run = read_run(out)
    for col in ("psi", "theta_w", "psi_ref", "ddpsi_ref", "tau_w", "v_left_a", "v_right_b"):
        assert np.array_equal(run[col], plain[col]), col
    assert np.all(run["theta_w_ref"] == 0) and np.any(plain["theta_w_ref"] != 0)

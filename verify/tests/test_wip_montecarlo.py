"""Issue 10 part 4: the Monte Carlo runs are seeded and reproducible, and ours wins.

A short version of `make montecarlo` (runtime_c/wip/mc_wip.c): 60 robots off by
+-20 %, with motor lag and gyro bias and noise; the full study is
`make montecarlo N=...` (1000 runs: paper 30.3 %, ours 99.5 %, with wheel slip beyond
mu F_n and the slip criterion).
"""
import io
import subprocess

import numpy as np

from verify.tests.conftest import build_target


def mc(controller, first, count):
    exe = build_target("build/double/mc_wip")
    out = subprocess.run([str(exe), "--controller", controller, "--first", str(first), "--count", str(count)],
                         capture_output=True, text=True, check=True).stdout
    return out, np.genfromtxt(io.StringIO(out), delimiter=",", names=True, dtype=None, encoding=None)


def test_seeded_and_reproducible():
    a, _ = mc("ours", 1, 20)
    b, _ = mc("ours", 1, 20)
    c, _ = mc("ours", 11, 10)                      # a split of the seed range gives the same rows
    assert a == b
    assert a.splitlines()[11:] == c.splitlines()[1:]


def test_ours_succeeds_where_the_paper_fails():
    _, ours = mc("ours", 1, 60)
    _, paper = mc("paper", 1, 60)
    assert np.mean(ours["success"]) >= 0.95 and np.sum(ours["fault"]) == 0
    assert np.mean(paper["success"]) < 0.6
    assert np.median(np.abs(ours["drift_m"])) < 0.2 * np.median(np.abs(paper["drift_m"]))


def test_slip_is_a_failure_and_the_friction_ratio_is_reported():
    """Issue 10: the wheel slides beyond mu F_n; a run that slips more than 5 mm fails.  On a slippery
    floor (mu = 0.3, below the 0.40 the stand-up needs) every robot slides, and none succeeds."""
    _, ours = mc("ours", 1, 60)
    assert np.all(ours["peak_friction_ratio"] > 0.3) and np.all(ours["peak_friction_ratio"] < 0.7)
    assert not np.any(ours["success"][ours["peak_slip_m"] > 0.005])
    exe = build_target("build/double/mc_wip")
    out = subprocess.run([str(exe), "--controller", "paper", "--first", "1", "--count", "20", "--mu", "0.3"],
                         capture_output=True, text=True, check=True).stdout
    icy = np.genfromtxt(io.StringIO(out), delimiter=",", names=True, dtype=None, encoding=None)
    assert np.all((icy["peak_slip_m"] > 0.005) | (icy["fault"] == 1)) and not np.any(icy["success"])


def test_bad_arguments_exit_2():
    exe = build_target("build/double/mc_wip")
    r = subprocess.run([str(exe), "--controller", "pid", "--first", "1", "--count", "3"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1
    assert r.stderr.startswith("mc_wip: --controller 'pid': ") and "allowed: one of paper, ours" in r.stderr
    r = subprocess.run([str(exe), "--controller", "paper", "--count", "3"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stdout == "" and "--first SEED missing (required); usage: mc_wip" in r.stderr

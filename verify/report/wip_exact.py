"""Report of the exact stand-up and the balancing controller (issue 10 parts 1 and 3).

    python -m verify.report.wip_exact --out build/report

Writes exact_stop.md: the stop residual theta_w'(t_f) over the (psi_0, t_f)
grid for lambda solved by the C (wip_stop_solve, both precisions), checked by
the reference's adaptive quadrature of (13) + (14); the closed-loop figure of
sim_wip next to order 6's; the balancing loop's eigenvalues from the emitted
gains; the full sequence (seat, stand-up, 5 s balancing) with gyro bias.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from verify.clib.wip import WipLib
from verify.reference import wip as R
from verify.wip_runs import ROOT, at, read_run

PSI0 = np.linspace(-0.40, -0.15, 6)
TF = [0.4, 0.7, 1.0, 1.5, 2.0]


def residual_table(p) -> tuple[list[str], dict]:
    worst = {}
    lines = ["| psi_0 [rad] | t_f [s] | lambda (double) | theta_w'(t_f), lambda = 0 (order 6) [rad/s] | "
             "theta_w'(t_f), double lambda [rad/s] | theta_w'(t_f), float lambda [rad/s] |", "| --- | --- | --- | --- | --- | --- |"]
    libs = {prec: WipLib(prec) for prec in ("double", "float")}
    for psi_0 in PSI0:
        for t_f in TF:
            cells, lam_d = [], None
            for prec, lib in libs.items():
                lam, res = lib.ffi.new("ipc_real_t *"), lib.ffi.new("ipc_real_t *")
                assert lib.lib.wip_stop_solve(psi_0, t_f, lam, res) == 0
                r = R.stop_residual(p, psi_0, t_f, lam[0])
                worst[prec] = max(worst.get(prec, 0.0), abs(r))
                cells.append(f"{r:.2e}")
                lam_d = lam[0] if prec == "double" else lam_d
            lines.append(f"| {psi_0:.3f} | {t_f:.1f} | {lam_d:.6f} | {R.stop_residual(p, psi_0, t_f, 0.0):.4f} | "
                         + " | ".join(cells) + " |")
    return lines, worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    p = R.load_params()
    table, worst = residual_table(p)
    sims = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in {"order 6": ["--order", "6"], "exact": ["--order", "exact"],
                           "machine": ["--machine", "1", "--order", "exact", "--t-end", "6.0",
                                       "--gyro-bias", "0.01", "--gyro-noise", "0.005", "--seed", "7"],
                           "paper, bias": ["--order", "6", "--t-end", "5.5", "--gyro-bias", "0.01"]}.items():
            out = Path(tmp) / "run.csv"
            subprocess.run([str(ROOT / "build" / "double" / "sim_wip"), *args, "--out", str(out)], check=True)
            sims[name] = read_run(out)
    w6 = sims["order 6"]["dtheta_w"][at(sims["order 6"], 0.5)]
    we = sims["exact"]["dtheta_w"][at(sims["exact"], 0.5)]
    m = sims["machine"]
    k0 = int(np.argmax(m["state"].astype(int) == 2))
    from verify.tests.test_wip_state_machine import emitted_balance, loop_matrix
    K, Aa, Ba, _ = emitted_balance()
    eig_lqr = np.linalg.eigvals(Aa[:4, :4] - Ba[:4] @ K)
    eig_loop = np.linalg.eigvals(loop_matrix(p, p.period))
    lines = ["# Exact stand-up and balancing (issue 10)", "",
             "## theta_w'(t_f) = 0 on the nonlinear model", "",
             f"Worst |theta_w'(t_f)| over the grid (reference: adaptive quadrature of (13) + (14)): "
             f"double {worst['double']:.2e} rad/s, float {worst['float']:.2e} rad/s (target 1e-6).", "",
             *table, "",
             f"Closed loop (sim_wip, 1 ms, quantized sensors, simulation case): true theta_w'(t_f) = {we:.4f} rad/s "
             f"with the exact trajectory, {w6:.4f} rad/s with order 6 (27).", "",
             "## Balancing", "",
             "LQR eigenvalues (Ad - Bd K, emitted gains): " + ", ".join(f"{abs(e):.5f}" for e in eig_lqr)
             + f"; with the Kalman filter on the reference model: max |eig| {max(abs(eig_loop)):.5f}.", "",
             f"Full sequence, gyro bias 0.01 rad/s + 0.005 rad/s noise: balancing from t = {m['t'][k0]:.3f} s for "
             f"{m['t'][-1] - m['t'][k0]:.2f} s; theta_w moves at most "
             f"{1e3 * p.r_w * np.max(np.abs(m['theta_w'][k0:] - m['theta_w'][k0])):.2f} mm, ends "
             f"{1e3 * p.r_w * (m['theta_w'][-1] - m['theta_w'][k0]):.2f} mm from where the stand-up ended, "
             f"theta_w' = {m['dtheta_w'][-1]:.4f} rad/s. The paper's controller on the same gyro: theta_w' = "
             f"{sims['paper, bias']['dtheta_w'][-1]:.2f} rad/s 5 s after t_f.", ""]
    a.out.mkdir(parents=True, exist_ok=True)
    tmp = a.out / ".exact_stop.md.tmp"
    tmp.write_text("\n".join(lines))
    tmp.replace(a.out / "exact_stop.md")
    print("\n".join(lines[4:5] + lines[-7:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Report of the robot's limits and the optimal stand-ups (issue 10 part 2).

    python -m verify.report.wip_limits --out build/report

Writes limits.md (and optimal.json, the optimal stand-ups' torque knots): for each
[[case]] of params/wip.toml, the trajectories (22), (27), the exact stop, and the two
CasADi/IPOPT optimal stand-ups (the fastest; the smallest peak torque at the case's t_f),
with time, peak torque, peak friction ratio, travel, voltage, gyro rate and the wheel rate
left at t_f; every limit checked.  The optimal ones are then simulated independently
(verify/reference/wip_limits.py: scipy on (20), open loop, the same torque knots) and must
meet every limit and stop there.  Prints the table; exit 1 if a check fails.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from derive.wip import limits as L
from derive.wip import optimal as O
from derive.wip import params as wp
from verify.reference import wip as R
from verify.reference import wip_limits as RL
from verify.wip_runs import ROOT, read_run

STOP_TOL = 1e-4       # rad/s, rad: the independent simulation's state at t_f (open loop, unstable plant)


def rows_for_case(robot, p, lim, psi_0: float, t_f: float) -> tuple[list, list[str], dict]:
    rows, problems = [], []
    for order in (5, 6, 0):
        prof, pk, lam = L.evaluate(robot, order, psi_0, t_f)
        ref = RL.trajectory_peaks(p, order, psi_0, t_f, lam)
        for k in RL.LIMIT_KEYS:
            if not abs(ref[k] - pk[k]) <= 2e-3 * max(abs(ref[k]), 1e-3):
                problems.append(f"{L.TRAJECTORY_NAMES[order]} {k}: derive {pk[k]:.6g} vs reference {ref[k]:.6g}")
        rows.append({"name": L.TRAJECTORY_NAMES[order], "t_f": t_f, **pk, "stop": ref["stop"],
                     "viol": L.violations(robot, pk), "verified": "reference peaks"})
    opt = {}
    for name, solve in (("optimal: fastest", lambda: O.fastest(robot, psi_0)),
                        (f"optimal: least peak torque at {t_f:g} s", lambda: O.min_peak_torque(robot, psi_0, t_f))):
        try:
            res = solve()
        except O.Infeasible as e:
            rows.append({"name": name, "infeasible": str(e)})
            continue
        run = RL.simulate_torque(p, psi_0, res.t, res.x[:, 4], nodes=res.x)
        viol = RL.violations(lim, run.peaks)
        stop_err = float(np.max(np.abs(run.final[[0, 2, 3]])))
        ok = not viol and stop_err < STOP_TOL and run.defect < STOP_TOL
        if not ok:
            problems.append(f"{name}: independent simulation: limits {viol}, |state at t_f| {stop_err:.2e}, "
                            f"defect {run.defect:.2e}")
        whole = RL.simulate_torque(p, psi_0, res.t, res.x[:, 4])
        rows.append({"name": name, "t_f": res.t_f, **run.peaks, "stop": float(run.final[3]), "viol": viol,
                     "verified": f"independent sim: {'ok' if ok else 'FAILS'} (per interval: largest defect "
                                 f"{run.defect:.1e}, largest abs of psi, psi', theta_w' at t_f {stop_err:.1e}; open loop "
                                 f"over all of t_f: {np.max(np.abs(whole.final[[0, 2, 3]])):.1e})"})
        opt[name] = {"t_f": res.t_f, "t": res.t.tolist(), "tau_w": res.x[:, 4].tolist(), "ipopt": res.status,
                     "iterations": res.iterations}
    return rows, problems, opt


def tracking_table(params, p) -> tuple[list[str], list[str]]:
    """theta_w error of the [[mismatch]] robots: the paper's psi-only feedback (order 6) against
    the theta_w feedback of derive/wip/tvlqr.py (exact stop, cfg.tvlqr), compiled sim_wip."""
    exe = ROOT / "build" / "double" / "sim_wip"
    cases = {c["name"]: c for c in params.cases}
    lines = ["| robot | case | max abs(theta_w - ref) r_w, psi-only (27) [mm] | with theta_w feedback [mm] | "
             "theta_w' at the end, psi-only / feedback [rad/s] |", "| --- | --- | --- | --- | --- |"]
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        for mm in params.mismatch:
            c = cases[mm["case"]]
            base = ["--psi0", repr(c["psi_0"]), "--tf", repr(c["t_f"]), "--t-end", repr(c["t_end"]),
                    *[a for k, v in mm["scale"].items() for a in ("--scale", f"{k}={v!r}")],
                    "--motor-lag", repr(mm["motor_lag"])]
            err, end = [], []
            for extra in (["--order", "6"], ["--order", "exact", "--tvlqr", "1"]):
                out = Path(tmp) / "run.csv"
                subprocess.run([str(exe), *base, *extra, "--out", str(out)], check=True)
                r = read_run(out)
                err.append(1e3 * p.r_w * float(np.max(np.abs(r["theta_w"] - r["theta_w_ref"]))))
                end.append(float(r["dtheta_w"][-1]))
            if not err[1] < 30.0:
                problems.append(f"theta_w feedback, {mm['label']}: {err[1]:.1f} mm (goal < 30 mm)")
            lines.append(f"| {mm['label']} | {mm['case']} | {err[0]:.1f} | {err[1]:.2f} | {end[0]:.3f} / {end[1]:.4f} |")
    return lines, problems


def fmt(rows: list) -> list[str]:
    out = ["| stand-up | t_f [s] | peak torque [N m] | peak friction ratio | travel [mm] | peak voltage [V] | "
           "peak gyro rate [rad/s] | theta_w'(t_f) [rad/s] | limits | check |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "infeasible" in r:
            out.append(f"| {r['name']} | infeasible ({r['infeasible']}) | | | | | | | | |")
            continue
        lim = "met" if not r["viol"] else "exceeds " + ", ".join(f"{k} x{v:.2f}" for k, v in r["viol"].items())
        out.append(f"| {r['name']} | {r['t_f']:.3f} | {r['tau_w']:.3f} | {r['mu']:.3f} | {1e3 * r['floor']:.1f} | "
                   f"{r['voltage']:.2f} | {r['gyro_rate']:.2f} | {r['stop']:.2e} | {lim} | {r['verified']} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    params = wp.load(ROOT / "params" / "wip.toml")
    robot = L.Robot.of(params)
    p, lim = R.load_params(), RL.load_limits()
    lines = ["# The robot's limits and the optimal stand-ups (issue 10)", "",
             "Limits (params/wip.toml [limits]): " + ", ".join(
                 f"{k} = {v:g} {L.UNITS[k]}" for k, v in params.limits.items()) + ".", "",
             "Peak friction ratio = max |F_t| / F_n of the floor's force (Newton on the whole robot); travel = "
             "max |r_w theta_w| from the seat; theta_w'(t_f) = the wheel rate left at t_f (0: the robot stops). "
             "Orders 5, 6 and the exact stop: the nominal model along the trajectory (derive/wip/limits.py, "
             "peaks checked against verify/reference/wip_limits.py). Optimal: CasADi multiple shooting "
             "(IPOPT), every limit at every node, then the torque simulated open loop by scipy.", ""]
    problems, cache = [], {}
    for c in params.cases:
        rows, probs, opt = rows_for_case(robot, p, lim, c["psi_0"], c["t_f"])
        problems += probs
        cache[c["name"]] = opt
        lines += [f"## Case {c['name']}: psi_0 = {c['psi_0']:g} rad, t_f = {c['t_f']:g} s", "", *fmt(rows), ""]
    lines += ["## Feasible stand-up times per seated angle (the table wip_controller_limits uses)", "",
              "| psi_0 [rad] | order 5 (22) [s] | order 6 (27) [s] | exact stop [s] |", "| --- | --- | --- | --- |"]
    tabs = {o: L.table(robot, o) for o in (5, 6, 0)}
    for k in range(4, L.TABLE_NODES, 4):
        cells = []
        for o in (5, 6, 0):
            a_, lo, hi = tabs[o][k]
            cells.append("none" if lo > hi else f"{lo:.3f} .. {hi:.3f}")
        lines.append(f"| {-tabs[0][k][0]:.3f} | " + " | ".join(cells) + " |")
    lines.append("")
    track, probs = tracking_table(params, p)
    problems += probs
    lines += ["## theta_w feedback during the stand-up (gain-scheduled LQR, wip_tvlqr.h)", "",
              "The [[mismatch]] robots of params/wip.toml with the paper's psi-only feedback (order 6) and with "
              "`tvlqr = 1` (exact stop; psi''* = psi''_d - K(psi_d) e, gains of derive/wip/tvlqr.py). Goal: "
              "under 30 mm.", "", *track, ""]
    if problems:
        lines += ["## Problems", "", *[f"- {x}" for x in problems], ""]
    a.out.mkdir(parents=True, exist_ok=True)
    for name, text in (("limits.md", "\n".join(lines)), ("optimal.json", json.dumps(cache, indent=1))):
        tmp = a.out / f".{name}.tmp"
        tmp.write_text(text)
        tmp.replace(a.out / name)
    first = lines.index(next(x for x in lines if x.startswith("## Case")))
    print("\n".join(lines[first:first + 9]))
    print("\n".join(track))
    for x in problems:
        print(f"FAIL: {x}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

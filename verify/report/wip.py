"""The WIP report: checks the compiled runs against the reference, plots the
paper's figures from our runs, writes build/report/summary.md.

    python -m verify.report.wip --runs build/runs --out build/report

Exit 1 if any check fails (the summary says which).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..reference import wip as R  # noqa: E402
from ..wip_runs import CASES, MISMATCH, ORDERS, at, mismatch_path, read_run, run_path  # noqa: E402


def save(fig, path: Path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_figs_5_6(runs, out: Path):
    """Kimura Figs. 5 and 6: psi and theta_w in the simulation case, 5th vs 6th order."""
    t_f = CASES["simulation"]["t_f"]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for o, style in zip(ORDERS, ("-", "--")):
        r = runs[("double", "simulation", o)]
        ax.plot(r["t"], r["psi"], style, label=f"psi, order {o} ({'(22)' if o == 5 else '(27)'})")
    ax.axvline(t_f, color="grey", lw=0.8)
    ax.set(xlabel="t [s]", ylabel="psi [rad]", title="Fig. 5: psi, simulation case (psi_0 = -0.349 rad, t_f = 0.5 s)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, out / "fig5_psi.png")
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for o, style in zip(ORDERS, ("-", "--")):
        r = runs[("double", "simulation", o)]
        ax.plot(r["t"], r["theta_w"], style, label=f"theta_w, order {o}")
    ax.axvline(t_f, color="grey", lw=0.8)
    ax.set(xlabel="t [s]", ylabel="theta_w [rad]",
           title="Fig. 6: theta_w: order 5 keeps turning after t_f, order 6 stops")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, out / "fig6_theta_w.png")


def plot_figs_9_10(runs, out: Path, p):
    """Kimura Figs. 9 and 10: experiment case, reference vs simulated (order 6)."""
    r = runs[("double", "experiment", 6)]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(r["t"], r["psi_ref"], "k--", label="reference (27)")
    ax.plot(r["t"], r["psi"], label="simulated")
    ax.set(xlabel="t [s]", ylabel="psi [rad]", title="Fig. 9 style: psi, experiment case (-0.253 rad, 1.5 s)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, out / "fig9_psi_experiment.png")
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(r["t"], r["theta_w_ref"] * p.r_w, "k--", label="reference, integral of (19)")
    ax.plot(r["t"], r["theta_w"] * p.r_w, label="simulated")
    ax.set(xlabel="t [s]", ylabel="theta_w r_w [m]", title="Fig. 10 style: wheel travel, experiment case")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, out / "fig10_theta_w_experiment.png")


def mismatch_section(runs, args, p, checks):
    """Kimura Sec. 6: why theta_w tracks poorly -- parameter error vs motor lag."""
    import dataclasses
    if not MISMATCH:
        return []
    mm = {name: read_run(mismatch_path(name, args.runs)) for name in MISMATCH}
    case = next(iter(MISMATCH.values()))[3]          # the plot shows the first one's case
    nominal = runs[("double", case, 6)]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.5, 6), sharex=True)
    ax1.plot(nominal["t"], nominal["theta_w_ref"] * p.r_w, "k--", label="reference")
    ax1.plot(nominal["t"], nominal["theta_w"] * p.r_w, label="exact model")
    ax2.plot(nominal["t"], nominal["psi_ref"], "k--", label="reference")
    ax2.plot(nominal["t"], nominal["psi"], label="exact model")
    for name, (_, _, label, c) in MISMATCH.items():
        if c == case:
            ax1.plot(mm[name]["t"], mm[name]["theta_w"] * p.r_w, lw=1, label=label)
            ax2.plot(mm[name]["t"], mm[name]["psi"], lw=1, label=label)
    ax1.set(ylabel="theta_w r_w [m]", title=f"Kimura Sec. 6: model errors spoil theta_w, not psi ({case} case)")
    ax2.set(xlabel="t [s]", ylabel="psi [rad]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    ax1.legend(fontsize=7, ncol=2)
    save(fig, args.out / "fig10_mismatch.png")

    lines = ["", "## Model mismatch (Kimura Sec. 6)", "",
             "Order 6; the controller keeps the nominal model, the simulated robot differs "
             "(params/wip.toml [[mismatch]], sim_wip --scale, --motor-lag). Plot: fig10_mismatch.png.", "",
             "| case | robot | max abs(theta_w - ref) r_w [mm] | max abs(psi - psi_ref) [mrad] | psi(t_f) [mrad] "
             "| C vs reference [rad] |", "|---|---|---|---|---|---|"]
    rows = [(c, "exact model", runs[("double", c, 6)], None) for c in dict.fromkeys(m[3] for m in MISMATCH.values())]
    rows += [(m[3], m[2], mm[n], n) for n, m in MISMATCH.items()]
    for c, label, r, name in rows:
        v = CASES[c]
        k = at(r, v["t_f"])
        err_text = "(above)"
        if name is not None:
            scales, lag, _, _ = MISMATCH[name]
            truth = dataclasses.replace(p, **{n: getattr(p, n) * f for n, f in scales.items()})
            ref = R.simulate(p, v["psi_0"], v["t_f"], 6, v["t_end"], plant=truth, motor_lag=lag)
            err = float(np.max(np.abs(r["psi"] - ref["psi"])))
            tol = R.quantization_tolerance(p, 1e-6, r["dpsi_est"], ref["dpsi_est"])
            checks.append((f"mismatch {name}: C double vs reference, < {tol:.2g} rad", err < tol, f"{err:.2e}"))
            err_text = f"{err:.1e}"
        lines.append(f"| {c} | {label} | {1e3 * p.r_w * np.max(np.abs(r['theta_w'] - r['theta_w_ref'])):.2f} | "
                     f"{1e3 * np.max(np.abs(r['psi'] - r['psi_ref'])):.2f} | {1e3 * r['psi'][k]:.2f} | {err_text} |")
    return lines


def demands_section(runs, p):
    """Kimura Sec. 7 future work, measured on our runs: gyro range, motor torque, distance, slip."""
    lines = ["", "## What the stand-up demands of the hardware (Kimura Sec. 7)", "",
             f"Gyro range: 32767 LSB x {p.gyro_lsb:g} rad/s = {32767 * p.gyro_lsb:.1f} rad/s; "
             f"torque limit tau_max = {p.tau_max:g} N m; supply {p.V_supply:g} V.  "
             "Friction: |F_x / F_z| of the floor's force on the wheel (Newton on the whole robot).", "",
             "| case | order | peak abs psi' [rad/s] | peak abs tau_w [N m] | peak motor voltage [V] "
             "| wheel travel [m] | travel at t_f [m] | friction coefficient needed |",
             "|---|---|---|---|---|---|---|---|"]
    for c, v in CASES.items():
        for o in ORDERS:
            r = runs[("double", c, o)]
            Fx, Fz = np.array([R.ground_reaction(p, (a, b), (da, db), tau) for a, b, da, db, tau in
                               zip(r["psi"], r["theta_w"], r["dpsi"], r["dtheta_w"], r["tau_w"])]).T
            volts = np.max(np.abs([r["v_left_a"], r["v_left_b"], r["v_right_a"], r["v_right_b"]]))
            k = at(r, v["t_f"])
            lines.append(f"| {c} | {o} | {np.max(np.abs(r['dpsi'])):.2f} | {np.max(np.abs(r['tau_w'])):.3f} | "
                         f"{volts:.2f} | {p.r_w * np.max(np.abs(r['theta_w'])):.3f} | {p.r_w * abs(r['theta_w'][k]):.3f} | "
                         f"{np.max(np.abs(Fx / Fz)):.3f} |")
    return lines


def write_atomic(path: Path, text: str):
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, default=Path("build/runs"))
    ap.add_argument("--out", type=Path, default=Path("build/report"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    p = R.load_params()
    runs = {(pr, c, o): read_run(run_path(pr, c, o, args.runs))
            for pr in ("double", "float") for c in CASES for o in ORDERS}
    checks: list[tuple[str, bool, str]] = []
    rows = []
    for c, v in CASES.items():
        for o in ORDERS:
            ref = R.simulate(p, v["psi_0"], v["t_f"], o, v["t_end"])
            d, f = runs[("double", c, o)], runs[("float", c, o)]
            k = at(d, v["t_f"])
            err_d = float(np.max(np.abs(d["psi"] - ref["psi"])))
            err_f = float(np.max(np.abs(f["psi"] - ref["psi"])))
            tol_d = 1e-6
            tol_f = R.quantization_tolerance(p, 1e-4, f["dpsi_est"], ref["dpsi_est"]) + p.gyro_lsb * v["t_end"]
            checks.append((f"{c} order {o}: C double vs reference, max abs(psi_C - psi_ref) < {tol_d:.2g} rad",
                           err_d < tol_d, f"{err_d:.2e}"))
            checks.append((f"{c} order {o}: C float vs reference, < {tol_f:.2g} rad", err_f < tol_f, f"{err_f:.2e}"))
            up = max(abs(d["psi"][k]), abs(f["psi"][at(f, v["t_f"])]))
            checks.append((f"{c} order {o}: upright at t_f (abs(psi) < 0.01 rad, both precisions)", up < 0.01, f"{up:.2e}"))
            rows.append((c, o, v["psi_0"], v["t_f"], d["psi"][k], d["dtheta_w"][k], float(np.max(np.abs(d["tau_w"]))),
                         float(np.max(np.abs(d["psi"] - d["psi_ref"]))), err_d, err_f))
        w5 = runs[("double", c, 5)]["dtheta_w"][at(runs[("double", c, 5)], v["t_f"])]
        w6 = runs[("double", c, 6)]["dtheta_w"][at(runs[("double", c, 6)], v["t_f"])]
        checks.append((f"{c}: order 6 cuts abs(theta_w'(t_f)) more than 50x", abs(w5) / abs(w6) > 50,
                       f"{abs(w5) / abs(w6):.0f}x"))
    plot_figs_5_6(runs, args.out)
    plot_figs_9_10(runs, args.out, p)
    extra = demands_section(runs, p) + mismatch_section(runs, args, p, checks)

    lines = ["# WIP stand-up report (Kimura et al.)", "",
             "Plots: fig5_psi.png, fig6_theta_w.png (simulation case), fig9_psi_experiment.png,",
             "fig10_theta_w_experiment.png (experiment case), from build/runs/ (compiled sim_wip).",
             "Tolerances: 1e-6 rad (double, fixed) and 1e-4 rad (float, see verify/tests/test_wip_closed_loop.py);",
             "in float and for the mismatch robots plus gyro_lsb * period for each control step where the two",
             "runs read different gyro LSBs, and in float plus gyro_lsb * t for the drift inside the gyro's dead zone.", "",
             "## Summary", "",
             "| case | order | psi_0 [rad] | t_f [s] | psi(t_f) [rad] | theta_w'(t_f) [rad/s] | max abs tau_w [N m] "
             "| max abs psi - psi_ref [rad] | C double vs ref [rad] | C float vs ref [rad] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c, o, p0, tf, ps, w, tau, track, ed, ef in rows:
        lines.append(f"| {c} | {o} | {p0:g} | {tf:g} | {ps:.2e} | {w:.3f} | {tau:.3f} | {track:.2e} | {ed:.1e} | {ef:.1e} |")
    lines += extra
    lines += ["", "| check | result | figure |", "|---|---|---|"]
    for name, ok, fig in checks:
        lines.append(f"| {name} | {'PASS' if ok else 'FAIL'} | {fig} |")
    failed = [n for n, ok, _ in checks if not ok]
    lines += ["", f"{len(checks) - len(failed)} passed, {len(failed)} failed", ""]
    write_atomic(args.out / "summary.md", "\n".join(lines))
    if failed:
        print("report: FAILED checks:\n  " + "\n  ".join(failed), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

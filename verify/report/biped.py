"""The BIPED report: the compiled synthetic scenario (sim_biped, both precisions)
checked against the numpy reference, its signals plotted, figures stated.

    python -m verify.report.biped --runs build/runs --out build/report

Writes build/report/biped_*.png and build/report/biped_summary.md.  Exit 1 if
a check fails (the summary says which).
"""
from __future__ import annotations

import argparse
import csv
import os
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.linalg import expm  # noqa: E402

from ..reference import biped as R  # noqa: E402

TOL = {"double": 1e-12, "float": 1e-4}


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def save(fig, path: Path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def shade_flight(ax, d, sl):
    t, st = d["t"][sl], d["stance"][sl]
    start = None
    for i in range(len(t)):
        if st[i] == 0 and start is None:
            start = t[i]
        if (st[i] == 1 or i == len(t) - 1) and start is not None:
            ax.axvspan(start, t[i], color="0.9", lw=0)
            start = None


def plot_moment_force(d, n, p, out: Path):
    s = p["scenario"]
    last = s["steps"]
    sl = slice((last - 5) * n, last * n)       # periodic steady state, after step and pulse
    t = d["t"][sl]
    fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax = axs[0]
    shade_flight(ax, d, sl)
    ax.fill_between(t, d["M_min"][sl], d["M_max"][sl], color="tab:green", alpha=0.15, label="allowed range")
    ax.plot(t, d["M_full"][sl], color="0.4", label="M_full (approximate gait)")
    ax.plot(t, d["ff_M_mdfd"][sl], label="M_mdfd of FF stage (19)")
    ax.plot(t, d["M_full_fb"][sl], label="full model of final gait (FF+FB)")
    ax.plot(t, d["fb_M_mdfd"][sl], "--", label="M_mdfd of FB stage")
    ax.set(ylabel="moment about target ZMP [N m]",
           title="Moment (cf. Takenaka Fig. 12), last 5 steps (steady state); grey: flight")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    ax = axs[1]
    shade_flight(ax, d, sl)
    ax.fill_between(t, d["F_min"][sl], d["F_max"][sl], color="tab:green", alpha=0.15, label="allowed range")
    ax.plot(t, d["F_full"][sl], color="0.4", label="F_full (approximate gait)")
    ax.plot(t, d["ff_F_mdfd"][sl], label="F_mdfd of FF stage (12)")
    ax.plot(t, d["fb_F_mdfd"][sl], "--", label="F_mdfd of FB stage")
    ax.set(xlabel="t [s]", ylabel="horizontal force [N]", title="Horizontal ground reaction (cf. Fig. 13)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    save(fig, out / "biped_moment_force.png")


def plot_states(d, p, out: Path):
    s = p["scenario"]
    fig, axs = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    t = d["t"]
    for ax, key, unit in ((axs[0], "x_pend", "m"), (axs[1], "theta_wheel", "rad")):
        ax.plot(t, d["ff_" + key], label=f"{key}, FF stage")
        ax.plot(t, d["fb_" + key], label=f"{key}, FB stage")
        if key == "x_pend":
            ax.plot(t, d["ff_x_target"], ":", label="x_pend^target, FF (Fig. 18)")
        ax.set(ylabel=f"{key} [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    ax = axs[2]
    ax.plot(t, d["fb_x_body_mdfd"] - d["x_body"], label="x_body_mdfd - x_body [m]")
    ax.plot(t, d["fb_theta_body_mdfd"] - d["theta_body"], label="theta_body_mdfd - theta_body [rad]")
    ax.set(xlabel="t [s]", ylabel="body correction")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    for ax in axs:
        ax.axvline(s["step_at"] * (s["T_stance"] + s["T_flight"]), color="tab:red", lw=0.8)
        ax.axvline(s["pulse_at"] * (s["T_stance"] + s["T_flight"]), color="tab:purple", lw=0.8)
    axs[0].set_title("Pendulum and flywheel of both stages (cf. Fig. 14); red: step, purple: pulse of M_full")
    save(fig, out / "biped_states.png")


def zoh_figures():
    """Max relative |A, B - expm| of the compiled biped_zoh and max |det A - 1| (double)."""
    from ..clib.biped import zoh
    m = R.Model.from_params()
    gain = 1.0 / (m.h * m.m_pend)
    worst, det = 0.0, 0.0
    for dt in (0.001, m.dt, 0.05, 0.2):
        for w2 in [*np.linspace(-50, 200, 251), 0.0, 1e-12, -1e-12]:
            A, B = zoh("double", w2, dt)
            M = np.zeros((3, 3))
            M[0, 1], M[1, 0], M[1, 2] = 1.0, w2, gain
            E = expm(M * dt)
            ref = np.r_[E[:2, :2].ravel(), E[:2, 2]]
            got = np.r_[A, B]
            nz = ref != 0
            worst = max(worst, float(np.max(np.abs(got[nz] - ref[nz]) / np.abs(ref[nz]))),
                        float(np.max(np.abs(got[~nz]))) if (~nz).any() else 0.0)
            det = max(det, abs(A[0] * A[3] - A[1] * A[2] - 1.0))
    return worst, det


def viol(d, pre):
    """How far F_mdfd of a stage lies outside [F_min, F_max] (0 inside)."""
    F = d[pre + "F_mdfd"]
    return np.maximum(np.maximum(F - d["F_max"], d["F_min"] - F), 0.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, default=Path("build/runs"))
    ap.add_argument("--out", type=Path, default=Path("build/report"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    p = R.load_params()
    model = R.Model.from_params(p)
    ref_rows = R.run_two_stage(p)
    ref = {k: np.array([float(o[k]) for o in ref_rows]) for k in ref_rows[0]}
    n = len(R.step_profile(p))
    runs = {prec: read_csv(args.runs / prec / "biped_scenario.csv") for prec in ("double", "float")}
    checks, lines = [], []
    diffs = {}
    for prec, d in runs.items():
        worst, wkey = 0.0, ""
        for k, v in d.items():
            e = float(np.max(np.abs(v - ref[k])) / max(1.0, np.max(np.abs(ref[k]))))
            if e > worst:
                worst, wkey = e, k
        diffs[prec] = (worst, wkey)
        checks.append((f"C ({prec}) equals the reference within {TOL[prec]:g} (scaled)", worst <= TOL[prec]))
    d = runs["double"]
    flight = d["stance"] == 0
    for pre in ("ff_", "fb_"):
        checks.append((f"{pre[:-1].upper()} stage: M_mdfd exactly 0 in flight",
                       bool(np.all(d[pre + "M_mdfd"][flight] == 0.0))))
        checks.append((f"{pre[:-1].upper()} stage: M_mdfd within the allowed range",
                       bool(np.all((d["M_min"] <= d[pre + "M_mdfd"]) & (d[pre + "M_mdfd"] <= d["M_max"])))))
    plot_moment_force(d, n, p, args.out)
    plot_states(d, p, args.out)
    zoh_err, det_err = zoh_figures()
    checks.append(("A, B of (24) equal expm within 1e-12", zoh_err <= 1e-12))
    ddz = [x[1] for x in R.step_profile(p)]
    pl = R.plan(model, ddz, ddz)
    last = slice(len(d["t"]) - 5 * n, len(d["t"]))
    rms = lambda v: float(np.sqrt(np.mean(v * v)))  # noqa: E731
    s = p["scenario"]
    lines += [
        "# BIPED compensation core: synthetic running scenario",
        "",
        f"{s['steps']} running steps of {s['T_stance']:g} s stance + {s['T_flight']:g} s flight "
        f"(dt = {model.dt:g} s, {len(d['t'])} cycles); M_full = periodic {s['M_periodic']:g} N m "
        f"+ bias {s['M_bias']:g} N m + step {s['M_step']:g} N m at step {s['step_at']} "
        f"+ pulse {s['M_pulse']:g} N m (30 ms) at step {s['pulse_at']}; two stages FF -> FB, the FB stage "
        "against a synthetic full model (one-sample delay + nonlinear term).",
        "",
        "![moment and force](biped_moment_force.png)",
        "",
        "![states](biped_states.png)",
        "",
        "## Summary",
        "",
        "| figure | value |",
        "| --- | --- |",
        f"| max rel. error of A, B (24) vs expm, w2 in [-50, 200] incl. 0, +-1e-12 | {zoh_err:.2g} |",
        f"| max abs(det A - 1) | {det_err:.2g} |",
        f"| lambda_p, lambda_q of the running gait; lambda_p lambda_q - 1 | {pl.lam_p:.6f}, {pl.lam_q:.6f}; "
        f"{pl.lam_p * pl.lam_q - 1:.2g} |",
        f"| gamma_q (divergent component q = x + gamma_q x') | {pl.gamma_q:.6f} s |",
        f"| C double vs reference, max diff / signal scale | {diffs['double'][0]:.2g} ({diffs['double'][1]}) |",
        f"| C float vs reference, max diff / signal scale | {diffs['float'][0]:.2g} ({diffs['float'][1]}) |",
        f"| moment bias, last 5 steps: M_full / FF M_mdfd / final gait | {np.mean(d['M_full'][last]):.3f} / "
        f"{np.mean(d['ff_M_mdfd'][last]):.3f} / {np.mean(d['M_full_fb'][last]):.3f} N m |",
        f"| moment RMS, last 5 steps: M_full / FF M_mdfd / final gait | {rms(d['M_full'][last]):.2f} / "
        f"{rms(d['ff_M_mdfd'][last]):.2f} / {rms(d['M_full_fb'][last]):.2f} N m |",
        f"| FB stage M_err: RMS / mean, last 5 steps | {rms(d['fb_M_err'][last]):.3f} / "
        f"{np.mean(d['fb_M_err'][last]):.2g} N m |",
        f"| max abs x_pend FF / FB | {np.abs(d['ff_x_pend']).max():.4f} / {np.abs(d['fb_x_pend']).max():.4f} m |",
        f"| max abs theta_wheel FF / FB | {np.abs(d['ff_theta_wheel']).max():.4f} / "
        f"{np.abs(d['fb_theta_wheel']).max():.4f} rad |",
        f"| cycles where the FF limiter acted | {100 * np.mean(d['ff_limited']):.1f} % |",
        *[f"| {pre[:2].upper()} F_mdfd (12) beyond its range (one-cycle prediction (14)): max / 95th percentile "
          f"/ cycles > 1 N | {viol(d, pre).max():.1f} N / {np.percentile(viol(d, pre), 95):.2f} N / "
          f"{100 * np.mean(viol(d, pre) > 1.0):.1f} % |" for pre in ("ff_", "fb_")],
        "",
        "## Checks",
        "",
        *[f"- {'PASS' if ok else 'FAIL'}: {name}" for name, ok in checks],
        "",
    ]
    fd, tmp = tempfile.mkstemp(dir=args.out, prefix=".biped_summary.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write("\n".join(lines))
    os.replace(tmp, args.out / "biped_summary.md")
    print("\n".join(lines[lines.index("## Summary"):]))
    return 0 if all(ok for _, ok in checks) else 1


if __name__ == "__main__":
    sys.exit(main())

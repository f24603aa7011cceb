"""Monte Carlo report of the WIP stand-up (issue 10 part 4): the paper's controller vs ours.

    python -m verify.report.wip_montecarlo --exe build/double/mc_wip --runs N --out build/report [--jobs 2]

Runs build/<p>/mc_wip (runtime_c/wip/mc_wip.c: seeded robots off by +-20 %, motor
lag, gyro bias and noise, wheel slip beyond mu F_n, the motors' voltage limit; the
spreads are params/wip.toml [realism]) for seeds 1..N with each controller, split over
``--jobs`` processes (both cores), and writes montecarlo.md (table),
montecarlo.png (histograms) and montecarlo_<controller>.csv.  Same N, same
numbers: the seeds fix everything.
"""
from __future__ import annotations

import argparse
import io
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

CONTROLLERS = {"paper": "Kimura (order 6, psi-only feedback)",
               "ours": "ours (seat bias, exact stop, theta_w feedback, LQR + Kalman)"}
ROOT = Path(__file__).resolve().parents[2]


def run(exe: Path, controller: str, n: int, jobs: int) -> np.ndarray:
    chunks = [(1 + i * n // jobs, (i + 1) * n // jobs - i * n // jobs) for i in range(jobs)]
    procs = [subprocess.Popen([str(exe), "--controller", controller, "--first", str(a), "--count", str(c)],
                              stdout=subprocess.PIPE, text=True) for a, c in chunks if c > 0]
    texts = []
    for p in procs:
        out, _ = p.communicate()
        if p.returncode != 0:
            raise SystemExit(f"mc_wip failed with status {p.returncode}")
        texts.append(out)
    header = texts[0].splitlines()[0]
    body = "\n".join(line for t in texts for line in t.splitlines()[1:])
    return np.genfromtxt(io.StringIO(header + "\n" + body), delimiter=",", names=True, dtype=None, encoding=None)


def _realism() -> tuple[dict, dict]:
    import tomllib
    with open(ROOT / "params" / "wip.toml", "rb") as f:
        d = tomllib.load(f)
    return d["realism"], d["limits"]


REALISM, LIMITS = _realism()
SLIP_MAX = REALISM["slip_max"]


def summary(d: np.ndarray) -> dict:
    return {"runs": len(d), "success": float(np.mean(d["success"])), "faults": int(np.sum(d["fault"])),
            "drift_median_mm": 1e3 * float(np.median(np.abs(d["drift_m"]))),
            "drift_p95_mm": 1e3 * float(np.percentile(np.abs(d["drift_m"]), 95)),
            "dtheta_median": float(np.median(np.abs(d["dtheta_w_eval_rad_s"]))),
            "peak_tau_max": float(np.max(d["peak_tau_Nm"])),
            "friction_median": float(np.median(d["peak_friction_ratio"])),
            "friction_max": float(np.max(d["peak_friction_ratio"])),
            "slip_median_mm": 1e3 * float(np.median(d["peak_slip_m"])),
            "slip_max_mm": 1e3 * float(np.max(d["peak_slip_m"])),
            "slip_over": int(np.sum(d["peak_slip_m"] > SLIP_MAX))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--exe", type=Path, required=True)
    ap.add_argument("--runs", type=int, default=300)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.runs < 1 or a.jobs < 1:
        print(f"error: --runs {a.runs} and --jobs {a.jobs} must be >= 1", file=sys.stderr)
        return 2
    a.out.mkdir(parents=True, exist_ok=True)
    data = {c: run(a.exe, c, a.runs, a.jobs) for c in CONTROLLERS}
    rows = {c: summary(d) for c, d in data.items()}
    lines = ["# Monte Carlo: the stand-up on robots that are not the model", "",
             f"{a.runs} seeded runs per controller (`make montecarlo N={a.runs}`), simulation case "
             "(psi_0 = -0.349 rad, t_f = 0.5 s). Each robot (params/wip.toml [realism]): M_g, m_w, l_g, I_yy, "
             f"I_wa, I_ra, c_w each off by U[{1 - REALISM['param_spread']:g}, {1 + REALISM['param_spread']:g}]; "
             f"motor torque lag {1e3 * REALISM['motor_lag']:g} ms x U[{1 - REALISM['motor_lag_spread']:g}, "
             f"{1 + REALISM['motor_lag_spread']:g}]; gyro bias U[-{REALISM['gyro_bias']:g}, {REALISM['gyro_bias']:g}] "
             f"rad/s and {REALISM['gyro_noise']:g} rad/s rms noise; encoder quantization; torque saturation 3 N m "
             f"and the motors' voltage limit; the wheel slides on the floor beyond |F_t| = mu F_n, mu = "
             f"{LIMITS['mu']:g}. Success 1 s after t_f: abs(psi) < 2 deg, abs(theta_w') < 0.5 rad/s, no fault, no "
             f"slip beyond {1e3 * SLIP_MAX:g} mm. Friction ratio: the largest abs(F_t)/F_n the rolling contact "
             "needed (where it exceeds mu the wheel slides).", "",
             "| controller | runs | success | faults | drift after t_f, median / 95 % [mm] | median abs(theta_w') 1 s after t_f [rad/s] | peak torque max [N m] | friction ratio median / max | slip median / max [mm] | runs slipping > 5 mm |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c, r in rows.items():
        lines.append(f"| {CONTROLLERS[c]} | {r['runs']} | {100 * r['success']:.1f} % | {r['faults']} | "
                     f"{r['drift_median_mm']:.2f} / {r['drift_p95_mm']:.2f} | {r['dtheta_median']:.3f} | "
                     f"{r['peak_tau_max']:.2f} | {r['friction_median']:.3f} / {r['friction_max']:.3f} | "
                     f"{r['slip_median_mm']:.3f} / {r['slip_max_mm']:.2f} | {r['slip_over']} |")
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    for c, d in data.items():
        ax[0].hist(1e3 * np.abs(d["drift_m"]), bins=40, alpha=0.6, label=c)
        ax[1].hist(d["peak_tau_Nm"], bins=40, alpha=0.6, label=c)
        ax[2].hist(d["peak_friction_ratio"], bins=40, alpha=0.6, label=c)
    ax[0].set_xlabel("|drift| from t_f to t_f + 1 s [mm]")
    ax[1].set_xlabel("peak |tau_w| [N m]")
    ax[2].set_xlabel("peak friction ratio |F_t| / F_n [-]")
    for x in ax:
        x.set_ylabel("runs")
        x.legend()
    fig.tight_layout()
    # Every output is written to a temporary file and renamed: an interrupted run leaves no half-written file.
    png_tmp = a.out / ".montecarlo.png.tmp"
    fig.savefig(png_tmp, dpi=110, format="png")
    png_tmp.replace(a.out / "montecarlo.png")
    for c, d in data.items():
        csv_tmp = a.out / f".montecarlo_{c}.csv.tmp"
        np.savetxt(csv_tmp, d, delimiter=",", fmt="%s", header=",".join(d.dtype.names), comments="")
        csv_tmp.replace(a.out / f"montecarlo_{c}.csv")
    lines += ["", "![Monte Carlo histograms](montecarlo.png)", ""]
    tmp = a.out / ".montecarlo.md.tmp"
    tmp.write_text("\n".join(lines))
    tmp.replace(a.out / "montecarlo.md")
    print("\n".join(lines[4:4 + 2 + len(rows)]))
    return 0


if __name__ == "__main__":
    sys.exit(main())

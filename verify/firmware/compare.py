"""Emulated-MCU stand-up (make firmware-run) against the host build of the same code.

The target runs wip_standup_run() (firmware/qemu/standup_main.c) and reports
every control instant as exact IEEE bits; the host runs the same C through
sim_wip (build/runs/<precision>/<case>_order<o>.csv, written with %.17g, so
float values are exact there too).

Why the two can differ at all: the arithmetic is the same IEEE-754 binary32
/ binary64 on both (x86-64 SSE, the M4F FPU, libgcc's soft float on M0+;
-std=c99 turns floating-point contraction off, so no FMA on either side),
but libm is not: glibc's sinf/cosf/sin/cos and newlib's (fdlibm-derived;
on M4F newlib itself is built with FMA contraction) differ by an ulp on some
arguments.  Such an ulp-sized perturbation stays ulp-sized through the
stable closed loop (poles of K_p = 400, K_v = 40 at -20 1/s), *except*
where it moves a quantizer across a boundary: the gyro is rounded to
LSB = 1e-3 rad/s and the encoders are floored to counts.  One gyro reading
that differs by one LSB changes the trapezoid integral psi_est by
h * LSB = 1e-6 rad for good (it enters two trapezoids with weight h/2), and
the loop makes the true psi follow psi_est.  At most one such flip per
control step gives the tolerance

    |psi_target - psi_host| <= 1e-6 + LSB * t
    |psi_est_target - psi_est_host| <= 1e-6 + (readings differing so far) * LSB * h

the bound of the gyro-quantization term of the host float tests
(verify/tests/test_wip_closed_loop.py); 1e-6 rad covers the non-flip
ulp-level part (observed <= 2e-8 in double, where
verify/firmware/ulp_envelope.py bounds it tighter, <= 5e-7 in float).  The rate
estimate is nothing but gyro counts times LSB, so any difference of
dpsi_est must be a whole number of LSBs, and a rounding-boundary flip is
exactly one LSB: both checked, so a persistent offset is reported.
Beyond that, each target run must itself reach upright: |psi(t_f)| < 0.01
rad and stay there, with every status WIP_OK.
"""
from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

import numpy as np

from .io import COLUMNS, PRECISIONS, TARGETS, read_standup
from ..wip_runs import CASES, ORDERS, at, read_run

with open(Path(__file__).resolve().parents[2] / "params" / "wip.toml", "rb") as _f:
    _P = tomllib.load(_f)
GYRO_LSB = float(_P["sensors"]["gyro_lsb"])   # rad/s per LSB
PERIOD = float(_P["control"]["period"])      # s
PSI_NONFLIP = 1e-6  # rad, ulp-level part (see above)
UPRIGHT = 0.01      # rad


def psi_tolerance(t: np.ndarray) -> np.ndarray:
    return PSI_NONFLIP + GYRO_LSB * t


def psi_est_tolerance(flips_so_far: np.ndarray) -> np.ndarray:
    """psi_est moves by exactly LSB * h per differing gyro reading: count them."""
    return PSI_NONFLIP + flips_so_far * GYRO_LSB * PERIOD


def compare_run(target: dict, host: dict, t_f: float) -> dict:
    """Differences of one (case, order) and the verdicts."""
    n = len(host["t"])
    res = {"samples": len(target["t"]), "host_samples": n, "problems": []}
    if len(target["t"]) != n:
        res["problems"].append(f"{len(target['t'])} samples on the target, {n} on the host")
        return res
    diff = {c: np.abs(target[c] - host[c]) for c in COLUMNS}
    res["max_diff"] = {c: float(np.max(d)) for c, d in diff.items()}
    res["identical_samples"] = int(np.sum(np.all(np.stack([d == 0 for d in diff.values()]), axis=0)))
    if np.any(diff["t"] != 0):
        res["problems"].append("the sample times differ")
    lsbs = (target["dpsi_est"] - host["dpsi_est"]) / GYRO_LSB
    flips = np.round(lsbs) != 0
    res["gyro_flips"] = int(np.sum(flips))
    if np.max(np.abs(lsbs - np.round(lsbs))) > 1e-3:     # transport/format check
        res["problems"].append("dpsi_est differs by a non-integer number of gyro LSBs")
    if np.max(np.abs(np.round(lsbs))) > 1:
        res["problems"].append("a gyro reading differs by more than one LSB: not a rounding-boundary flip")
    tol = psi_tolerance(host["t"])
    tol_est = psi_est_tolerance(np.cumsum(flips))
    res["psi_excess"] = float(max(np.max(diff["psi"] / tol), np.max(diff["psi_est"] / tol_est)))
    if res["psi_excess"] >= 1.0:
        res["problems"].append(f"psi differs beyond its tolerance ({res['psi_excess']:.3g} x)")
    k = at(target, t_f)
    res["psi_tf"] = float(target["psi"][k])
    res["psi_after_tf"] = float(np.max(np.abs(target["psi"][k:])))
    if not (abs(res["psi_tf"]) < UPRIGHT and res["psi_after_tf"] < UPRIGHT):
        res["problems"].append(f"not upright: psi(t_f) = {res['psi_tf']:.4g}, max |psi| after = {res['psi_after_tf']:.4g}")
    if np.any(target["status"] != 0) or target["run_status"] != 0:
        res["problems"].append("a controller status is not WIP_OK")
    if np.any(host["status"] != 0):
        res["problems"].append("a host status is not WIP_OK")
    return res


def compare_all(runs_dir: Path, host_dir: Path) -> list[dict]:
    rows = []
    for target in TARGETS:
        for p in PRECISIONS:
            path = Path(runs_dir) / f"{target}_{p}.txt"
            if not path.exists():
                rows.append({"target": target, "precision": p, "missing": str(path)})
                continue
            runs = read_standup(path)
            for case, v in CASES.items():
                for order in ORDERS:
                    row = {"target": target, "precision": p, "case": case, "order": order}
                    if (case, order) not in runs:
                        row["problems"] = [f"{case} order {order} missing from {path}"]
                    else:
                        host = read_run(Path(host_dir) / p / f"{case}_order{order}.csv")
                        row.update(compare_run(runs[(case, order)], host, v["t_f"]))
                    rows.append(row)
    return rows


def markdown(rows: list[dict]) -> str:
    lines = ["## Emulated MCU vs host: the whole stand-up", "",
             "Max |target - host| over every control instant (same C code; QEMU semihosting output "
             "as exact IEEE bits).  Tolerance on psi: 1e-6 + gyro_LSB * t; on psi_est: 1e-6 + "
             "gyro_LSB * h per gyro reading that differed so far, each by one LSB at most "
             "(see verify/firmware/compare.py).", "",
             "| target | precision | case | order | identical samples | gyro flips | max d psi [rad] | psi / tol | "
             "max d theta_w [rad] | max d tau_w [N m] | psi(t_f) [rad] | verdict |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "missing" in r:
            lines.append(f"| {r['target']} | {r['precision']} | - | - | - | - | - | - | - | - | - | missing {r['missing']} |")
            continue
        if "max_diff" not in r:
            lines.append(f"| {r['target']} | {r['precision']} | {r['case']} | {r['order']} | - | - | - | - | - | - | - | "
                         f"FAIL: {'; '.join(r['problems'])} |")
            continue
        m = r["max_diff"]
        verdict = "ok" if not r["problems"] else "FAIL: " + "; ".join(r["problems"])
        lines.append(f"| {r['target']} | {r['precision']} | {r['case']} | {r['order']} | "
                     f"{r['identical_samples']}/{r['samples']} | {r['gyro_flips']} | {m['psi']:.2g} | "
                     f"{r['psi_excess']:.2g} | {m['theta_w']:.2g} | {m['tau_w']:.2g} | {r['psi_tf']:.2e} | {verdict} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, default=Path("build/firmware/run"))
    ap.add_argument("--host", type=Path, default=Path("build/runs"))
    ap.add_argument("--out", type=Path, default=Path("build/firmware/compare.md"))
    a = ap.parse_args(argv)
    rows = compare_all(a.runs, a.host)
    text = markdown(rows)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(text)
    bad = [r for r in rows if "missing" in r or r.get("problems")]
    if bad:
        print(text)
        print(f"firmware_compare: {len(bad)} run(s) failed")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

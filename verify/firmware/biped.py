"""The BIPED compensation loop on the emulated Cortex-M4F (make firmware-run).

runtime_c/biped/sim_biped.c runs unchanged on QEMU mps2-an386
(firmware/qemu/biped_main.c) and writes its CSV to the host through
semihosting; it is compared with the host build's
build/runs/<precision>/biped_scenario.csv, column by column, relative to
max(1, max |host column|) as in verify/tests/test_biped_loop.py.

Tolerance: that test bounds the C build against the numpy reference by
REL_FLOAT = 1e-4 (float) and REL_DOUBLE = 1e-12 (double), from the error
analysis stated there (eps times the gains and the r(j) tables, a stable
loop).  The target and the host are two builds of the same C with the same
IEEE arithmetic, each within that bound of the same reference (libm within
an ulp on both, which the bound assumes), so by the triangle inequality
they are within 2 REL of each other.  There is no sensor quantizer in this
loop, so nothing can amplify an ulp beyond the analysis.

Also read: the plugin's instruction counts of every biped_comp_step call
(the --wrap markers; FF stage then FB stage each 5 ms cycle).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

REL = {"float": 1e-4, "double": 1e-12}   # verify/tests/test_biped_loop.py REL_FLOAT, REL_DOUBLE
# The look-ahead loop's paths: the FB stage's internal model and the synthetic central-difference full
# model divide second differences of positions by dt^2, so an ulp of libm (target vs host) becomes
# 1/dt^2 larger: the bound of verify/tests/test_biped_lookahead.py REL_FLOAT, REL_DOUBLE.
REL_LA = {"float": 1e-2, "double": 1e-10}


def read_csv(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {k: data[k] for k in data.dtype.names}


def read_counts(path: Path, lookahead: bool = False) -> dict:
    """Per-call counts: the paper's paths FF step, FB step per cycle; the look-ahead loop's FF step,
    pose_next, FB step (its "fb" is pose_next + the FB step, the FB stage's work of one cycle)."""
    lines = Path(path).read_text().splitlines()
    counts = np.array([int(x) for x in lines if x.strip().isdigit()], dtype=np.int64)
    summary = [x for x in lines if x.startswith("total")]
    if not summary or int(summary[0].split()[5]) != 0:
        raise ValueError(f"{path}: plugin summary missing or unmatched markers")
    per = 3 if lookahead else 2
    cal, rest = counts[:16], counts[16:]
    if np.any(cal != cal[0]) or len(rest) % per:
        raise ValueError(f"{path}: bad calibration or a number of calls not a multiple of {per}")
    rest = rest - cal[0]
    if lookahead:
        return {"ff": rest[0::3], "pose_next": rest[1::3], "fb_step": rest[2::3], "fb": rest[1::3] + rest[2::3],
                "calibration": int(cal[0])}
    return {"ff": rest[0::2], "fb": rest[1::2], "calibration": int(cal[0])}


VARIANTS = (("", "biped_scenario", "the paper's", REL),
            ("_la", "biped_scenario_lookahead",
             "look-ahead loop's: FF LQR + this cycle's force bias, FB internal model + PI (K_int = control.fb_K_int)",
             REL_LA))


def compare(fw: Path, host: Path) -> list[dict]:
    rows = []
    for (sfx, host_name, what, rel), p in ((v, p) for v in VARIANTS for p in ("float", "double")):
        t_path, h_path = Path(fw) / f"m4f{sfx}_{p}.csv", Path(host) / p / f"{host_name}.csv"
        row = {"precision": p, "paths": what, "problems": []}
        if not t_path.exists():
            row["problems"].append(f"missing {t_path}")
            rows.append(row)
            continue
        t, h = read_csv(t_path), read_csv(h_path)
        row["cycles"] = len(h["t"])
        if len(t["t"]) != len(h["t"]) or set(t) != set(h):
            row["problems"].append("the target CSV has other rows or columns than the host's")
            rows.append(row)
            continue
        worst, key = 0.0, ""
        for k in h:
            e = float(np.max(np.abs(t[k] - h[k])) / max(1.0, float(np.max(np.abs(h[k])))))
            if e > worst:
                worst, key = e, k
        row.update(max_rel=worst, worst_column=key, identical=all(np.array_equal(t[k], h[k]) for k in h),
                   tol=2 * rel[p])
        if not worst <= 2 * rel[p]:
            row["problems"].append(f"{key} differs by {worst:.3g} (relative) > {2 * rel[p]:.3g}")
        c = read_counts(Path(fw) / f"m4f{sfx}_{p}.counts", lookahead=bool(sfx))
        if len(c["ff"]) != row["cycles"]:
            row["problems"].append(f"{len(c['ff'])} counted steps for {row['cycles']} cycles")
        for stage in ("ff", "fb", "pose_next"):
            if stage in c:
                row[stage] = {"min": int(c[stage].min()), "mean": float(c[stage].mean()), "max": int(c[stage].max())}
        rows.append(row)
    return rows


def markdown(rows: list[dict]) -> str:
    lines = ["## BIPED compensation on the emulated Cortex-M4F (sim_biped on QEMU mps2-an386)", "",
             "Max |target - host| / max(1, max |host|) over all columns and cycles; tolerance 2 x the "
             "C-vs-reference bound of test_biped_loop.py (look-ahead paths: of test_biped_lookahead.py).  "
             "Instructions per stage and 5 ms cycle "
             "(exact, TCG plugin): the FF stage's biped_comp_step; the FB stage's biped_comp_step, with "
             "the look-ahead loop's paths also its biped_comp_pose_next.", "",
             "| paths | precision | cycles | max rel diff (column) | tolerance | FF stage min / mean / max | "
             "FB stage min / mean / max | verdict |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "max_rel" not in r:
            lines.append(f"| {r['paths']} | {r['precision']} | - | - | - | - | - | FAIL: {'; '.join(r['problems'])} |")
            continue
        st = {s: (f"{r[s]['min']:,} / {r[s]['mean']:,.0f} / {r[s]['max']:,}" if s in r else "-")
              for s in ("ff", "fb", "pose_next")}
        fb = st["fb"] + (f" (of it pose_next {st['pose_next']})" if "pose_next" in r else "")
        verdict = "ok" + (" (bit-identical)" if r["identical"] else "") if not r["problems"] else "FAIL: " + "; ".join(r["problems"])
        lines.append(f"| {r['paths']} | {r['precision']} | {r['cycles']:,} | {r['max_rel']:.2g} ({r['worst_column']}) | "
                     f"{r['tol']:.0e} | {st['ff']} | {fb} | {verdict} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fw", type=Path, default=Path("build/firmware/biped"))
    ap.add_argument("--host", type=Path, default=Path("build/runs"))
    ap.add_argument("--out", type=Path, default=Path("build/firmware/biped.md"))
    a = ap.parse_args(argv)
    rows = compare(a.fw, a.host)
    text = markdown(rows)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(text)
    a.out.with_suffix(".json").write_text(json.dumps(rows, indent=1))
    if any(r["problems"] for r in rows):
        print(text)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

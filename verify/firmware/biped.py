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


def read_csv(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {k: data[k] for k in data.dtype.names}


def read_counts(path: Path) -> dict:
    lines = Path(path).read_text().splitlines()
    counts = np.array([int(x) for x in lines if x.strip().isdigit()], dtype=np.int64)
    summary = [x for x in lines if x.startswith("total")]
    if not summary or int(summary[0].split()[5]) != 0:
        raise ValueError(f"{path}: plugin summary missing or unmatched markers")
    cal, rest = counts[:16], counts[16:]
    if np.any(cal != cal[0]) or len(rest) % 2:
        raise ValueError(f"{path}: bad calibration or an odd number of steps")
    rest = rest - cal[0]
    return {"ff": rest[0::2], "fb": rest[1::2], "calibration": int(cal[0])}


def compare(fw: Path, host: Path) -> list[dict]:
    rows = []
    for p in ("float", "double"):
        t_path, h_path = Path(fw) / f"m4f_{p}.csv", Path(host) / p / "biped_scenario.csv"
        row = {"precision": p, "problems": []}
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
                   tol=2 * REL[p])
        if not worst <= 2 * REL[p]:
            row["problems"].append(f"{key} differs by {worst:.3g} (relative) > {2 * REL[p]:.3g}")
        c = read_counts(Path(fw) / f"m4f_{p}.counts")
        if len(c["ff"]) != row["cycles"]:
            row["problems"].append(f"{len(c['ff'])} counted steps for {row['cycles']} cycles")
        for stage in ("ff", "fb"):
            row[stage] = {"min": int(c[stage].min()), "mean": float(c[stage].mean()), "max": int(c[stage].max())}
        rows.append(row)
    return rows


def markdown(rows: list[dict]) -> str:
    lines = ["## BIPED compensation on the emulated Cortex-M4F (sim_biped on QEMU mps2-an386)", "",
             "Max |target - host| / max(1, max |host|) over all columns and cycles; tolerance 2 x the "
             "C-vs-reference bound of test_biped_loop.py.  Instructions per biped_comp_step call "
             "(exact, TCG plugin; one FF and one FB call per 5 ms cycle).", "",
             "| precision | cycles | max rel diff (column) | tolerance | FF step min / mean / max | "
             "FB step min / mean / max | verdict |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "max_rel" not in r:
            lines.append(f"| {r['precision']} | - | - | - | - | - | FAIL: {'; '.join(r['problems'])} |")
            continue
        st = {s: (f"{r[s]['min']:,} / {r[s]['mean']:,.0f} / {r[s]['max']:,}" if s in r else "-") for s in ("ff", "fb")}
        verdict = "ok" + (" (bit-identical)" if r["identical"] else "") if not r["problems"] else "FAIL: " + "; ".join(r["problems"])
        lines.append(f"| {r['precision']} | {r['cycles']:,} | {r['max_rel']:.2g} ({r['worst_column']}) | {r['tol']:.0e} | "
                     f"{st['ff']} | {st['fb']} | {verdict} |")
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

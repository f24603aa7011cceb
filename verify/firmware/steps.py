"""Instructions per controller step on the emulated MCUs (make firmware-run).

Reads build/firmware/steps/<target>_<precision>.txt (step_bench.elf under
QEMU with firmware/plugin/insn_count.so): the instructions executed from the
call of wip_controller_step() to its return, for every 1 ms step of the
simulation-case stand-up, minus the cost of an empty marker pair measured in
the same run.  Exact and repeatable (instructions, not cycles).

Budget (issue 4): the paper's CPU is a 50 MHz SH-2 with a 1 ms period; the
Cortex-M4F float step must stay well under 5 % of that period at 50 MHz,
i.e. 2,500 instructions (at about one instruction per cycle).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


from .io import PRECISIONS, TARGETS, read_steps

BUDGET_M4F_FLOAT = 2500


def summarize(steps_dir: Path) -> list[dict]:
    rows = []
    for target in TARGETS:
        for p in PRECISIONS:
            path = Path(steps_dir) / f"{target}_{p}.txt"
            if not path.exists():
                continue
            s = read_steps(path)
            if s["precision"] != p:
                raise ValueError(f"{path}: precision {s['precision']}, expected {p}")
            for order, c in sorted(s["orders"].items()):
                rows.append({"target": target, "precision": p, "order": order, "case": s["case"],
                             "steps": int(len(c)), "min": int(c.min()), "mean": float(c.mean()),
                             "max": int(c.max()), "status": s["status"][order],
                             "marker_overhead": int(s["calibration"][0])})
    return rows


def markdown(rows: list[dict]) -> str:
    lines = ["## Instructions per controller step (QEMU TCG plugin, exact)", "",
             "wip_controller_step() alone (the plant excluded), every 1 ms step of the simulation-case "
             "stand-up (1,501 steps), call and return included, the empty marker pair subtracted.  "
             f"Budget: Cortex-M4F float max < {BUDGET_M4F_FLOAT:,} (5 % of 1 ms at 50 MHz).", "",
             "| target | precision | trajectory order | min | mean | max | max, share of 1 ms at 50 MHz |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {TARGETS[r['target']]} | {r['precision']} | {r['order']} | {r['min']:,} | "
                     f"{r['mean']:,.0f} | {r['max']:,} | {r['max'] / 50000:.1%} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=Path, default=Path("build/firmware/steps"))
    ap.add_argument("--out", type=Path, default=Path("build/firmware/steps.md"))
    a = ap.parse_args(argv)
    rows = summarize(a.steps)
    if not rows:
        print("firmware_steps: no step counts found")
        return 1
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(markdown(rows))
    a.out.with_suffix(".json").write_text(json.dumps(rows, indent=1))
    bad = [r for r in rows if r["status"] != 0]
    over = [r for r in rows if r["target"] == "m4f" and r["precision"] == "float" and r["max"] >= BUDGET_M4F_FLOAT]
    for r in bad:
        print(f"firmware_steps: {r['target']} {r['precision']} order {r['order']}: controller status {r['status']}")
    for r in over:
        print(f"firmware_steps: M4F float step takes up to {r['max']} instructions, budget {BUDGET_M4F_FLOAT}")
    return 1 if bad or over else 0


if __name__ == "__main__":
    raise SystemExit(main())

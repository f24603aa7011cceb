"""Instructions per controller step of each state on the emulated MCUs (issue 10).

Reads build/firmware/machine/<target>_float.txt (machine_bench.elf under QEMU
with the counting plugin): stdout lines (MACHINE, STATE, END) then one count
per marker pair: FW_CAL_PAIRS empty pairs, wip_controller_init_config (the
exact stop's Newton solve), then every step.  Writes a table per state.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

TARGETS = {"m4f": "Cortex-M4F", "m0p": "Cortex-M0+"}
STATES = {0: "SITTING", 1: "STANDING_UP", 2: "BALANCING", 3: "FAULT"}


def parse(path: Path) -> dict:
    lines = path.read_text().splitlines()
    cal = int(lines[0].split("cal=")[1])
    changes, end = [], None
    counts = []
    for line in lines[1:]:
        if line.startswith("STATE "):
            _, s, k = line.split()
            changes.append((int(s), int(k)))
        elif line.startswith("END "):
            f = line.split()
            to_signed = lambda v: int(v) - 2**32 if int(v) >= 2**31 else int(v)  # noqa: E731
            end = {"steps": int(f[1]), "state": int(f[2]), "status": int(f[3]),
                   "psi": to_signed(f[4]) * 1e-6, "drift": to_signed(f[5]) * 1e-6}
        elif line and line[0].isdigit():
            counts.append(int(line))
    if end is None:
        raise ValueError(f"{path}: no END line")
    counts = np.array(counts)
    overhead = int(np.median(counts[:cal]))
    init = int(counts[cal]) - overhead
    steps = counts[cal + 1:] - overhead
    if len(steps) != end["steps"]:
        raise ValueError(f"{path}: {len(steps)} step counts, expected {end['steps']}")
    per_state = {}
    bounds = changes + [(None, len(steps))]
    for (s, k0), (_, k1) in zip(bounds[:-1], bounds[1:]):
        per_state.setdefault(s, []).append(steps[k0:k1])
    return {"init": init, "end": end,
            "states": {s: np.concatenate(v) for s, v in per_state.items()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    lines = ["## The state machine on the emulated MCUs (float): instructions per step", "",
             "Seat 0.5 s, exact stand-up t_f = 0.5 s (psi_0 = -0.349 rad), balancing 5 s on the nominal plant; "
             "wip_controller_step() alone, the empty marker pair subtracted (QEMU TCG plugin, exact counts).", "",
             "| target | init (Newton solve of the exact stop) | state | steps | min | mean | max | max, share of 1 ms at 50 MHz |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for t, name in TARGETS.items():
        path = a.dir / f"{t}_float.txt"
        if not path.exists():
            continue
        r = parse(path)
        for s, c in sorted(r["states"].items()):
            lines.append(f"| {name} | {r['init']:,} | {STATES[s]} | {len(c)} | {int(c.min()):,} | {c.mean():,.0f} | "
                         f"{int(c.max()):,} | {c.max() / 50000:.1%} |")
        e = r["end"]
        lines.append(f"| {name} | | end: {STATES[e['state']]}, status {e['status']}, psi {e['psi']:.5f} rad, "
                     f"theta_w moved {e['drift']:.5f} rad while balancing | | | | | |")
    tmp = a.out.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

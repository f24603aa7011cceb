"""Instruction counts of the generated functions, host (callgrind) and firmware (QEMU plugin).

Host: build/<precision>/host_bench (firmware/bench/host_bench.c, -O2, the
host flags of the Makefile) under `valgrind --tool=callgrind`; the inclusive
instruction count (Ir) of each generated function over N calls, divided by
N, and of wip_controller_step over the 1,501 steps of the simulation-case
closed loop.  Every count is also given as a ratio to a baseline measured in
the same run, the same way: bench_baseline(), a 2x2 Cramer solve in the same
precision, so that the ratios compare across machines and libc versions.

Firmware: the per-step counts of make firmware-run (build/firmware/steps.json,
verify/firmware/steps.py) and the size table (build/firmware/size.md).

verify/bench/__main__.py writes build/report/firmware_summary.md with these tables.  Counts are
instructions, not time: no timing anywhere.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
PRECISIONS = ("double", "float")
N_CALLS = 1000
LOOP_STEPS = 1501
FUNCTIONS = ("wip_forward_dynamics", "wip_inverse_dynamics", "wip_constraint", "wip_total_energy",
             "wip_trajectory_order5", "wip_trajectory_order6")
_LINE = re.compile(r"^\s*([\d,]+)\s+\([\s\d.]+%\)\s+(\S.*?):(\w+)(?:\s+\[.*\])?\s*$")


def callgrind_inclusive(cmd: list[str]) -> dict[str, int]:
    """Inclusive Ir per function name of one run (callgrind_annotate may list a
    function twice, under its relative and its absolute file name: same count)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        env = dict(os.environ, LD_BIND_NOW="1")   # no lazy-binding cost inside the first call
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *cmd],
                       check=True, capture_output=True, env=env)
        text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", "--auto=no", str(out)],
                              check=True, capture_output=True, text=True).stdout
    ir: dict[str, int] = {}
    for line in text.splitlines():
        m = _LINE.match(line)
        if m:
            ir[m.group(3)] = max(ir.get(m.group(3), 0), int(m.group(1).replace(",", "")))
    return ir


def host_counts() -> dict[str, dict[str, float]]:
    """{precision: {name: Ir per call}} incl. 'bench_baseline' and 'wip_controller_step'."""
    res = {}
    for p in PRECISIONS:
        exe = BUILD / p / "host_bench"
        if not exe.exists():
            raise SystemExit(f"bench: {exe} missing (make bench builds it)")
        f = callgrind_inclusive([str(exe), "functions", str(N_CALLS)])
        b = callgrind_inclusive([str(exe), "baseline", str(N_CALLS)])
        loop = callgrind_inclusive([str(exe), "loop"])
        row = {name: f[name] / N_CALLS for name in FUNCTIONS}
        row["bench_baseline"] = b["bench_baseline"] / N_CALLS
        row["wip_controller_step"] = loop["wip_controller_step"] / LOOP_STEPS
        res[p] = row
    return res


def host_table(counts: dict) -> str:
    lines = ["## Host instruction counts (callgrind, x86-64, -O2, glibc libm)", "",
             f"Ir per call: generated functions over {N_CALLS:,} calls (psi in [-0.4, 0.4] rad), the "
             f"controller step over the {LOOP_STEPS:,} steps of the simulation-case stand-up.  "
             "x baseline = Ir / Ir(bench_baseline, a 2x2 solve in the same precision, same run).", "",
             "| function | double Ir | float Ir | float / double | double x baseline | float x baseline |",
             "| --- | --- | --- | --- | --- | --- |"]
    d, f = counts["double"], counts["float"]
    for name in ("bench_baseline", *FUNCTIONS, "wip_controller_step"):
        lines.append(f"| {name} | {d[name]:,.1f} | {f[name]:,.1f} | {f[name] / d[name]:.2f} | "
                     f"{d[name] / d['bench_baseline']:.1f} | {f[name] / f['bench_baseline']:.1f} |")
    return "\n".join(lines) + "\n"


def firmware_tables() -> str:
    fw = BUILD / "firmware"
    parts = []
    steps = fw / "steps.json"
    if steps.exists():
        from ..firmware.steps import markdown as steps_markdown
        rows = json.loads(steps.read_text())
        parts.append(steps_markdown(rows))
        by = {(r["target"], r["precision"], r["order"]): r for r in rows}
        lines = ["Per-step ratios (order 6, mean): "]
        for t in ("m4f", "m0p"):
            if (t, "float", 6) in by and (t, "double", 6) in by:
                lines.append(f"{t} double/float = {by[(t, 'double', 6)]['mean'] / by[(t, 'float', 6)]['mean']:.1f}; ")
        if ("m4f", "float", 6) in by and ("m0p", "float", 6) in by:
            lines.append(f"float M0+/M4F = {by[('m0p', 'float', 6)]['mean'] / by[('m4f', 'float', 6)]['mean']:.1f}.")
        parts.append("".join(lines) + "\n")
    else:
        parts.append("## Instructions per controller step on the MCUs\n\nnot measured: "
                     "build/firmware/steps.json is missing (make firmware-run needs arm-none-eabi-gcc and qemu-system-arm)\n")
    biped = fw / "biped.md"
    if biped.exists():
        parts.append(biped.read_text())
    size = fw / "size.md"
    parts.append(size.read_text() if size.exists() else
                 "## Firmware size\n\nnot built (make firmware needs the cross compilers)\n")
    return "\n".join(parts)

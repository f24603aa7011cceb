"""Readers of the emulated-MCU outputs of make firmware-run (build/firmware/).

- run/<target>_<precision>.txt: the semihosting output of standup.elf
  (firmware/qemu/standup_main.c): exact IEEE bits of the sim_wip columns.
- steps/<target>_<precision>.txt: the semihosting output of step_bench.elf
  followed by the counting plugin's lines (instructions per interval).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
FW = ROOT / "build" / "firmware"
TARGETS = {"m4f": "Cortex-M4F (QEMU mps2-an386)", "m0p": "Cortex-M0+ (QEMU microbit, Cortex-M0)"}
PRECISIONS = ("float", "double")
# The columns of sim_wip's CSV, in the order standup_main.c writes them.
COLUMNS = ("t,psi,dpsi,theta_w,dtheta_w,psi_est,dpsi_est,theta_w_est,dtheta_w_est,"
           "psi_ref,dpsi_ref,ddpsi_ref,theta_w_ref,dtheta_w_ref,tau_w,tau_w_unsat,"
           "v_left_a,v_left_b,v_right_a,v_right_b,energy").split(",")
_DTYPE = {"float": ">u4", "double": ">u8"}
_REAL = {"float": np.float32, "double": np.float64}


def decode(hex_words: list[str], precision: str) -> np.ndarray:
    """IEEE bit patterns (hex) to float64 values (exact for float)."""
    bits = np.array([int(h, 16) for h in hex_words], dtype=np.uint64)
    if precision == "float":
        return bits.astype(np.uint32).view(np.float32).astype(np.float64)
    return bits.view(np.float64)


def read_standup(path: Path) -> dict[tuple[str, int], dict]:
    """{(case, order): {"precision", "status", column: array, "status_col": array}}."""
    runs: dict[tuple[str, int], dict] = {}
    cur = None
    rows: list[list[str]] = []
    for line in Path(path).read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "BEGIN":
            cur = (parts[1], int(parts[2]), parts[3])
            rows = []
        elif parts[0] == "S" and cur is not None:
            rows.append(parts[2:])
        elif parts[0] == "END" and cur is not None:
            case, order, precision = cur
            if (parts[1], int(parts[2])) != (case, order):
                raise ValueError(f"{path}: END {parts[1:3]} does not close BEGIN {cur}")
            n = int(parts[4])
            if n != len(rows):
                raise ValueError(f"{path}: {case} order {order}: {len(rows)} samples, END says {n}")
            ncol = len(COLUMNS)
            if any(len(r) != ncol + 1 for r in rows):
                raise ValueError(f"{path}: a sample line has the wrong number of fields")
            values = decode([h for r in rows for h in r[:ncol]], precision).reshape(len(rows), ncol)
            run = {name: values[:, i] for i, name in enumerate(COLUMNS)}
            run["status"] = np.array([int(r[ncol]) for r in rows])
            run["precision"] = precision
            run["run_status"] = int(parts[3])
            runs[(case, order)] = run
            cur = None
    if cur is not None:
        raise ValueError(f"{path}: run {cur} has no END (program died?)")
    return runs


def read_steps(path: Path) -> dict:
    """Per-step instruction counts of the controller, minus the marker overhead.

    Returns {"precision", "case", "calibration": array, "orders": {order: array},
    "status": {order: int}, "total": int}."""
    lines = Path(path).read_text().splitlines()
    head = lines[0].split()
    if head[0] != "BENCH":
        raise ValueError(f"{path}: not a step-bench output")
    precision = head[1]
    cal = int(head[2].split("=")[1])
    case = head[3].split("=")[1]
    orders, status = [], {}
    i = 1
    while i < len(lines) and lines[i].startswith("ORDER"):
        _, o, n, st = lines[i].split()
        orders.append((int(o), int(n)))
        status[int(o)] = int(st)
        i += 1
    counts, total, unmatched = [], None, None
    for line in lines[i:]:
        if line.startswith("total"):
            f = line.split()
            total, unmatched = int(f[1]), int(f[5])
        else:
            counts.append(int(line))
    if total is None:
        raise ValueError(f"{path}: the plugin's summary line is missing")
    expected = cal + sum(n for _, n in orders)
    if unmatched != 0 or len(counts) != expected:
        raise ValueError(f"{path}: {len(counts)} intervals ({unmatched} unmatched), expected {expected}")
    counts = np.array(counts, dtype=np.int64)
    calibration = counts[:cal]
    if np.any(calibration != calibration[0]):
        raise ValueError(f"{path}: the empty marker pair costs vary: {sorted(set(calibration))}")
    out, k = {}, cal
    for o, n in orders:
        out[o] = counts[k:k + n] - calibration[0]
        k += n
    return {"precision": precision, "case": case, "calibration": calibration, "orders": out,
            "status": status, "total": total}

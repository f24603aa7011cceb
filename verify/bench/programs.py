"""Whole programs in `make bench`: sim_wip vs the Python reference, the BIPED loop per cycle, generation times.

Instruction counts are callgrind's Ir (perf counters are not available in
every container); the generation times are wall-clock seconds of one run,
reported, never asserted.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .host import callgrind_inclusive
ROOT = Path(__file__).resolve().parents[2]

PY = sys.executable


def _total_ir(cmd: list[str], cwd: Path = ROOT) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *cmd], cwd=cwd, check=True,
                       capture_output=True, env=dict(os.environ, LD_BIND_NOW="1"))
        m = re.search(r"^summary:\s+(\d+)", out.read_text(), flags=re.M)
        return int(m.group(1))


def sim_wip_vs_python(psi_0: float = -0.349, t_f: float = 0.5, t_end: float = 1.5) -> dict:
    """Ir of build/double/sim_wip for one closed-loop run, and of the Python reference simulation of
    the same run (verify/reference/wip.simulate) minus the interpreter start and imports."""
    exe = ROOT / "build" / "double" / "sim_wip"
    with tempfile.TemporaryDirectory() as tmp:
        c = _total_ir([str(exe), "--psi0", str(psi_0), "--tf", str(t_f), "--t-end", str(t_end), "--order", "6",
                       "--out", str(Path(tmp) / "s.csv")])
    imports = "from verify.reference import wip as R; p = R.load_params()"
    base = _total_ir([PY, "-c", imports])
    full = _total_ir([PY, "-c", imports + f"; R.simulate(p, {psi_0}, {t_f}, 6, {t_end})"])
    return {"c_ir": c, "python_ir": full - base, "ratio": (full - base) / c}


def biped_per_cycle() -> dict:
    """biped_comp_step's inclusive Ir per cycle on the scenario, and with the gait twice as long."""
    res = {}
    for factor in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            params = tmp / "params"
            shutil.copytree(ROOT / "params", params)
            toml = params / "biped.toml"
            text = toml.read_text()
            m = re.search(r"^(steps\s*=\s*)(\d+)", text, flags=re.M)
            if not m:
                return {"error": "no [scenario] steps key in params/biped.toml"}
            toml.write_text(text[:m.start(2)] + str(int(m.group(2)) * factor) + text[m.end(2):])
            gen = tmp / "gen"
            subprocess.run([PY, "-m", "derive.generate", "--params", str(params), "--out", str(gen), "--module",
                            "common", "--module", "biped"], cwd=ROOT, check=True, capture_output=True)
            exe = tmp / "sim_biped"
            subprocess.run(["gcc", "-std=c99", "-O2", "-g", f"-I{gen}/double", f"-I{gen}/double/biped",
                            "-Iruntime_c/biped", "-Iruntime_c/common", f"{gen}/double/biped/biped_kernels.c",
                            "runtime_c/biped/biped_comp.c", "runtime_c/biped/sim_biped.c", "runtime_c/common/cli_parse.c",
                            "-lm", "-o", str(exe)], cwd=ROOT, check=True)
            csv = tmp / "out.csv"
            ir = callgrind_inclusive([str(exe), "--out", str(csv)])
            cycles = len(csv.read_text().splitlines()) - 1
            step = next((v for k, v in ir.items() if k == "biped_comp_step"), None)
            res[factor] = {"cycles": cycles, "step_ir": step, "per_cycle": step / cycles if step else None}
    a, b = res[1]["per_cycle"], res[2]["per_cycle"]
    res["change"] = abs(b - a) / a if a and b else None
    return res


def generation_times() -> dict:
    """Seconds: the whole project's generation into an empty folder, and a no-op `make` (nothing to do)."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([PY, "-m", "derive.generate", "--out", tmp], cwd=ROOT, check=True, capture_output=True)
        clean = time.perf_counter() - t0
    subprocess.run(["make", "-s"], cwd=ROOT, check=True, capture_output=True)   # bring everything up to date
    t0 = time.perf_counter()
    noop = subprocess.run(["make", "-s"], cwd=ROOT, check=True, capture_output=True, text=True)
    return {"generate_clean_s": clean, "noop_make_s": time.perf_counter() - t0,
            "noop_output": noop.stdout.strip()[:200]}


def markdown(sim: dict | None, biped: dict | None, gen: dict | None) -> str:
    lines = ["## Whole programs", ""]
    if sim:
        lines.append(f"- WIP closed loop (case psi_0 = -0.349 rad, t_f = 0.5 s, 1.5 s, order 6): compiled sim_wip "
                     f"{sim['c_ir']:,} Ir, the Python reference simulation of the same run {sim['python_ir']:,} Ir "
                     f"(interpreter start and imports subtracted): Python / C = {sim['ratio']:,.0f}")
    if biped:
        if "error" in biped:
            lines.append(f"- BIPED loop: {biped['error']}")
        else:
            a, b = biped[1], biped[2]
            lines.append(f"- BIPED loop (sim_biped, double, host): biped_comp_step {a['per_cycle']:,.0f} Ir per cycle "
                         f"over {a['cycles']:,} cycles; with the gait twice as long {b['per_cycle']:,.0f} Ir per cycle "
                         f"over {b['cycles']:,} cycles: change {100 * biped['change']:.2f} % "
                         f"({'constant per cycle (< 5 %)' if biped['change'] < 0.05 else 'NOT constant (>= 5 %)'})")
    if gen:
        lines.append(f"- Generation of the whole project into an empty folder: {gen['generate_clean_s']:.1f} s; "
                     f"a no-op `make`: {gen['noop_make_s']:.2f} s (output: {gen['noop_output'] or 'none'})")
    return "\n".join(lines) + "\n"

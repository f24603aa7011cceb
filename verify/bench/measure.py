"""Build, count and check one kernel unit: callgrind (gcc, clang), Cortex-M4F size, warnings, accuracy.

Instructions are callgrind's Ir inside ``bench_kernel`` (--toggle-collect),
split by object: own = the executable's code (the tool's function, inlined
or not), libm = everything in shared objects (sin, cos, sinh, ...).  Per
call = total / number of random states.  No timing anywhere.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import kernels as KN

WARN = ["-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wdouble-promotion"]
M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-O2", "-fno-math-errno",
       "-ffunction-sections", "-fdata-sections"]
DOUBLE_SYMBOLS = re.compile(r"^(__aeabi_d\w+|__aeabi_[fil]2d|__aeabi_d2\w+|__(add|sub|mul|div)df3|__extendsfdf2|"
                            r"__truncdfsf2|sin|cos|tan|sqrt|sinh|cosh|exp|pow|fabs|sincos|atan2|floor)$")

DRIVER = r"""
#include <stdio.h>
#include <string.h>
volatile real bench_sink;
int main(int argc, char **argv)
{
    static real ctx[64];
    bench_prepare(BENCH_PARAMS, ctx);
    const int dump = argc > 1 && strcmp(argv[1], "dump") == 0;
    const int n = dump ? BENCH_NSTATES : BENCH_NRANDOM;
    for (int i = 0; i < n; ++i) {
        real y[BENCH_NOUT];
        for (int j = 0; j < BENCH_NOUT; ++j) {
            y[j] = (real)0;
        }
        bench_kernel(ctx, BENCH_STATES[i], y);
        if (dump) {
            for (int j = 0; j < BENCH_NOUT; ++j) {
                printf("%.17g ", (double)y[j]);
            }
            printf("\n");
        } else {
            bench_sink = y[0];
        }
    }
    return 0;
}
"""


@dataclass
class Result:
    tool: str
    kernel: str
    mode: str
    precision: str
    ok: bool = True
    reason: str = ""
    own: dict = field(default_factory=dict)     # compiler -> Ir per call
    libm: dict = field(default_factory=dict)
    flops: int = 0
    text_m4f: int | None = None
    double_m4f: list = field(default_factory=list)
    m4f_note: str = ""
    warnings: int = 0
    gen_s: float = 0.0
    err_random: float = float("nan")     # max of kernels.error over the first seed's random states
    err_special: float = float("nan")    # ... over the special points
    # The same over every seed of kernels.SEEDS (first = err_random), and its geometric mean.
    err_seeds: list = field(default_factory=list)
    err_gmean: float = float("nan")
    # kernels.scaled_error (error in units of u x condition): each seed's max over its random states
    # (scaled_seeds), their median (scaled_random: what the goal judges), the max over all of them, and
    # the max over the special points.
    scaled_random: float = float("nan")
    scaled_max: float = float("nan")
    scaled_special: float = float("nan")
    scaled_seeds: list = field(default_factory=list)


def states_header(k: KN.Kernel, precision: str, rand: np.ndarray, special: np.ndarray, extra=()) -> str:
    """The states as a C table: the random ones (BENCH_NRANDOM, counted by callgrind), the special
    points, then ``extra`` (the other seeds' random states: dumped for accuracy, never counted)."""
    ct = "float" if precision == "float" else "double"
    suf = "f" if precision == "float" else ""
    rows = np.vstack([rand, special, *extra])

    def lit(v):
        v = float(np.float32(v)) if precision == "float" else float(v)
        return f"{v!r}{suf}" if v != 0 or True else "0"
    body = ",\n".join("    {" + ", ".join(lit(v) for v in r) + "}" for r in rows)
    params = [KN.plant()[str(s)] for s in KN.K.PARAMETERS]
    return (f"#define BENCH_NOUT {k.n_out}\n#define BENCH_NRANDOM {len(rand)}\n#define BENCH_NSTATES {len(rows)}\n"
            f"static const {ct} BENCH_STATES[{len(rows)}][{rows.shape[1]}] = {{\n{body}\n}};\n"
            f"static const {ct} BENCH_PARAMS[10] = {{{', '.join(lit(v) for v in params)}}};\n")


def count_flops(src: str, fn: str) -> int:
    """+ - * / and math calls in the body of ``fn`` (the tool's function) in the source text."""
    text = re.sub(r"/\*.*?\*/|//[^\n]*", "", src, flags=re.S)
    m = re.search(rf"\b{re.escape(fn)}\s*(<[^>]*>)?\s*\([^;{{]*\)\s*(const\s*)?\{{", text)
    if not m:
        return 0
    i, depth = m.end(), 1
    while depth and i < len(text):
        depth += {"{": 1, "}": -1}.get(text[i], 0)
        i += 1
    body = text[m.end():i]
    body = re.sub(r"\b\d+(\.\d*)?([eE][+-]?\d+)?[fFlL]?\b", "0", body)
    tokens = re.findall(r"[A-Za-z_]\w*|\d+|\+\+|--|->|[-+*/]|[()\[\],;=<>?:&|!{}]", body)
    types = {"double", "float", "real", "casadi_real", "Scalar", "ipc_real_t", "const", "casadi_int", "int"}
    n, prev = 0, ""
    for t in tokens:
        if t in "+-*/" and (re.match(r"\w", prev) and prev not in types and prev != "return" or prev in (")", "]")):
            n += 1
        elif re.match(r"(std::)?(sin|cos|tan|sqrt|sinh|cosh|exp|pow|fabs|sincos|atan2)f?$", t) and prev != "include":
            n += 1
        prev = t
    return n


def _callgrind_self(out: Path, exe: Path) -> tuple[int, int]:
    """(own, libm) self Ir of a raw callgrind output: split by object file."""
    names: dict[str, str] = {}
    own = other = 0
    ob = ""
    after_call = False
    exe_name = str(exe.resolve())
    for line in out.read_text().splitlines():
        if line.startswith("cob="):
            m = re.match(r"cob=\((\d+)\) (.*)", line)
            if m:
                names[m.group(1)] = m.group(2)
            continue
        if line.startswith("ob="):
            m = re.match(r"ob=\((\d+)\)(?: (.*))?", line)
            if m:
                if m.group(2):
                    names[m.group(1)] = m.group(2)
                ob = names.get(m.group(1), "")
            else:
                ob = line[3:]
            continue
        if line.startswith("calls="):
            after_call = True
            continue
        if not line or not (line[0].isdigit() or line[0] in "+-*"):
            continue
        if after_call:
            after_call = False
            continue
        parts = line.split()
        if len(parts) < 2:
            continue
        cost = int(parts[1])
        if os.path.realpath(ob) == exe_name or ob.endswith("/" + exe.name):
            own += cost
        else:
            other += cost
    return own, other


def callgrind(exe: Path) -> tuple[int, int]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        "--toggle-collect=bench_kernel", "--compress-strings=yes", str(exe), "run"],
                       check=True, capture_output=True, env=dict(os.environ, LD_BIND_NOW="1"))
        return _callgrind_self(out, exe)


def compilers(cpp: bool) -> dict[str, str]:
    found = {}
    for name, c, cxx in (("gcc", "gcc", "g++"), ("clang", "clang", "clang++")):
        exe = cxx if cpp else c
        if shutil.which(exe):
            found[name] = exe
    return found


def accuracy(res: Result, k: KN.Kernel, ys: list, rand, special, extra=()) -> None:
    """Fill the accuracy fields of ``res`` from the outputs ``ys`` at the rows (rand, special, *extra);
    keeps the per-state figures in res.per_state (not saved) for docs/bench_accuracy.md's analysis."""
    rows = np.vstack([rand, special, *extra])
    xr = np.float32(rows).astype(float) if res.precision == "float" else rows
    refs = [KN.reference(k.name, x) for x in xr]
    sens = KN.sensitivity_memo(k.name, rows)
    u = KN.UNIT_ROUNDOFF[res.precision]
    rel = np.array([KN.error(y, r) for y, r in zip(ys, refs)])
    scaled = np.array([KN.scaled_error(y, r, s, u) for y, r, s in zip(ys, refs, sens)])
    n, m = len(rand), len(special)
    seeds = [slice(0, n)] + [slice(n + m + i * n, n + m + (i + 1) * n) for i in range(len(extra))]
    res.err_random, res.err_special = float(np.max(rel[:n])), float(np.max(rel[n:n + m]))
    res.err_seeds = [float(np.max(rel[s])) for s in seeds]
    res.err_gmean = float(np.exp(np.mean(np.log(np.maximum(res.err_seeds, 1e-300)))))
    res.scaled_seeds = [float(np.max(scaled[s])) for s in seeds]
    res.scaled_random, res.scaled_max = float(np.median(res.scaled_seeds)), max(res.scaled_seeds)
    res.scaled_special = float(np.max(scaled[n:n + m]))
    res.per_state = {"rows": xr, "ys": np.asarray(ys, float), "refs": np.asarray(refs, float), "sens": sens,
                     "rel": rel, "scaled": scaled, "seeds": seeds}


def measure(res: Result, src: str, cpp: bool, fn: str, inc: list, k: KN.Kernel, rand, special,
            workdir: Path, extra=(), accuracy_only: bool = False) -> Result:
    """Everything of one (tool, kernel, mode, precision); ``accuracy_only``: gcc build and the accuracy
    fields only (verify/bench/sweep.py), no callgrind, clang, warnings or M4F."""
    ext = ".cc" if cpp else ".c"
    workdir.mkdir(parents=True, exist_ok=True)
    unit = workdir / f"unit{ext}"
    unit.write_text(src)
    (workdir / "states.h").write_text(states_header(k, res.precision, rand, special, extra))
    main = workdir / f"main{ext}"
    main.write_text(f'#include "unit{ext}"\n#include "states.h"\n' + DRIVER)
    incs = [f"-I{p}" for p in inc] + [f"-I{workdir}"]
    std = ["-std=c++14"] if cpp else ["-std=c99"]
    expanded = re.sub(r'#include "(/[^"]+\.c)"', lambda m: Path(m.group(1)).read_text(), src)
    res.flops = sum(count_flops(expanded, f) for f in ([fn] if isinstance(fn, str) else fn))
    # Warnings under the project's flags (the tool's unit alone, gcc).
    cc = compilers(cpp)
    if accuracy_only:
        cc = {"gcc": cc["gcc"]}
    if "gcc" in cc and not accuracy_only:
        w = subprocess.run([cc["gcc"], *std, *WARN, "-O2", *incs, "-c", str(unit), "-o", os.devnull],
                           capture_output=True, text=True)
        res.warnings = w.stderr.count("warning:")
        if w.returncode != 0:
            res.ok, res.reason = False, "does not compile: " + w.stderr.strip().splitlines()[-1][:100]
            return res
    for name, exe_cc in cc.items():
        exe = workdir / f"k_{name}"
        b = subprocess.run([exe_cc, *std, "-O2", "-g", *incs, str(main), "-lm", "-o", str(exe)],
                           capture_output=True, text=True)
        if b.returncode != 0:
            res.reason += f" {name}: build failed"
            continue
        if not accuracy_only:
            own, libm = callgrind(exe)
            res.own[name], res.libm[name] = own / len(rand), libm / len(rand)
        if name == "gcc":
            dump = subprocess.run([str(exe), "dump"], check=True, capture_output=True, text=True).stdout
            ys = [[float(v) for v in line.split()] for line in dump.splitlines()]
            accuracy(res, k, ys, rand, special, extra)
    if accuracy_only:
        return res
    # Cortex-M4F: .text of the unit, and any double operation it needs.
    arm = shutil.which("arm-none-eabi-g++" if cpp else "arm-none-eabi-gcc")
    if arm:
        obj = workdir / "m4f.o"
        b = subprocess.run([arm, *std, *M4F, *incs, "-c", str(unit), "-o", str(obj)], capture_output=True, text=True)
        if b.returncode == 0:
            # Only what bench_kernel reaches: a relocatable link with section garbage collection.
            part = workdir / "m4f_kernel.o"
            b = subprocess.run([arm, *M4F[:4], "-nostdlib", "-r", "-Wl,--gc-sections", "-Wl,-e,bench_kernel",
                                str(obj), "-o", str(part)], capture_output=True, text=True)
            obj = part
        if b.returncode == 0:
            size = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True).stdout
            res.text_m4f = sum(int(l.split()[1]) for l in size.splitlines() if l.startswith(".text"))
            und = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True).stdout
            res.double_m4f = sorted({l.split()[-1] for l in und.splitlines() if DOUBLE_SYMBOLS.match(l.split()[-1])})
        else:
            errs = [l for l in b.stderr.splitlines() if "error" in l] or ["build failed"]
            res.m4f_note = errs[0].split("error:")[-1].strip()[:60]
    return res

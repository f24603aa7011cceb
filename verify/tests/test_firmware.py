"""Firmware builds and emulated-MCU runs (issue 4): make firmware, make firmware-run.

Needs the cross tools (arm-none-eabi-gcc + newlib, qemu-system-arm,
sh4-linux-gnu-gcc); each test skips with the reason when one is missing
(.ci/run installs them).  The builds and runs are make targets under
build/firmware/, made here when missing or stale (about 40 s from scratch).
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from verify.firmware import biped as FB
from verify.firmware import compare as FC
from verify.firmware import ulp_envelope as UE
from verify.firmware.io import COLUMNS, read_standup, read_steps
from verify.firmware.steps import BUDGET_M4F_FLOAT, summarize
from verify.tests.conftest import ROOT, build_target
from verify.wip_runs import CASES, ORDERS, at, read_run

FW = ROOT / "build" / "firmware"
TOOLS = {"arm": "arm-none-eabi-gcc", "qemu": "qemu-system-arm", "sh": "sh4-linux-gnu-gcc"}


def needs(*tools):
    missing = [TOOLS[t] for t in tools if shutil.which(TOOLS[t]) is None]
    return pytest.mark.skipif(bool(missing), reason=f"not installed: {', '.join(missing)} (see .ci/run)")


def double_regex() -> re.Pattern:
    """FW_DOUBLE_RE of mk/firmware.mk, the pattern make firmware applies."""
    text = (ROOT / "mk" / "firmware.mk").read_text()
    m = re.search(r"^FW_DOUBLE_RE := (.*)$", text, re.M)
    return re.compile(m.group(1).replace("$$", "$"))


def undefined(obj: Path) -> list[str]:
    out = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], check=True, capture_output=True, text=True).stdout
    return [line.split()[-1] for line in out.splitlines() if line.strip()]


def defined(elf: Path) -> list[str]:
    out = subprocess.run(["arm-none-eabi-nm", str(elf)], check=True, capture_output=True, text=True).stdout
    return [line.split()[-1] for line in out.splitlines() if line.strip()]


M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]


# --- make firmware -----------------------------------------------------------------------

@needs("arm", "sh")
def test_float_m4f_build_has_no_double_precision():
    build_target("build/firmware/nm-check-m4f-float.txt")
    rx = double_regex()
    # sim_biped.o is the host CLI run on the target: it prints with %.17g, and
    # printf's varargs promote float to double by definition; it is not firmware.
    # cli_parse.o is its command-line parsing (strtod: double by definition).
    objs = sorted(o for o in (FW / "m4f" / "float" / "obj").glob("*.o") if o.name not in ("sim_biped.o", "cli_parse.o"))
    assert {o.name for o in objs} >= {"wip_controller.o", "wip_dynamics.o", "wip_trajectory.o", "wip_plant.o",
                                      "wip_standup.o", "startup.o", "standup_main.o", "step_bench_main.o",
                                      "wip_dynamics_params.o", "biped_kernels.o", "biped_comp.o"}
    for o in objs:
        und = undefined(o)
        assert not [s for s in und if rx.match(s)], f"{o.name} needs double precision: {und}"
    assert "sinf" in undefined(FW / "m4f" / "float" / "obj" / "wip_dynamics.o")   # the float libm is used
    for elf in ("standup.elf", "step_bench.elf"):
        syms = defined(FW / "m4f" / "float" / elf)
        assert not [s for s in syms if rx.match(s)], f"{elf} links double precision"
    # ... while the double M4F build does need the soft-double helpers: the check can see them.
    build_target("build/firmware/m4f/double/standup.elf")
    syms = defined(FW / "m4f" / "double" / "standup.elf")
    assert "__aeabi_dmul" in syms and "sin" in syms


@needs("arm")
def test_the_double_check_catches_a_stray_double_literal(tmp_path):
    src = tmp_path / "stray.c"
    src.write_text("float tenth(float x) { return x * 0.1; }\nfloat s(float x);\n")
    base = ["arm-none-eabi-gcc", *M4F, "-std=c99", "-O2", "-c", str(src), "-o", str(tmp_path / "stray.o")]
    strict = subprocess.run(base + ["-Wdouble-promotion", "-Werror"], capture_output=True, text=True)
    assert strict.returncode != 0 and "double-promotion" in strict.stderr
    subprocess.run(base, check=True)
    hits = [s for s in undefined(tmp_path / "stray.o") if double_regex().match(s)]
    assert "__aeabi_f2d" in hits and "__aeabi_dmul" in hits


@needs("sh")
def test_sh2_objects_pass_the_sh2_isa_check(tmp_path):
    build_target("build/firmware/size.md")
    for p in ("float", "double"):
        for name in ("wip_controller", "wip_dynamics", "wip_trajectory", "wip_plant", "wip_standup"):
            obj = FW / "sh2" / p / f"{name}.o"
            assert obj.exists() and obj.stat().st_size > 0, obj
            head = obj.read_bytes()[:6]
            assert head[:4] == b"\x7fELF" and head[5] == 2, f"{obj} is not big-endian ELF"
    # The check is real: an SH-4-only instruction is rejected, an SH-2 one accepted.
    for insn, ok in (("shld r1,r2", False), ("shll r1", True)):
        s = tmp_path / "t.s"
        s.write_text(f"\t.text\n\t{insn}\n")
        r = subprocess.run(["sh4-linux-gnu-as", "--isa=sh2", "-big", str(s), "-o", str(tmp_path / "t.o")],
                           capture_output=True, text=True)
        assert (r.returncode == 0) == ok, (insn, r.stderr)


@needs("arm", "sh")
def test_size_table_covers_every_target_and_precision():
    build_target("build/firmware/size.md")
    text = (FW / "size.md").read_text()
    for name in ("Cortex-M4F", "Cortex-M0+", "SH-2"):
        for p in ("float", "double"):
            assert re.search(rf"^\| {re.escape(name)}[^|]* \| {p} \| [\d,]+ / \d+ / \d+ \|", text, re.M), (name, p)


# --- make firmware-run -------------------------------------------------------------------

@needs("arm", "qemu")
def test_fault_handler_exits_through_semihosting(tmp_path):
    """A fault ends QEMU with a non-zero status and a message instead of a hang."""
    src = tmp_path / "fault.c"
    src.write_text("int main(void);\nint main(void) { __asm__ volatile(\"udf #0\"); return 0; }\n")
    elf = tmp_path / "fault.elf"
    subprocess.run(["arm-none-eabi-gcc", *M4F, "-std=c99", "-O2", "--specs=rdimon.specs", "-nostartfiles",
                    f"-L{ROOT / 'firmware' / 'qemu'}", f"-T{ROOT / 'firmware' / 'qemu' / 'mps2_an386.ld'}",
                    str(src), str(ROOT / "firmware" / "qemu" / "startup.c"), "-o", str(elf)], check=True)
    r = subprocess.run(["timeout", "30", "qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
                        "-serial", "none", "-semihosting-config", "enable=on,target=native", "-kernel", str(elf)],
                       capture_output=True, text=True)
    assert r.returncode not in (0, 124), "a fault must exit, neither succeed nor hang"
    assert "FAULT: exception 03" in r.stdout + r.stderr   # UDF escalates to HardFault (no UsageFault enabled)


@pytest.fixture(scope="module")
def emulated():
    build_target("build/firmware/compare.md")
    return FC.compare_all(FW / "run", ROOT / "build" / "runs")


@needs("arm", "qemu")
def test_emulated_standup_matches_host_and_stands_up(emulated):
    assert len(emulated) == 2 * 2 * len(CASES) * len(ORDERS)
    for r in emulated:
        assert "missing" not in r, r
        assert not r["problems"], (r["target"], r["precision"], r["case"], r["order"], r["problems"])
        assert r["samples"] == r["host_samples"]
        assert abs(r["psi_tf"]) < FC.UPRIGHT
    # double: within the rounding envelope of the run until a sensor reading differs (H21; the derivation,
    # K and the figures are in verify/firmware/ulp_envelope.py; it replaces a fixed 1e-8 rad)
    build_target(UE.REPLAY)
    build_target(UE.REPLAY_LIBM_UP)
    for target in ("m4f", "m0p"):
        runs = read_standup(FW / "run" / f"{target}_double.txt")
        for case, v in CASES.items():
            for order in ORDERS:
                host = read_run(ROOT / "build" / "runs" / "double" / f"{case}_order{order}.csv")
                res = UE.rounding_excess(runs[(case, order)], host, UE.envelope(host, ROOT))
                assert res["excess"] < 1.0, (target, case, order, res)
                # a reading flips with probability ~ |d psi'| / LSB per step: < 1e-3 over the stand-up,
                # whose envelope is below 1e-10 rad
                assert res["first_reading_difference"] > at(host, v["t_f"]), (target, case, order, res)


@needs("arm", "qemu")
def test_rounding_envelope_is_the_open_loop_growth_and_rejects_what_it_should(emulated):
    """The double envelope (verify/firmware/ulp_envelope.py) grows at the upright pendulum's open-loop
    pole, and a difference beyond it is reported: a torque a fixed 1e-13 relative (450 ulp) or
    1e-15 N m (about 5 ulp) off at every step, a psi twice the tolerance off."""
    from verify.clib import wip as clib
    build_target(UE.REPLAY)
    build_target(UE.REPLAY_LIBM_UP)
    build_target("build/double/libwip.so")
    lib = clib.load("double")
    eps = 1e-6
    jac = np.zeros((4, 4))
    for j in range(4):
        x = np.zeros(4)
        x[j] = eps
        hi = [x[2], x[3], *lib.forward_dynamics(x[:2], x[2:], 0.0)]
        x[j] = -eps
        lo = [x[2], x[3], *lib.forward_dynamics(x[:2], x[2:], 0.0)]
        jac[:, j] = (np.array(hi) - np.array(lo)) / (2 * eps)
    lam = max(np.linalg.eigvals(jac).real)
    case, order = "experiment", 5
    host = read_run(ROOT / "build" / "runs" / "double" / f"{case}_order{order}.csv")
    env = UE.envelope(host, ROOT)
    t = host["t"]
    late = t > 1.0
    rate = np.polyfit(t[late], np.log(env[late]), 1)[0]
    assert 6.0 < lam < 10.0 and abs(rate - lam) < 0.02 * lam, (rate, lam)     # 7.84 1/s both
    target = read_standup(FW / "run" / "m4f_double.txt")[(case, order)]
    assert UE.rounding_excess(target, host, env)["excess"] < 1.0

    def excess(psi):
        run = dict(target, psi=psi)
        return UE.rounding_excess(run, host, env)["excess"]

    exe = ROOT / UE.REPLAY
    assert excess(UE.replay(exe, host["psi"][0], host["tau_w"] * (1 + 1e-13))) > 10.0
    assert excess(UE.replay(exe, host["psi"][0], host["tau_w"] + 1e-15)) > 1.0
    k = 2000
    bumped = target["psi"].copy()
    bumped[k:] += 2 * (UE.K * env[k:] + np.spacing(np.abs(host["psi"][k:])))
    assert excess(bumped) >= 1.0


@needs("arm", "qemu")
def test_comparison_rejects_what_it_should(emulated):
    """The comparison is not vacuous: a deviation beyond the tolerance, a rate that is
    not whole gyro counts, a robot that does not stand up are all reported."""
    runs = read_standup(FW / "run" / "m4f_float.txt")
    case, order = "simulation", 6
    host = read_run(ROOT / "build" / "runs" / "float" / f"{case}_order{order}.csv")
    t_f = CASES[case]["t_f"]
    assert not FC.compare_run(runs[(case, order)], host, t_f)["problems"]

    def mutated(col, k, delta):
        r = {c: v.copy() if isinstance(v, np.ndarray) else v for c, v in runs[(case, order)].items()}
        r[col][k:] += delta
        return FC.compare_run(r, host, t_f)["problems"]

    k = 700
    assert mutated("psi", k, 2 * FC.psi_tolerance(host["t"][-1]))
    assert mutated("dpsi_est", k, 0.5 * FC.GYRO_LSB)
    assert mutated("dpsi_est", k, 2 * FC.GYRO_LSB)              # a 2-count offset is no rounding flip
    assert mutated("psi", 0, 0.05) and any("upright" in p for p in mutated("psi", 0, 0.05))
    assert set(COLUMNS) <= set(runs[(case, order)])


@needs("arm", "qemu")
def test_instructions_per_step_budget_and_exactness():
    build_target("build/firmware/steps.md")
    rows = {(r["target"], r["precision"], r["order"]): r for r in summarize(FW / "steps")}
    assert len(rows) == 8
    for r in rows.values():
        assert r["status"] == 0 and r["steps"] == 1501 and r["min"] > 0
    for order in ORDERS:
        assert rows[("m4f", "float", order)]["max"] < BUDGET_M4F_FLOAT
        for t in ("m4f", "m0p"):
            assert rows[(t, "double", order)]["mean"] > rows[(t, "float", order)]["mean"]
        assert rows[("m0p", "float", order)]["mean"] > rows[("m4f", "float", order)]["mean"]   # soft float
    # The plugin is exact: the empty marker pair costs the instructions of
    # fw_marker_begin (up to its return) plus the call of fw_marker_end.
    for t in ("m4f", "m0p"):
        elf = FW / t / "float" / "step_bench.elf"
        dis = subprocess.run(["arm-none-eabi-objdump", "-d", "--disassemble=fw_marker_begin", str(elf)],
                             check=True, capture_output=True, text=True).stdout
        body = [ln for ln in dis.splitlines() if re.match(r"^\s+[0-9a-f]+:\s", ln) and ".word" not in ln]
        assert read_steps(FW / "steps" / f"{t}_float.txt")["calibration"][0] == len(body) + 1


@needs("arm", "qemu")
def test_step_counts_repeat_exactly(tmp_path):
    build_target("build/firmware/steps.md")
    elf = FW / "m4f" / "float" / "step_bench.elf"
    syms = dict((ln.split()[2], ln.split()[0]) for ln in subprocess.run(
        ["arm-none-eabi-nm", str(elf)], check=True, capture_output=True, text=True).stdout.splitlines()
        if len(ln.split()) == 3)
    out = tmp_path / "counts.txt"
    subprocess.run(["timeout", "120", "qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
                    "-serial", "none", "-semihosting-config", "enable=on,target=native", "-plugin",
                    f"{FW / 'insn_count.so'},begin=0x{syms['fw_marker_begin']},end=0x{syms['fw_marker_end']},out={out}",
                    "-kernel", str(elf)], check=True, capture_output=True)
    again = [ln for ln in out.read_text().splitlines() if not ln.startswith("total")]
    before = [ln for ln in (FW / "steps" / "m4f_float.txt").read_text().splitlines()
              if ln.strip().isdigit()]
    assert again == before


@needs("arm", "qemu")
def test_integration_example_stands_up():
    build_target("build/firmware/example/ran.txt")
    assert "ok" in (FW / "example" / "ran.txt").read_text()


@needs("arm", "qemu")
def test_biped_loop_on_emulated_m4f_matches_host():
    build_target("build/firmware/biped.md")
    all_rows = FB.compare(FW / "biped", ROOT / "build" / "runs")
    assert len(all_rows) == 2 * len(FB.VARIANTS)
    for paths in {r["paths"] for r in all_rows}:      # the paper's paths and the look-ahead loop's
        rows = {r["precision"]: r for r in all_rows if r["paths"] == paths}
        for p in ("float", "double"):
            r = rows[p]
            assert not r["problems"], (paths, p, r["problems"])
            assert r["cycles"] > 1000 and r["max_rel"] <= r["tol"] <= 2 * FB.REL_LA[p]
            assert r["ff"]["min"] > 0 and r["fb"]["min"] > 0
        assert rows["double"]["ff"]["mean"] > rows["float"]["ff"]["mean"]
    la = [r for r in all_rows if "pose_next" in r]
    assert len(la) == 2 and all(0 < r["pose_next"]["min"] < r["fb"]["min"] for r in la)
    # the look-ahead program runs the FB stage's PI (K_int = control.fb_K_int) as the host's loop does: its FB
    # moments are far (> 10 x the tolerance) from the same loop without the PI
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        no_pi = Path(tmp) / "la0.csv"
        subprocess.run([str(build_target("build/double/sim_biped")), "--lookahead", "--fb-K-int", "0", "--out",
                        str(no_pi)], check=True)
        h0 = FB.read_csv(no_pi)
    # the look-ahead loop's whole cycle: its stages plus the full model's leg IK and reactions, each call counted
    full = {r["precision"]: r for r in FB.full_cycle(FW / "biped", all_rows)}
    for p in ("float", "double"):
        r = full[p]
        assert not r["problems"], (p, r["problems"])
        assert 0 < r["leg_ik"]["min"] <= r["leg_ik"]["max"] < r["ground_reaction_bd"]["min"]
        assert r["cycle"] == pytest.approx(r["ff"] + r["fb"] + 6 * r["leg_ik"]["mean"] + 4 * r["ground_reaction_bd"]["mean"])
    assert full["double"]["cycle"] > 10 * full["float"]["cycle"]      # soft double on the single-precision FPU
    for p in ("float", "double"):
        t = FB.read_csv(FW / "biped" / f"m4f_la_{p}.csv")
        diff = float(np.max(np.abs(t["fb_M_pend"] - h0["fb_M_pend"])) / max(1.0, float(np.max(np.abs(h0["fb_M_pend"])))))
        assert diff > 10 * 2 * FB.REL_LA[p], (p, diff)
    # the bound used is the one of the host tests
    from verify.tests import test_biped_loop as T
    assert FB.REL == {"float": T.REL_FLOAT, "double": T.REL_DOUBLE}
    from verify.tests import test_biped_lookahead as TL
    assert FB.REL_LA == {"float": TL.REL_FLOAT, "double": TL.REL_DOUBLE}

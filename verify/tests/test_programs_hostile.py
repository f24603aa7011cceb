"""Every compiled program with a main() in runtime_c/ (sim_wip, mc_wip, wip_longrun, sim_biped, sim_biped_run)
against hostile command lines: each numeric option and argument with an empty value, trailing characters,
NaN, +-inf, 1e400 (overflow), 1e-400 (underflow), a leading blank, a newline, a huge integer, a fraction where
an integer is due, a negative value where none is allowed, beyond its range; each choice with a word it does
not know; the compound values (--scale NAME=FACTOR, --push T,DPSI) broken in each part; a missing value; an
unknown option.  Each must exit 2 with ONE line on stderr naming the program, the option and the value (as
runtime_c/common/cli_parse.h shows it) and what is allowed, and leave no output file (nor its .tmp) and
nothing on stdout.  --help prints every option on stdout and exits 0; a valid short run still works.
"""
from __future__ import annotations

import subprocess

import pytest

from verify.tests.conftest import build_target

REAL_BAD = ["", "1x", "nan", "-nan", "inf", "-inf", "1e400", "-1e400", "1e-400", " 1", "1\n2", "0x", "--", "1e300",
            "-1e300", "9" * 200]
INT_BAD = ["", "1x", "1.5", "1e3", "nan", "inf", " 1", "0x10", "99999999999999999999", "-99999999999999999999",
           "9223372036854775808", "1e400"]
CHOICE_BAD = ["", "2", "nan", "PAPER", "exact ", "1.0"]

# program -> (make target, valid arguments, output: "file" (--out) or "stdout", {option: (kind, lo)})
PROGRAMS = {
    "sim_wip": ("build/double/sim_wip", ["--t-end", "0.01"], "file", {
        "--psi0": ("real", -1.5), "--tf": ("real", 0.001), "--t-end": ("real", 0.0), "--seat": ("real", 0.001),
        "--gyro-bias": ("real", -32.767), "--gyro-noise": ("real", 0.0), "--mu": ("real", 0.0),
        "--seed": ("int", 1), "--order": ("choice", None), "--machine": ("choice", None), "--tvlqr": ("choice", None),
        "--check-limits": ("choice", None), "--voltage-limit": ("choice", None)}),
    "mc_wip": ("build/double/mc_wip", ["--controller", "paper", "--first", "1", "--count", "1"], "stdout", {
        "--psi0": ("real", -1.5), "--tf": ("real", 0.001), "--mu": ("real", 0.0), "--first": ("int", 1),
        "--count": ("int", 0), "--controller": ("choice", None)}),
    "sim_biped": ("build/double/sim_biped", ["--lookahead"], "file", {"--fb-K-int": ("real", 0.0)}),
    "sim_biped_run": ("build/double/sim_biped_run", ["--gait", "GAIT", "--samples", "5"], "file", {
        "--K_M": ("real", 0.0), "--fb-K-int": ("real", 0.0), "--samples": ("int", 1), "--lookahead": ("choice", None),
        "--ff-stab": ("choice", None)}),
}
CUSTOM_BAD = {  # sim_wip's compound and special values
    "--scale": ["", "M_g", "M_g=", "=1.1", "mass=2", "M_g=nan", "M_g=inf", "M_g=1e400", "M_g=-1", "M_g=0", "M_g=1x",
                "M_g= 1", "M_g=1e9", "M_g=1000,", "l_g=1000.5", "c_w=0"],
    "--motor-lag": ["", "nan", "inf", "-1", "5e-5", "2", "1e400", "0.01x"],
    "--push": ["", "1", "1,", ",1", "nan,1", "1,inf", "-1,0", "1,1x", "1e400,0", "1,1e400", "1,2,3", "1;2"],
}


def shown(value: str) -> str:
    """The value as cli_parse.h prints it: control and non-ASCII bytes as \\xNN, cut after 64 bytes."""
    b = value.encode()
    s = "".join(chr(c) if 0x20 <= c < 0x7F and c != 0x5C else f"\\x{c:02X}" for c in b[:64])
    return s + ("..." if len(b) > 64 else "")


@pytest.fixture(scope="module")
def exes():
    out = {name: build_target(t) for name, (t, _, _, _) in PROGRAMS.items()}
    out["wip_longrun"] = build_target("build/double/wip_longrun")
    out["gait"] = build_target("build/gait/run6.csv")
    return out


def args_of(name, exes, extra, out):
    base = [str(exes["gait"]) if a == "GAIT" else a for a in PROGRAMS[name][1]]
    return [str(exes[name]), *base, *(["--out", str(out)] if PROGRAMS[name][2] == "file" else []), *extra]


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def assert_rejected(r, prog, opt, value, out, allowed="allowed: "):
    lines = r.stderr.splitlines()
    assert r.returncode == 2, (opt, value, r.returncode, r.stderr)
    assert len(lines) == 1 and r.stderr.endswith("\n"), (opt, value, r.stderr)
    line = lines[0]
    assert line.startswith(f"{prog}: ") and opt in line and allowed in line, (opt, value, line)
    if value is not None:
        assert f"'{shown(value)}'" in line, (opt, value, line)
    assert r.stdout == "", (opt, value, r.stdout[:200])
    if out is not None:
        assert not out.exists() and not out.with_name(out.name + ".tmp").exists(), (opt, value)


def cases():
    for name, (_, _, _, opts) in PROGRAMS.items():
        for opt, (kind, lo) in opts.items():
            bad = {"real": REAL_BAD, "int": INT_BAD, "choice": CHOICE_BAD}[kind]
            if kind in ("real", "int") and lo is not None and lo >= 0:
                bad = bad + ["-1"]
            if kind == "int":
                bad = bad + ["4294967296"] + (["100001"] if opt == "--samples" else [])   # beyond uint32, GAIT_MAX_ROWS
            for v in bad:
                yield name, opt, v
    for opt, bad in CUSTOM_BAD.items():
        for v in bad:
            yield "sim_wip", opt, v


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_hostile_values_are_one_line_exit_2_nothing_written(tmp_path, exes, name):
    out = tmp_path / "out.csv"
    n = 0
    for prog, opt, value in cases():
        if prog != name:
            continue
        r = run(args_of(name, exes, [opt, value], out))
        sub = value            # --push names its part (--push T, --push DPSI) and shows that part's value
        if opt == "--push" and "--push DPSI" in r.stderr:
            sub = value.split(",", 1)[1]
        elif opt == "--push" and "--push T" in r.stderr:
            sub = value.split(",", 1)[0]
        assert_rejected(r, name, opt, sub, out)
        n += 1
    assert n >= 10


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_missing_value_and_unknown_option(tmp_path, exes, name):
    out = tmp_path / "out.csv"
    for opt in PROGRAMS[name][3]:
        r = run(args_of(name, exes, [opt], out))                 # the value missing at the end
        assert_rejected(r, name, opt, None, out)
        assert "missing value" in r.stderr
        if PROGRAMS[name][2] == "file":                          # the next word is an option: missing too
            r = run([*args_of(name, exes, [], out)[:-2], opt, "--out", str(out)])
            assert_rejected(r, name, opt, None, out)
    r = run(args_of(name, exes, ["--bogus", "1"], out))
    assert_rejected(r, name, "--bogus", None, out)
    assert "unknown option" in r.stderr
    r = run(args_of(name, exes, ["stray"], out))
    assert_rejected(r, name, "'stray'", None, out)


def test_required_options_and_cross_checks(tmp_path, exes):
    out = tmp_path / "out.csv"
    r = run([str(exes["sim_biped_run"]), "--gait", str(exes["gait"])])
    assert_rejected(r, "sim_biped_run", "--out", None, None, allowed="missing (required); usage: sim_biped_run --gait")
    r = run([str(exes["sim_biped_run"]), "--gait", "", "--out", str(out)])
    assert_rejected(r, "sim_biped_run", "--gait", "", out)
    r = run(args_of("sim_wip", exes, ["--tvlqr", "1", "--order", "6"], out))    # --tvlqr 1 needs --order exact
    assert_rejected(r, "sim_wip", "--tvlqr", "1", out)
    r = run(args_of("sim_wip", exes, ["--out", ""], out))
    assert_rejected(r, "sim_wip", "--out", "", out)
    r = run(args_of("mc_wip", exes, ["--first", "4294967295", "--count", "2"], None))   # the last seed beyond uint32
    assert_rejected(r, "mc_wip", "--count", "2", None)
    r = run(args_of("mc_wip", exes, ["--first", "4294967295", "--count", "1"], None))
    assert r.returncode == 0 and r.stdout.splitlines()[1].startswith("4294967295,paper,"), r.stderr


def test_positional_steps_of_wip_longrun(exes):
    exe = str(exes["wip_longrun"])
    for v in INT_BAD + ["0", "-1", "1000000000000000"]:
        r = run([exe, v])
        assert_rejected(r, "wip_longrun", "STEPS", v, None)
    r = run([exe, "10", "20"])
    assert_rejected(r, "wip_longrun", "STEPS", "20", None)
    r = run([exe, "1000"])
    assert r.returncode == 0 and "1000 steps" in r.stdout and ", 0 failed checks" in r.stdout, r.stdout + r.stderr


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_help_names_every_option_and_valid_run_works(tmp_path, exes, name):
    r = run([str(exes[name]), "--help"])
    assert r.returncode == 0 and r.stderr == "" and r.stdout.startswith(f"usage: {name} ")
    for opt in list(PROGRAMS[name][3]) + (list(CUSTOM_BAD) if name == "sim_wip" else []):
        assert f"\n  {opt} " in r.stdout, opt
    out = tmp_path / "out.csv"
    r = run(args_of(name, exes, [], out))
    assert r.returncode == 0 and r.stderr == "", r.stderr
    if PROGRAMS[name][2] == "file":
        assert out.exists() and not out.with_name(out.name + ".tmp").exists() and len(out.read_text().splitlines()) > 1
    else:
        assert len(r.stdout.splitlines()) == 2


def test_float_build_rejects_what_a_float_cannot_hold(tmp_path):
    """The float sim_wip: a value beyond FLT_MAX never reaches a (float) conversion (undefined behaviour)."""
    exe = build_target("build/float/sim_wip")
    out = tmp_path / "o.csv"
    for opt, v in (("--t-end", "1e39"), ("--mu", "3.5e38"), ("--gyro-noise", "1e300"), ("--scale", "M_g=1e39")):
        r = run([str(exe), opt, v, "--out", str(out)])
        assert_rejected(r, "sim_wip", opt, v, out)

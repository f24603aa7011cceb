"""The WIP parameter set (params/wip.toml): schema and loader.

Symbols follow Kimura et al. Table 2.  Loading returns plain floats; the
symbolic model (derive/wip/kimura.py) folds them in as constants.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..params import Key, ParamError, check_sections, check_table, check_value, nonnegative, positive, read_toml
from .limits import SCHEMA as LIMITS_SCHEMA, check_section as check_limits_section

SCHEMA: dict[str, dict[str, Key]] = {
    "plant": {
        "M_g": positive("kg", "body mass"),
        "m_w": positive("kg", "mass of both wheels"),
        "l_g": positive("m", "axle to body CoG"),
        "r_w": positive("m", "wheel radius"),
        "I_yy": positive("kg m^2", "body pitch inertia about its CoG"),
        "I_wa": positive("kg m^2", "inertia of both wheels about the axle"),
        "I_ra": nonnegative("kg m^2", "inertia of all motor rotors"),
        "gamma": positive("-", "gear reduction ratio"),
        "c_w": nonnegative("N m s/rad", "axle viscosity"),
        "g": positive("m/s^2", "gravity"),
    },
    "control": {
        "K_p": positive("1/s^2", "position gain on psi, Kimura (18)"),
        "K_v": positive("1/s", "velocity gain on psi, Kimura (18)"),
        "period": positive("s", "control period", maximum=0.1),
        "tau_max": positive("N m", "wheel torque saturation, both wheels"),
        "psi_domain": positive("rad", "|psi| limit of the inverse dynamics (21)", maximum=3.14159),
    },
    "sensors": {
        "gyro_lsb": positive("rad/s", "gyro rate per LSB"),
        "encoder_counts": Key("counts/rev", "encoder counts per motor-shaft revolution",
                              kind="int", minimum=1),
    },
    "motor": {
        "k_t": positive("N m/A", "torque constant of one motor"),
        "k_e": positive("V s/rad", "back-EMF constant of one motor"),
        "R_a": positive("ohm", "armature resistance of one motor"),
        "V_supply": positive("V", "supply voltage, output clamp"),
        "V_bias": nonnegative("V", "alpha of Kimura Fig. 8 (pair differs by 2 alpha)"),
    },
    "simulation": {
        "dt_plant": positive("s", "RK4 step of the plant", maximum=0.01),
    },
    # issue 10: the robot's limits (derive/wip/limits.py) and the plant's realism (sim_wip, mc_wip)
    "limits": LIMITS_SCHEMA,
    "realism": {
        "motor_lag": nonnegative("s", "motor electrical time constant L/R (first-order torque lag)", maximum=0.1),
        "motor_lag_spread": nonnegative("-", "Monte Carlo: lag drawn in [1 - this, 1 + this] x motor_lag",
                                        maximum=1.0),
        "gyro_bias": nonnegative("rad/s", "gyro bias (Monte Carlo: uniform in +-this)"),
        "gyro_noise": nonnegative("rad/s", "gyro white noise, rms per reading"),
        "param_spread": nonnegative("-", "Monte Carlo: each physical parameter off by up to +-this (relative)",
                                    maximum=0.5),
        "slip_max": positive("m", "Monte Carlo success: the wheel slips by at most this on the floor"),
    },
}

CASE_SCHEMA: dict[str, Key] = {
    "name": Key("", "case name", kind="str"),
    "psi_0": Key("rad", "seated angle at t = 0", minimum=-1.5, maximum=1.5),
    "t_f": positive("s", "stand-up time"),
    "t_end": positive("s", "simulated time"),
}


MISMATCH_SCHEMA: dict[str, Key] = {
    "name": Key("", "run name (file build/runs/double/mismatch_<name>.csv)", kind="str"),
    "label": Key("", "legend of the report", kind="str"),
    "case": Key("", "name of a [[case]]", kind="str"),
    "scale": Key("", "true parameter / model parameter, per [plant] key", kind="table"),
    "motor_lag": nonnegative("s", "first-order motor torque lag of the true robot"),
}


@dataclass(frozen=True)
class WipParams:
    path: Path
    plant: dict[str, float]
    control: dict[str, float]
    sensors: dict[str, Any]
    motor: dict[str, float]
    simulation: dict[str, float]
    limits: dict[str, float]
    realism: dict[str, float]
    cases: list[dict[str, Any]]
    mismatch: list[dict[str, Any]]


def load(path: str | Path) -> WipParams:
    """Read and check params/wip.toml; raise ParamError with a one-line message."""
    path = Path(path)
    data = read_toml(path)
    sections = check_sections(path, data, SCHEMA, extra=("case", "mismatch"))
    raw_cases = data.get("case", [])
    if not isinstance(raw_cases, list) or not raw_cases:
        raise ParamError(f"{path}: key 'case': missing; expected at least one [[case]] table")
    cases = [check_table(path, f"case[{i}]", c, CASE_SCHEMA) for i, c in enumerate(raw_cases)]
    for i, c in enumerate(cases):
        if c["t_end"] < c["t_f"]:
            raise ParamError(f"{path}: key 'case[{i}].t_end': value {c['t_end']!r} is out of range; "
                             f"allowed: >= t_f = {c['t_f']:g} [s]")
    for i, c in enumerate(cases):
        dom = sections["control"]["psi_domain"]
        if abs(c["psi_0"]) > dom:
            raise ParamError(f"{path}: key 'case[{i}].psi_0': value {c['psi_0']!r} is out of range; "
                             f"allowed: abs(psi_0) <= control.psi_domain = {dom:g} [rad]")
        if c["t_f"] < sections["control"]["period"]:
            raise ParamError(f"{path}: key 'case[{i}].t_f': value {c['t_f']!r} is out of range; "
                             f"allowed: >= control.period = {sections['control']['period']:g} [s]")
    names = [c["name"] for c in cases]
    for i, c in enumerate(cases):
        if not c["name"].isidentifier() or c["name"] in names[:i]:
            raise ParamError(f"{path}: key 'case[{i}].name': value {c['name']!r} is not allowed; "
                             f"allowed: a unique identifier (letters, digits, _)")
    mismatch = [check_table(path, f"mismatch[{i}]", t, MISMATCH_SCHEMA)
                for i, t in enumerate(data.get("mismatch", []))]
    for i, mm in enumerate(mismatch):
        where = f"mismatch[{i}]"
        if not mm["name"].isidentifier() or mm["name"] in [x["name"] for x in mismatch[:i]]:
            raise ParamError(f"{path}: key '{where}.name': value {mm['name']!r} is not allowed; "
                             f"allowed: a unique identifier (letters, digits, _)")
        if mm["case"] not in names:
            raise ParamError(f"{path}: key '{where}.case': value {mm['case']!r} is not allowed; "
                             f"allowed: one of {', '.join(names)}")
        for k, v in mm["scale"].items():
            key = Key("-", f"factor on plant.{k}", minimum=0.0, exclusive_min=True)
            if k not in SCHEMA["plant"]:
                raise ParamError(f"{path}: key '{where}.scale.{k}': unknown key; allowed keys: "
                                 f"{', '.join(sorted(SCHEMA['plant']))}")
            mm["scale"][k] = check_value(path, f"{where}.scale.{k}", key, v)
    ctl = sections["control"]
    dtp = sections["simulation"]["dt_plant"]
    ratio = ctl["period"] / dtp
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ParamError(f"{path}: key 'simulation.dt_plant': value {dtp!r} is not allowed; "
                         f"allowed: control.period / dt_plant must be a whole number")
    check_limits_section(path, sections["limits"], ctl, sections["motor"], sections["sensors"])
    return WipParams(path=path, cases=cases, mismatch=mismatch, **sections)


def make_fragment(params: WipParams) -> str:
    """The runs of `make` as make variables (build/wip_cases.mk): one source, params/wip.toml."""
    lines = [f"# Generated from {params.path} by python -m derive.wip.params; do not edit.",
             f"WIP_CASES := {' '.join(c['name'] for c in params.cases)}"]
    for c in params.cases:
        lines.append(f"case_args_{c['name']} := --psi0 {c['psi_0']!r} --tf {c['t_f']!r} --t-end {c['t_end']!r}")
    lines.append(f"WIP_MISMATCH := {' '.join(m['name'] for m in params.mismatch)}")
    for mm in params.mismatch:
        scale = " ".join(f"--scale {k}={v!r}" for k, v in mm["scale"].items())
        lines.append(f"mismatch_case_{mm['name']} := {mm['case']}")
        lines.append(f"mismatch_args_{mm['name']} := {scale} --motor-lag {mm['motor_lag']!r}".replace("  ", " "))
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """python -m derive.wip.params PARAMS.toml OUT.mk: check the file, write the make fragment."""
    import sys

    from ..codegen import write_atomic
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m derive.wip.params PARAMS.toml OUT.mk", file=sys.stderr)
        return 2
    try:
        params = load(args[0])
    except ParamError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    write_atomic(Path(args[1]), make_fragment(params))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The WIP parameter set (params/wip.toml): schema and loader.

Symbols follow Kimura et al. Table 2.  Loading returns plain floats; the
symbolic model (derive/wip_model.py) folds them in as constants.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .params import Key, ParamError, check_sections, check_table, nonnegative, positive, read_toml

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
}

CASE_SCHEMA: dict[str, Key] = {
    "name": Key("", "case name", kind="str"),
    "psi_0": Key("rad", "seated angle at t = 0", minimum=-1.5, maximum=1.5),
    "t_f": positive("s", "stand-up time"),
    "t_end": positive("s", "simulated time"),
}


@dataclass(frozen=True)
class WipParams:
    path: Path
    plant: dict[str, float]
    control: dict[str, float]
    sensors: dict[str, Any]
    motor: dict[str, float]
    simulation: dict[str, float]
    cases: list[dict[str, Any]]


def load(path: str | Path) -> WipParams:
    """Read and check params/wip.toml; raise ParamError with a one-line message."""
    path = Path(path)
    data = read_toml(path)
    sections = check_sections(path, data, SCHEMA, extra=("case",))
    raw_cases = data.get("case", [])
    if not isinstance(raw_cases, list) or not raw_cases:
        raise ParamError(f"{path}: key 'case': missing; expected at least one [[case]] table")
    cases = [check_table(path, f"case[{i}]", c, CASE_SCHEMA) for i, c in enumerate(raw_cases)]
    for i, c in enumerate(cases):
        if c["t_end"] < c["t_f"]:
            raise ParamError(f"{path}: key 'case[{i}].t_end': value {c['t_end']!r} is out of range; "
                             f"allowed: >= t_f = {c['t_f']:g} [s]")
    ctl = sections["control"]
    dtp = sections["simulation"]["dt_plant"]
    ratio = ctl["period"] / dtp
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ParamError(f"{path}: key 'simulation.dt_plant': value {dtp!r} is not allowed; "
                         f"allowed: control.period / dt_plant must be a whole number")
    return WipParams(path=path, cases=cases, **sections)

"""The WIP parameter set (params/wip.toml): schema and loader.

The robot is a planar multibody description ([robot], [[body]], [[joint]],
[[actuator]]; derive/mechanics/description.py checks it as every robot's).
:func:`kimura_robot` is the one place that reads Kimura's Table 2 symbols
(M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g) from it, after checking
that the description is Kimura's robot (PLANT_SOURCES says where each lives);
``WipParams.plant`` holds them as plain floats for every reader (the emitter,
the reports, the run-time struct wip_model_params_t).  The other tables
([control], [sensors], [motor], [simulation], [[case]], [[mismatch]]) are
checked against SCHEMA below.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..mechanics import description as mech
from ..params import Key, ParamError, check_sections, check_table, check_value, nonnegative, positive, read_toml
from .limits import SCHEMA as LIMITS_SCHEMA, check_section as check_limits_section

# Kimura Table 2: the physical parameters (fields of wip_model_params_t, keys of
# [[mismatch]] scale and of sim_wip --scale) with their ranges (also checked at run
# time by wip_model_prepare).
PLANT: dict[str, Key] = {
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
}

# Where each symbol lives in the description: (role, key); the roles are the
# bodies and joints of Kimura's robot that kimura_robot finds.
PLANT_SOURCES: dict[str, tuple[str, str]] = {
    "M_g": ("body", "mass"), "m_w": ("wheel", "mass"), "l_g": ("body", "com[1]"),
    "r_w": ("rolling", "radius"), "I_yy": ("body", "inertia"), "I_wa": ("wheel", "inertia"),
    "I_ra": ("axle", "rotor_inertia"), "gamma": ("axle", "gear_ratio"), "c_w": ("axle", "damping"),
    "g": ("robot", "gravity"),
}

SCHEMA: dict[str, dict[str, Key]] = {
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
    "scale": Key("", "true parameter / model parameter, per Kimura Table 2 symbol (PLANT)", kind="table"),
    "motor_lag": nonnegative("s", "first-order motor torque lag of the true robot"),
}


@dataclass(frozen=True)
class Roles:
    """Names of the parts of Kimura's robot in a description."""
    wheel: str      # body: both wheels (m_w, I_wa)
    body: str       # body: the pendulum body (M_g, I_yy, l_g)
    rolling: str    # joint world -> wheel, type "wheel", coordinate theta_w (r_w)
    axle: str       # joint wheel -> body, absolute revolute, coordinate psi (gamma, I_ra, c_w)
    motor: str      # actuator on psi

    def key(self, role: str, attr: str) -> str:
        """The description key of (role, attribute), as the errors name it."""
        if role == "robot":
            return f"robot.{attr}"
        kind = "body" if role in ("wheel", "body") else "joint"
        return f"{kind}.{getattr(self, role)}.{attr}"


def _fail(path, key, value, reason, allowed):
    return ParamError(f"{path}: key '{key}': value {value!r} {reason}; allowed: {allowed}")


def kimura_robot(desc: mech.Description) -> tuple[Roles, dict[str, float]]:
    """Check that ``desc`` is Kimura's robot and read Table 2 from it (the one place).

    Kimura's robot (Sec. 2, Fig. 2): two bodies; the wheels (both as one body, CoG
    on the axle) rolling without slip from the world (joint type "wheel",
    coordinate theta_w, the axle at the radius r_w above the floor, no rolling
    damping); the body on the axle (a revolute joint alone, absolute: its
    coordinate psi is the body's pitch, origin on the axle, CoG (0, l_g), l_g > 0)
    with a transmission (gear_ratio gamma, rotor_inertia I_ra as (7)) and the
    axle viscosity c_w as (11); one actuator, on psi.  Anything else is a robot
    Kimura's equations do not describe: a one-line error naming the key.
    Its M of (20) is then positive definite for every psi (det M >= eps alpha -
    beta^2 > 0 since I_yy > 0), so the generic singularity check is not needed.
    """
    path = desc.path
    if len(desc.bodies) != 2:
        raise _fail(path, "body", [b.name for b in desc.bodies], f"has {len(desc.bodies)} bodies",
                    "two [[body]] tables: the wheels and the body (Kimura Fig. 2)")
    rolling = next((j for j in desc.joints if j.types == ("wheel",)), None)
    if rolling is None:
        raise _fail(path, "joint", [j.name for j in desc.joints], "has no wheel joint",
                    "a joint of type 'wheel' from 'world' (the wheels, coordinate theta_w)")
    axle = next(j for j in desc.joints if j is not rolling)
    pre = f"joint.{axle.name}"
    if axle.types != ("revolute",) or axle.parent != rolling.child:
        raise _fail(path, f"{pre}.type", list(axle.types) if len(axle.types) > 1 else axle.types[0],
                    f"with parent {axle.parent!r} is not Kimura's axle",
                    f"type 'revolute' with parent {rolling.child!r} (the body on the wheels' axle)")
    if not axle.absolute:
        raise _fail(path, f"{pre}.absolute", False, "is not allowed here",
                    "true (psi is the body's pitch in the world, Kimura (1))")
    for j, name in ((rolling, "theta_w"), (axle, "psi")):
        if j.coords != (name,):
            raise _fail(path, f"joint.{j.name}.q", j.coords[0], "is not Kimura's coordinate", repr(name))
    if axle.gear_ratio is None:
        raise ParamError(f"{path}: key '{pre}.gear_ratio': missing; expected "
                         f"{PLANT['gamma'].allowed()} (gamma, Kimura (7))")
    wheel, body = desc.body(rolling.child), desc.body(axle.child)
    if wheel.com != (0.0, 0.0):
        raise _fail(path, f"body.{wheel.name}.com", list(wheel.com), "is not on the axle",
                    "[0.0, 0.0] (the wheels' CoG on the axle, Kimura (5))")
    if body.com[0] != 0.0 or not body.com[1] > 0.0:
        raise _fail(path, f"body.{body.name}.com", list(body.com), "is not on the body axis above the axle",
                    "[0.0, l_g] with l_g > 0 [m] (Kimura (2))")
    if rolling.origin != (0.0, rolling.radius):
        raise _fail(path, f"joint.{rolling.name}.origin", list(rolling.origin), "is not the axle height",
                    f"[0.0, radius] = [0.0, {rolling.radius!r}] (the axle r_w above the floor, Kimura (1))")
    if rolling.damping != (0.0,):
        raise _fail(path, f"joint.{rolling.name}.damping", rolling.damping[0], "is not allowed here",
                    "0 (Kimura (11): only the axle viscosity c_w)")
    if axle.origin != (0.0, 0.0):
        raise _fail(path, f"{pre}.origin", list(axle.origin), "is not on the axle",
                    "[0.0, 0.0] (the body pivots on the axle)")
    if len(desc.actuators) != 1 or desc.actuators[0].coord != "psi":
        raise _fail(path, "actuator", [(a.name, a.coord) for a in desc.actuators], "is not Kimura's motor",
                    "one [[actuator]] with q = 'psi' (the motors between body and wheels)")
    roles = Roles(wheel.name, body.name, rolling.name, axle.name, desc.actuators[0].name)
    values = {"M_g": body.mass, "m_w": wheel.mass, "l_g": body.com[1], "r_w": rolling.radius,
              "I_yy": body.inertia, "I_wa": wheel.inertia, "I_ra": axle.rotor_inertia, "gamma": axle.gear_ratio,
              "c_w": axle.damping[0], "g": desc.gravity}
    plant = {k: check_value(path, roles.key(*PLANT_SOURCES[k]), PLANT[k], values[k]) for k in PLANT}
    return roles, plant


@dataclass(frozen=True)
class WipParams:
    path: Path
    plant: dict[str, float]         # Kimura Table 2, from the description (kimura_robot)
    control: dict[str, float]
    sensors: dict[str, Any]
    motor: dict[str, float]
    simulation: dict[str, float]
    limits: dict[str, float]
    realism: dict[str, float]
    cases: list[dict[str, Any]]
    mismatch: list[dict[str, Any]]
    description: mech.Description   # the robot ([robot], [[body]], [[joint]], [[actuator]])
    roles: Roles                    # its parts in Kimura's terms


def load(path: str | Path) -> WipParams:
    """Read and check params/wip.toml; raise ParamError with a one-line message."""
    path = Path(path)
    data = read_toml(path)
    sections = check_sections(path, data, SCHEMA, extra=("case", "mismatch", *mech.SECTIONS))
    desc = mech.parse(path, {k: v for k, v in data.items() if k in mech.SECTIONS})
    roles, plant = kimura_robot(desc)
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
            key = Key("-", f"factor on {k}", minimum=0.0, exclusive_min=True)
            if k not in PLANT:
                raise ParamError(f"{path}: key '{where}.scale.{k}': unknown key; allowed keys: "
                                 f"{', '.join(sorted(PLANT))}")
            mm["scale"][k] = check_value(path, f"{where}.scale.{k}", key, v)
    ctl = sections["control"]
    dtp = sections["simulation"]["dt_plant"]
    ratio = ctl["period"] / dtp
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ParamError(f"{path}: key 'simulation.dt_plant': value {dtp!r} is not allowed; "
                         f"allowed: control.period / dt_plant must be a whole number")
    check_limits_section(path, sections["limits"], ctl, sections["motor"], sections["sensors"])
    return WipParams(path=path, plant=plant, cases=cases, mismatch=mismatch, description=desc, roles=roles,
                     **sections)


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

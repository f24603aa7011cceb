"""The BIPED parameter set (params/biped.toml): schema and loader.

Symbols follow Takenaka et al. Sec. 3-4 and Appendix B.  Loading returns
plain floats (and ints); derive/biped/emit.py folds them into the C.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..params import Key, ParamError, check_sections, nonnegative, positive, read_toml

SCHEMA: dict[str, dict[str, Key]] = {
    "model": {
        "full_model": Key("", "description file of the full model (next to this file) whose Takenaka "
                          "Sec. 2.1 constants m_pend, h, I_wheel, C_wheel, g and m_total are used", kind="str"),
    },
    "control": {
        "dt": positive("s", "control period", maximum=0.1),
        "T_conv": positive("s", "convergence time constant, Takenaka (42)"),
        "T_target": positive("s", "low-pass time constant of x_pend^target, Fig. 18"),
        "wheel_omega": positive("rad/s", "flywheel PD natural frequency"),
        "wheel_zeta": positive("-", "flywheel PD damping ratio"),
        "K_M": nonnegative("1/s", "FB integral gain, Takenaka Sec. 4.5"),
        "fb_K_int": nonnegative("1/s", "the look-ahead loop's FB stage: integral gain of the pendulum's offset "
                                "x_pend - x_target in its stabilization (cfg.K_int; 0 = off, not in the paper)"),
        "max_steps": Key("samples", "capacity of a planned gait", kind="int", minimum=2, maximum=100000),
    },
    "limits": {
        "w_mu": nonnegative("-", "w * mu of the horizontal force limit, Sec. 4.2", maximum=2.0),
        "zmp_margin": nonnegative("m", "allowed ZMP margin inside the support polygon"),
        "x_pend_max": positive("m", "bound of |x_pend|: beyond it the loop latches BIPED_ERR_DIVERGED"),
        "theta_wheel_max": positive("rad", "bound of |theta_wheel|: beyond it the loop latches BIPED_ERR_DIVERGED",
                                    maximum=3.2),
    },
    "lqr": {
        "ff_lookahead": Key("-", "1: the look-ahead loop's FF stage uses the LQR gains; 0: the paper's (44) + PD",
                            kind="int", minimum=0, maximum=1),
        "w_M": positive("1/(N m)^2", "LQR weight of the total stabilization moment about the target ZMP"),
        "w_F": nonnegative("1/N^2", "LQR weight of the stabilization's horizontal force"),
        "q_x": nonnegative("1/m^2", "LQR weight of x_pend - x_target"),
        "q_theta": nonnegative("1/rad^2", "LQR weight of theta_wheel"),
        "r": positive("1/(N m)^2", "LQR weight of each stabilization moment"),
    },
    "scenario": {
        "T_stance": positive("s", "stance phase of a running step"),
        "T_flight": nonnegative("s", "flight phase of a running step"),
        "steps": Key("-", "running steps simulated", kind="int", minimum=1, maximum=100000),
        "sup_min": Key("m", "heel of the support foot", minimum=-1.0, maximum=1.0),
        "sup_max": Key("m", "toe of the support foot", minimum=-1.0, maximum=1.0),
        "M_bias": Key("N m", "constant part of M_full"),
        "M_periodic": Key("N m", "periodic part of M_full"),
        "M_step": Key("N m", "step of M_full"),
        "step_at": Key("-", "running step of the step disturbance", kind="int", minimum=0),
        "M_pulse": Key("N m", "pulse of M_full"),
        "pulse_at": Key("-", "running step of the pulse", kind="int", minimum=0),
        "F_periodic": Key("N", "periodic part of F_full"),
        "nonlinear": Key("1/m", "nonlinear term of the synthetic full model"),
    },
}


@dataclass(frozen=True)
class BipedParams:
    path: Path
    model: dict[str, float]
    control: dict[str, Any]
    limits: dict[str, float]
    lqr: dict[str, Any]
    scenario: dict[str, Any]


def load(path: str | Path) -> BipedParams:
    """Read and check params/biped.toml; raise ParamError with a one-line message."""
    path = Path(path)
    data = read_toml(path)
    sections = check_sections(path, data, SCHEMA)
    sc, ctl = sections["scenario"], sections["control"]
    if sc["sup_max"] <= sc["sup_min"]:
        raise ParamError(f"{path}: key 'scenario.sup_max': value {sc['sup_max']!r} is out of range; "
                         f"allowed: > scenario.sup_min = {sc['sup_min']:g} [m]")
    n_step = round((sc["T_stance"] + sc["T_flight"]) / ctl["dt"])
    for key in ("T_stance", "T_flight"):
        ratio = sc[key] / ctl["dt"]
        if abs(ratio - round(ratio)) > 1e-9:
            raise ParamError(f"{path}: key 'scenario.{key}': value {sc[key]!r} is not allowed; "
                             f"allowed: a whole multiple of control.dt = {ctl['dt']:g} [s]")
    if n_step > ctl["max_steps"]:
        raise ParamError(f"{path}: key 'control.max_steps': value {ctl['max_steps']!r} is out of range; "
                         f"allowed: >= {n_step} (samples of one scenario step)")
    sections["model"], m_total = _from_full_model(path, sections["model"]["full_model"])
    sc = dict(sc)
    sections["scenario"] = {**{k: sc[k] for k in ("T_stance", "T_flight", "steps")}, "m_total": m_total,
                            **{k: v for k, v in sc.items() if k not in ("T_stance", "T_flight", "steps")}}
    return BipedParams(path=path, **sections)


def _from_full_model(path: Path, name: str):
    """Takenaka Sec. 2.1: the perturbation models' constants computed from the full model."""
    from . import full_model
    full = path.parent / name
    if not full.is_file():
        raise ParamError(f"{path}: key 'model.full_model': value {name!r} names no file next to {path.name}; "
                         "allowed: a robot description such as biped_full.toml")
    S = full_model.symbolic(str(full))
    c = full_model.simple_constants(S)
    model = {"m_pend": c["m_pend"], "h": c["h"], "I_wheel": c["I_wheel"], "C_wheel": c["C_wheel"],
             "g": S.pm.desc.gravity}
    return {k: float(v) for k, v in model.items()}, float(c["m_total"])

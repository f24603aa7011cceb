"""Emit the biped full model as C: generated/<precision>/biped_full/.

Files per precision:
  biped_full.h/.c            the generic planar-robot functions of params/biped_full.toml
                             (derive/mechanics/emit.py: frames, CoMs, M, h, ID, FD, energy,
                             momentum, ground reaction from q, q', q'', linearization)
  biped_full_model.h/.c      the biped loop's functions (derive/biped/full_model.py):
    biped_full_leg_ik         analytic leg IK with status (wrapper in the template)
    biped_full_leg_ik_raw     its CSE'd kernel
    biped_full_feet           foot poses (ankle point, foot pitch)
    biped_full_ground_reaction_bd  Takenaka Sec. 4.5: ground reaction from three poses
    biped_full_pseudo_angular_momentum  Takenaka Appendix A (23), full side
  biped_full_constants.h     Takenaka Sec. 2.1 simple-model constants from the full model
"""
from __future__ import annotations

from pathlib import Path

import sympy as sp

from . import full_model as fm
from ..codegen import PRECISIONS, Arg, EmittedFile, Precision, build_function
from ..mechanics import emit as mech_emit

CT = "ipc_real_t"
NAME = "biped_full"


def model_functions(S: fm.Symbolic, precision: Precision) -> list:
    pm = S.pm
    body = sp.symbols("x_b z_b theta_b", real=True)
    foot = sp.symbols("x_f z_f theta_f", real=True)
    hip, knee, ankle, cosk = fm.leg_ik_exprs(body, foot, S.L1, S.L2)
    ba = Arg("body", list(body), "m, m, rad", "body pose (x_b, z_b, theta_b), torso frame at the hip axis", array=True)
    fa = Arg("foot", list(foot), "m, m, rad", "foot pose (x_f, z_f, theta_f) of the ankle point", array=True)
    qa = Arg("q", pm.q, "m, rad", f"q = ({', '.join(pm.desc.coords)})", array=True)
    fns = [build_function(
        f"{NAME}_leg_ik_raw", "Leg joint angles from the body and foot poses (kernel of biped_full_leg_ik).",
        "Takenaka Sec. 2.1 geometric mapping: analytic leg IK", [ba, fa],
        [Arg("joints", [hip, knee, ankle], "rad", "(hip, knee, ankle), knee >= 0 bent forward", array=True),
         Arg("cos_knee", [cosk], "-", "cos(knee) before clamping: outside [-1, 1] = out of reach")],
        precision, CT, notes=[f"Thigh {S.L1:g} m, shank {S.L2:g} m.  Out of reach the leg is stretched",
                              "towards the foot (knee 0) and the foot pitch is still met."])]
    fns.append(build_function(
        f"{NAME}_feet", "Foot poses of leg 0 and leg 1.", "planar forward kinematics", [qa],
        [Arg("feet", [e for f in S.feet for e in f], "m, m, rad", "(x_f, z_f, theta_f) of leg 0, then leg 1",
             array=True)], precision, CT))
    qs = [[sp.Symbol(f"q{k}_{i}", real=True) for i in range(pm.n)] for k in range(3)]
    dt = sp.Symbol("dt", positive=True)
    xP, zP = S.xP, S.zP
    bd = fm.backward_difference_ground(S, *qs, dt, xP, zP)
    fns.append(build_function(
        f"{NAME}_ground_reaction_bd", "Ground reaction of the full model from three consecutive poses.",
        "Takenaka Sec. 4.5 (full model on the gait, backward differences)",
        [Arg("q_km2", qs[0], "m, rad", "pose q(k-2)", array=True),
         Arg("q_km1", qs[1], "m, rad", "pose q(k-1)", array=True),
         Arg("q_k", qs[2], "m, rad", "pose q(k)", array=True),
         Arg("dt", [dt], "s", "control period, > 0"),
         Arg("x_P", [xP], "m", "x of P (e.g. the target ZMP)"), Arg("z_P", [zP], "m", "z of P (the floor)")],
        [Arg("out", list(bd), "N, N, N m", "(F_x, F_z, M_P) the floor exerts on the robot", array=True)],
        precision, CT, notes=["Link CoM and pitch accelerations by (p(k) - 2 p(k-1) + p(k-2)) / dt^2, positions",
                              "of pose k: first order in dt against biped_full_ground_reaction.",
                              "M_P pitch-forward positive, M = (z - z_P) F_x - (x - x_P) F_z for a force at (x, z):",
                              "the sign of M_full in biped_comp.h and of M_pend in Takenaka (3)."]))
    fns.append(build_function(
        f"{NAME}_pseudo_angular_momentum", "Full model's side of the pseudo angular momentum.",
        "Takenaka Appendix A (23)", [qa],
        [Arg("L_pseudo", [S.pseudo_L], "kg m^2 rad",
             "sum_j C_j m_j (x_j - x_cog) + sum_j I_j theta_j, C_j of BIPED_FULL_C_<link>")],
        precision, CT, notes=["C_j = z_j - z_cog at the upright pose (biped_full_constants.h); the",
                              "integration constant C_st is the caller's (both sides equal when upright)."]))
    return fns


def constants_defines(S: fm.Symbolic, precision: Precision) -> list:
    L = lambda v: (lambda t: f"({t})" if t.startswith("-") else t)(precision.literal(v))
    c = fm.simple_constants(S)
    out = [
        ("BIPED_FULL_M_TOTAL", L(c["m_total"]), "m_total [kg], Takenaka Sec. 2.1 (= sum of the link masses)"),
        ("BIPED_FULL_M_PEND", L(c["m_pend"]), "m_pend [kg]: m_total d x_cog / d x_b, feet fixed, Sec. 2.1"),
        ("BIPED_FULL_M_PEND_RATIO", L(c["m_pend_ratio"]), "m_pend / m_total [-], Sec. 2.1"),
        ("BIPED_FULL_M_SUP", L(c["m_sup"]), "m_sup [kg]: (m_total - m_pend)/2 at the support ankle"),
        ("BIPED_FULL_M_SWG", L(c["m_swg"]), "m_swg [kg]: (m_total - m_pend)/2 at the swing ankle"),
        ("BIPED_FULL_I_WHEEL", L(c["I_wheel"]), "I_wheel [kg m^2]: dM / d theta_b'' with the CoG put, (6)"),
        ("BIPED_FULL_C_WHEEL", L(c["C_wheel"]), "C_wheel [m/rad]: d x_b / d theta_b keeping the CoG, (7)"),
        ("BIPED_FULL_Z_WHEEL", L(c["Z_wheel"]), "d z_b / d theta_b of the same motion [m/rad]"),
        ("BIPED_FULL_H_PEND", L(c["h"]), "h [m]: height of m_pend above the sole, upright, (3) (not BIPED_FULL_H: that is the include guard of biped_full.h)"),
        ("BIPED_FULL_X_OFFSET", L(c["x_offset"]), "x_offset [m]: x_body = x_pend + x_offset, (2)"),
        ("BIPED_FULL_X_COG_UPRIGHT", L(c["x_cog"]), "whole-body CoG x at the upright pose [m]"),
        ("BIPED_FULL_Z_COG_UPRIGHT", L(c["z_cog"]), "whole-body CoG z at the upright pose [m]"),
    ]
    for name, C in zip(fm.LINKS, S.C_full):
        out.append((f"BIPED_FULL_C_{name.upper()}", L(C), f"C_j of Takenaka (22)-(23): z_{name} - z_cog upright [m]"))
    out += [("BIPED_FULL_IK_OK", "0", "leg IK: solved"),
            ("BIPED_FULL_IK_STRETCHED", "1", f"leg IK: solved, but knee < {fm.KNEE_MIN:g} rad (near the singularity)"),
            ("BIPED_FULL_IK_OUT_OF_REACH", "2", "leg IK: foot out of reach; leg stretched towards it"),
            ("BIPED_FULL_IK_ERR_ARGUMENT", "3", "leg IK: input outside the domain (non-finite or beyond "
             "BIPED_FULL_IK_POSE_MAX); joints set to 0"),
            ("BIPED_FULL_IK_POSE_MAX", L(IK_POSE_MAX), "m or rad, largest |entry| of the body and foot poses the "
             "leg IK accepts"),
            ("BIPED_FULL_KNEE_MIN", L(fm.KNEE_MIN), "rad, knee angle below which the IK reports STRETCHED")]
    return out


# The leg IK's domain: |pose entry| <= this [m or rad].  Far beyond any run (1000 km), and
# the squared hip-ankle distance (<= 8e12 m^2) stays finite and exact enough in float.
IK_POSE_MAX = 1e6


def files(S: fm.Symbolic, precision: Precision) -> list[EmittedFile]:
    d = f"{precision.name}/{NAME}"
    common = {"precision": precision, "source": "derive/biped/full_model.py"}
    fns = mech_emit._one_line(model_functions(S, precision))
    import math
    return [
        *mech_emit.files(S.pm.desc, precision),
        EmittedFile(f"{d}/{NAME}_constants.h", "common/module.h.jinja",
                    {**common, "guard": "BIPED_FULL_CONSTANTS_H", "includes": [], "functions": [],
                     "defines": constants_defines(S, precision),
                     "description": "Takenaka Sec. 2.1 simple-model constants computed from the full model "
                                    "(params/biped_full.toml), C_j of (23), leg IK status codes."}),
        EmittedFile(f"{d}/{NAME}_model.h", "biped_full/model.h.jinja",
                    {**common, "guard": "BIPED_FULL_MODEL_H", "functions": fns}),
        EmittedFile(f"{d}/{NAME}_model.c", "biped_full/model.c.jinja",
                    {**common, "header": f"{NAME}_model.h", "functions": fns,
                     "cos_knee_min": precision.literal(math.cos(fm.KNEE_MIN)), "lit": precision.literal}),
    ]


def generate_files(params_dir: Path):
    path = Path(params_dir) / "biped_full.toml"
    S = fm.symbolic(str(path))
    for precision in PRECISIONS.values():
        for f in files(S, precision):
            yield f, path

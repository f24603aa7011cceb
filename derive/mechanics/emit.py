"""Emit the generic C of one planar robot: generated/<precision>/<name>/<name>.h/.c.

From a description alone (derive/mechanics/planar.py), per robot with prefix
``<name>_`` (the description's robot.name):

  <name>_frames(q, frames[3 nb])        pose (x, z, theta) of every body frame
  <name>_coms(q, coms[2 nb])            CoM (x, z) of every body
  <name>_points(q, points[2 np])        named points (if any)
  <name>_cog(q, cog[2])                 whole-body CoM
  <name>_mass_matrix(q, M[n n])         M(q), row-major, symmetric positive-definite
  <name>_bias(q, dq, h[n])              h(q, q'): Coriolis/centrifugal + gravity + damping
  <name>_actuation(u, Q[n])             B u (if the robot has actuators)
  <name>_inverse_dynamics(q, dq, ddq, Q[n])   M q'' + h
  <name>_energy(q, dq, TU[2])           kinetic T and potential U
  <name>_momentum(q, dq, x_P, z_P, out[3])    (p_x, p_z, L about P)
  <name>_ground_reaction(q, dq, ddq, x_P, z_P, out[3])  floating base only
  <name>_id_jacobians(q, dq, ddq, Dq[n n], Ddq[n n])    d(M q'' + h)/dq, dh/dq'
  <name>_forward_dynamics(q, dq, u, ddq)      M q'' = B u - h by M = L^T D L (sparse.py; template C)
  <name>_linearize(q, dq, u, A[4 n n], B[2 n nu])   A = df/dx, B = df/du (template C)
"""
from __future__ import annotations

import sympy as sp

from ..codegen import Arg, EmittedFile, Precision, build_function as _build
from .description import Description
from . import recursive, sparse
from .planar import PlanarModel, model

CT = "ipc_real_t"


def _flat(rows):
    return [e for r in rows for e in r]


def robot_functions(pm: PlanarModel, precision: Precision) -> list:
    d = pm.desc
    p = d.name
    qa = Arg("q", pm.q, "m, rad", f"generalized coordinates ({', '.join(d.coords)})", array=True)
    dqa = Arg("dq", pm.dq, "m/s, rad/s", "q'", array=True)
    ddqa = Arg("ddq", pm.ddq, "m/s^2, rad/s^2", "q''", array=True)
    xP, zP = sp.symbols("x_P z_P", real=True)
    xPa = Arg("x_P", [xP], "m", "x of the point P")
    zPa = Arg("z_P", [zP], "m", "z of the point P")
    bodies = [b.name for b in d.bodies]
    prm = [Arg("prm", [e[0] for e in pm.params], "SI", "physical parameters (run time)",
               struct=f"{p}_params_t")] if pm.runtime else []

    def build_function(name, summary, equation, inputs, *rest, **kw):
        return _build(name, summary, equation, prm + list(inputs), *rest, **kw)

    fns = [       # poses stay expanded: their sums share more than the link-by-link chain (cog: 57 vs 114 ops)
        build_function(f"{p}_frames", "Pose of every body frame.", "planar forward kinematics",
                       [qa], [Arg("frames", _flat(pm.frames[b] for b in bodies), "m, m, rad",
                                  f"(x, z, theta) of {', '.join(bodies)}", array=True)], precision, CT),
        build_function(f"{p}_coms", "CoM of every body.", "planar forward kinematics",
                       [qa], [Arg("coms", _flat(pm.coms[b] for b in bodies), "m",
                                  f"(x, z) of {', '.join(bodies)}", array=True)], precision, CT),
        build_function(f"{p}_cog", "Whole-body CoM.", "sum m_b c_b / sum m_b",
                       [qa], [Arg("cog", list(pm.com()), "m", "(x_cog, z_cog)", array=True)], precision, CT),
    ]
    if pm.points:
        fns.append(build_function(f"{p}_points", "Named points.", "planar forward kinematics",
                                  [qa], [Arg("points", _flat(pm.points.values()), "m",
                                             f"(x, z) of {', '.join(pm.points)}", array=True)], precision, CT))
    e_defs, e_out = recursive.energy(pm)
    mm_defs, mm_out = recursive.mass_matrix(pm)             # composite rigid bodies, child to parent
    id_defs, id_out = recursive.inverse_dynamics(pm, relative_root=True)   # parent to child, then back
    rest = {a: 0 for a in pm.ddq}
    b_defs, b_out = recursive.inverse_dynamics(pm)          # g through the chain: fewer instructions here
    bias_defs = [(s, e.xreplace(rest)) for s, e in b_defs]
    bias_out = [sp.sympify(e).xreplace(rest) for e in b_out]
    fns += [
        build_function(f"{p}_mass_matrix", "Mass matrix M(q).", "Euler-Lagrange: d/dt dT/dq' = M q'' + ...",
                       [qa], [Arg("M", list(mm_out), "kg, kg m, kg m^2", "M, row-major", array=True)],
                       precision, CT, notes=["Symmetric positive-definite; rotors enter as Kimura (7).",
                                             "Computed by composite rigid bodies (link by link)."],
                       intermediates=mm_defs),
        build_function(f"{p}_bias", "Bias h(q, q') = Coriolis/centrifugal + gravity + damping.",
                       "Euler-Lagrange with Rayleigh dissipation",
                       [qa, dqa], [Arg("h", bias_out, "N, N m", "h", array=True)], precision, CT,
                       notes=["Equations of motion: M(q) q'' + h(q, q') = B u.",
                              "Computed by recursive Newton-Euler at q'' = 0."], intermediates=bias_defs),
        build_function(f"{p}_inverse_dynamics", "Generalized forces that produce q''.", "M q'' + h",
                       [qa, dqa, ddqa], [Arg("Q", id_out, "N, N m", "generalized forces", array=True)],
                       precision, CT, notes=["Computed by recursive Newton-Euler (link by link)."],
                       intermediates=id_defs),
        build_function(f"{p}_energy", "Kinetic and potential energy.", "Lagrangian T, U",
                       [qa, dqa], [Arg("TU", list(e_out), "J", "(T, U); U = sum m g z_com", array=True)],
                       precision, CT, intermediates=e_defs),
    ]
    m_defs, m_out = recursive.momentum(pm, xP, zP)
    fns.append(build_function(f"{p}_momentum", "Linear momentum and angular momentum about a fixed point P.",
                              "sum m v, sum m (r - P) x v + I theta'", [qa, dqa, xPa, zPa],
                              [Arg("out", list(m_out), "kg m/s, kg m/s, kg m^2/s",
                                   "(p_x, p_z, L_P), L pitch-forward positive", array=True)], precision, CT,
                              intermediates=m_defs))
    if d.floating:
        gr_defs, gr_out = recursive.ground_reaction(pm, xP, zP)   # link by link, parent to child
        fns.append(build_function(
            f"{p}_ground_reaction", "Ground reaction the motion demands (Newton-Euler on the whole body).",
            "F = sum m (c'' + g e_z), M_P = sum m (r - P) x (c'' + g e_z) + I theta''",
            [qa, dqa, ddqa, xPa, zPa],
            [Arg("out", list(gr_out), "N, N, N m",
                 "(F_x, F_z, M_P): force and moment the floor exerts on the robot", array=True)], precision, CT,
            notes=["M_P pitch-forward positive: a force F at (x, z) gives (z - z_P) F_x - (x - x_P) F_z;",
                   "standing still M_P = -m g (x_cog - x_P) (Takenaka (3) sign of M_pend)."],
            intermediates=gr_defs))
    if pm.u:
        fns.append(build_function(f"{p}_actuation", "Generalized forces of the actuators.", "B u",
                                  [Arg("u", pm.u, "N m or N", f"inputs ({', '.join(a.name for a in d.actuators)})",
                                       array=True)],
                                  [Arg("Q", list(pm.B * sp.Matrix(pm.u)), "N, N m", "B u", array=True)],
                                  precision, CT))
    j_defs, Dq, Ddq = recursive.id_jacobians(pm)      # forward mode through the Newton-Euler intermediates
    fns.append(build_function(f"{p}_id_jacobians", "Jacobians of the inverse dynamics (for the linearization).",
                              "d(M q'' + h)/dq, dh/dq'", [qa, dqa, ddqa],
                              [Arg("Dq", Dq, "-", "d(M q'' + h)/dq, row-major", array=True),
                               Arg("Ddq", Ddq, "-", "dh/dq', row-major", array=True)],
                              precision, CT, notes=["Derivatives of the recursive Newton-Euler pass (link by link)."],
                              intermediates=j_defs))
    return fns


def mass_solve_functions(pm: PlanarModel, precision: Precision) -> list:
    """<name>_mass_factor (M = L^T D L with the tree's sparsity, derive/mechanics/sparse.py) and
    <name>_mass_solve (x = M^-1 b from the factor): unrolled, for the template's forward dynamics and
    linearization."""
    d = pm.desc
    p, P, n = d.name, d.name.upper(), pm.n
    parent = sparse.coordinate_parents(d)
    Ms = [[sp.Symbol(f"M_{i}_{j}", real=True) for j in range(n)] for i in range(n)]
    fdefs, D, R, L = sparse.factor(parent, Ms)
    nz = sparse.pattern(parent)
    F = R + [L[k] for k in nz]
    Fs = [sp.Symbol(f"F_{i}", real=True) for i in range(len(F))]
    bs = [sp.Symbol(f"b_{i}", real=True) for i in range(n)]
    sdefs, x = sparse.solve(parent, Fs[:n], dict(zip(nz, Fs[n:])), bs)
    Fdoc = f"(1/D_0 .. 1/D_{n - 1}, then L_ki for (k, i) = {', '.join(f'({k}, {i})' for k, i in nz) or 'none'})"
    fa = Arg("F", Fs, "SI", f"the factor of M: {Fdoc}", array=True)
    return [
        _build(f"{p}_mass_factor", "M = L^T D L, L unit lower triangular with the sparsity of the kinematic tree.",
               "Featherstone's LTDL (from the leaves up: no fill-in between branches)",
               [Arg("M", [e for r in Ms for e in r], "kg, kg m, kg m^2", "M(q), row-major (lower triangle read)",
                          array=True)],
               [Arg("F", F, "SI", f"the factor: {Fdoc}", array=True)], precision, CT,
               guards=[(sp.StrictGreaterThan(Dk, 0), f"{P}_ERR_SINGULAR", "a pivot D_k is not > 0") for Dk in D],
               status=("int32_t", f"{P}_OK"), intermediates=fdefs,
               notes=["Returns " + f"{P}_ERR_SINGULAR (F unwritten) if a pivot is not > 0 (NaN included)."]),
        _build(f"{p}_mass_solve", "x = M^-1 b from the factor of <name>_mass_factor.".replace("<name>", p),
               "L^T y = b, z = D^-1 y, L x = z", [fa, Arg("b", bs, "N, N m", "right-hand side", array=True)],
               [Arg("x", x, "m/s^2, rad/s^2", "M^-1 b", array=True)], precision, CT, intermediates=sdefs),
    ]


def _one_line(fns):
    """One statement per line, and no unused temporary: SymPy's cse can leave one whose
    uses cancelled (seen with symbolic parameters), which -Werror=unused-variable rejects."""
    import re
    for fn in fns:
        body = [" ".join(line.split()) for line in fn.body]
        while True:
            defs = [re.match(r"const \S+ (_tmp\d+) = ", line) for line in body]
            text = "\n".join(body)
            unused = {m.group(1) for m in defs if m and len(re.findall(rf"\b{m.group(1)}\b", text)) == 1}
            if not unused:
                break
            body = [line for line, m in zip(body, defs) if not (m and m.group(1) in unused)]
        fn.body = body
    return fns


def params_typedef(pm: PlanarModel, precision: Precision) -> list[str]:
    """Run-time parameter mode: the struct of every physical parameter, and its default initializer."""
    p = pm.desc.name
    fields = "\n".join(f"    ipc_real_t {s}; /**< {doc} [{unit}] */" for s, _, unit, doc in pm.params)
    init = ", ".join(precision.literal(v) for _, v, _, _ in pm.params)
    return [f"/** Physical parameters of {pm.desc.path.name}, given at run time. */\n"
            f"typedef struct {{\n{fields}\n}} {p}_params_t;\n\n"
            f"/** Initializer with the values of {pm.desc.path.name}. */\n"
            f"#define {p.upper()}_PARAMS_DEFAULT {{ {init} }}"]


def files(desc: Description, precision: Precision, folder: str | None = None,
          runtime: bool = False) -> list[EmittedFile]:
    """``runtime``: the physical parameters are a struct argument instead of folded numbers."""
    pm = model(desc, runtime)
    p = desc.name
    fns = _one_line(robot_functions(pm, precision))
    private = _one_line(mass_solve_functions(pm, precision))   # static in the .c: the template's solver
    _, Dq, Ddq = recursive.id_jacobians(pm)
    n = pm.n
    zero_cols = [c for c in range(2 * n)      # columns of (Dq | Ddq) that are 0 for every state: no solve
                 if all(sp.sympify((Dq if c < n else Ddq)[i * n + c % n]) == 0 for i in range(n))]
    ctx = {"precision": precision, "nf": pm.n + len(sparse.pattern(sparse.coordinate_parents(desc))), "source": "derive/mechanics/planar.py", "p": p, "P": p.upper(),
           "n": pm.n, "nu": len(pm.u), "functions": fns, "private": private, "coords": desc.coords,
           "floating": desc.floating, "robot": desc, "lit": precision.literal, "runtime": runtime,
           "typedefs": params_typedef(pm, precision) if runtime else [],
           "prm_decl": f"const {p}_params_t *prm, " if runtime else "", "prm": "prm, " if runtime else "",
           "zero_cols": zero_cols}
    d = f"{precision.name}/{folder or p}"
    return [EmittedFile(f"{d}/{p}.h", "mechanics/robot.h.jinja", {**ctx, "guard": f"{p.upper()}_H"}),
            EmittedFile(f"{d}/{p}.c", "mechanics/robot.c.jinja", {**ctx, "header": f"{p}.h"})]

"""The code generators compared by `make bench`, each producing one C (or C++) translation unit per kernel.

Every unit defines ``bench_prepare`` (run once per parameter set, outside the
counted calls) and ``bench_kernel`` (noinline, counted), with the interface of
kernels.py; the tool's own function sits in the same unit (the generated
``.c`` included into the caller), so the compiler may inline it into
``bench_kernel``.  ``generate`` returns (source text, C++?, name of the
tool's function for the source op count, generation seconds) or raises
:class:`NotApplicable`.

Tools: ours (generated/ as committed: the bench measures what ships), SymPy
ccode with and without cse(), CasADi (cse off/on; float via its
casadi_real), SymForce (C++ codegen, symengine backend), PyDy
(sympy.physics.mechanics derivation + pydy.codegen CMatrixGenerator), and the
hand-minimized C of verify/bench/hand/.
"""
from __future__ import annotations

import re
import time
from functools import lru_cache
from pathlib import Path

import sympy as sp
from sympy.codegen.ast import float32, float64, real
from sympy.printing.c import C99CodePrinter

from . import kernels as KN
ROOT = Path(__file__).resolve().parents[2]

HERE = Path(__file__).resolve().parent
HAND = HERE / "hand"


class NotApplicable(Exception):
    """The tool cannot produce this kernel (the reason is the message)."""


def _ctype(precision):
    return "float" if precision == "float" else "double"


def _prologue(precision: str) -> str:
    return (f"typedef {_ctype(precision)} real;\n"
            "#define BENCH_NOINLINE __attribute__((noinline))\n")


def _default_prepare(n_params: int) -> str:
    """Tools without a prepare step: the raw parameters, copied."""
    return ("void bench_prepare(const real *params, real *ctx);\n"
            "void bench_prepare(const real *params, real *ctx)\n{\n"
            f"    for (int i = 0; i < {max(n_params, 1)}; ++i) {{ ctx[i] = params[i]; }}\n}}\n")


def _signature():
    return ("void bench_kernel(const real *p, const real *x, real *y);\n"
            "BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)\n")


def _n_params(k, mode):
    return len(k.params) if mode == "runtime" else 0


# --- ours --------------------------------------------------------------------------
def ours(k: KN.Kernel, mode: str, precision: str, generated: Path, core: bool = False):
    """Our function as generated/ ships it; ``core``: its unchecked core (tool ours-unchecked), where
    generated/ ships one (wip_inverse_dynamics_unchecked), to compare with the peers that check nothing."""
    table = k.core if core else k.ours
    if mode not in table:
        raise NotApplicable("no unchecked core" if core else "not emitted")
    base, call = table[mode]
    generated = Path(generated).resolve()   # the unit includes the .c by absolute path
    mod = _module_of(base)
    cfile = generated / precision / mod / f"{base}.c"
    text = cfile.read_text()
    fn = call.replace("(void)", "").split("(")[0].strip()   # "(void)f(...)": the name after the cast
    if not re.search(rf"\b{fn}\(", text):
        raise NotApplicable(f"{fn} not in {cfile.name}")
    struct = "wip_model_t" if mode == "runtime" else None
    if mode == "runtime" and "wip_model_prepare" not in text:   # an older generated/ (before/after figures)
        struct = "wip_model_params_t"
        prepare = _default_prepare(len(k.params))
    elif mode == "runtime":   # the derived constants, once per parameter set (wip_model_prepare)
        prepare = ("void bench_prepare(const real *params, real *ctx);\n"
                   "void bench_prepare(const real *params, real *ctx)\n{\n"
                   "    (void)wip_model_prepare((const wip_model_params_t *)(const void *)params, "
                   "(wip_model_t *)(void *)ctx);\n}\n")
    else:
        prepare = _default_prepare(0)
    src = (f'#include "{cfile}"\n' + "#define BENCH_NOINLINE __attribute__((noinline))\n"
           "typedef ipc_real_t real;\n" + prepare + _signature() + "{\n"
           + (f"    const {struct} *P = (const {struct} *)(const void *)p;\n" if struct else "    (void)p;\n")
           + f"    {call};\n}}\n")
    inc = [generated / precision, generated / precision / mod, ROOT / "runtime_c" / mod]
    fns = [fn] + (_zoh_callees(text) if k.name == "zoh" else [])
    if not core and re.search(rf"\b{fn}_unchecked\(", text):   # a checked function calls its core: count both
        fns.append(f"{fn}_unchecked")
    return src, False, fns, ours_generation_seconds(fns, mode, precision), inc


def _zoh_callees(text: str) -> list[str]:
    """The forms the biped_zoh dispatcher calls (biped_zoh_<form>, or their _entries): counted with it."""
    body = text[text.index("void biped_zoh("):]
    body = body[:body.index("\n}\n")]
    return sorted(set(re.findall(r"\b(biped_zoh_\w+)\(", body)))


def _module_of(base: str) -> str:
    """The generated/<precision>/ folder of a generated file."""
    return "biped_full" if base.startswith("biped_full") else "biped" if base.startswith("biped") else "wip"


def ours_generation_seconds(names: list[str], mode: str, precision: str) -> float:
    spent = _ours_spent(_module_of(names[0]), mode, precision)
    return sum(spent.get(n, 0.0) for n in names)


@lru_cache(maxsize=None)
def _ours_spent(module: str, mode: str, precision: str) -> dict:
    """Seconds our emitter (derive/codegen build_function: structure, CSE, printing) spends on these functions.

    The module's emitter runs as in derive.generate with build_function timed
    per function; the derivation (kimura.py, takenaka.py, cached) is not
    counted, as for the peers, which get its expressions.
    """
    import derive.codegen as CG
    from derive.codegen import PRECISIONS as PR
    spent: dict[str, float] = {}
    real_bf = CG.build_function

    def timed(name, *a, **kw):
        t0 = time.perf_counter()
        out = real_bf(name, *a, **kw)
        spent[name] = spent.get(name, 0.0) + time.perf_counter() - t0
        return out
    if module == "biped_full":
        from derive.biped import full_model as FM
        from derive.mechanics import emit as ME
        real_mb = ME._build
        ME._build = timed
        try:
            ME.robot_functions(FM.symbolic(str(ROOT / "params" / "biped_full.toml")).pm, PR[precision])
        finally:
            ME._build = real_mb
    elif module == "biped":
        from derive.biped import emit as E, params as BP
        E.build_function = timed
        try:
            E.kernel_functions(BP.load(ROOT / "params" / "biped.toml"), PR[precision])
        finally:
            E.build_function = real_bf
    else:
        from derive.wip import emit as E, params as WP
        from derive.codegen.derived import DerivedSet
        E.build_function = timed
        try:
            folded = mode == "folded"
            E.dynamics_functions(WP.load(ROOT / "params" / "wip.toml"), PR[precision], folded=folded,
                                 derived=None if folded else DerivedSet(E.m.PARAMETERS, "wip_model_t"))
        finally:
            E.build_function = real_bf
    return spent


# --- SymPy ccode ---------------------------------------------------------------------
class _Printer(C99CodePrinter):
    def __init__(self, precision):
        super().__init__(settings={"type_aliases": {real: float32 if precision == "float" else float64}})


def _unpack(k: KN.Kernel, mode: str) -> list[str]:
    lines = [f"    const real {s} = x[{i}];" for i, s in enumerate(k.inputs)]
    if mode == "runtime":
        lines += [f"    const real {s} = p[{i}];" for i, s in enumerate(k.params)]
    else:
        lines.append("    (void)p;")
    used = set()
    return lines, used


def _contract_guards(k: KN.Kernel, mode: str, pr) -> tuple[list[str], str]:
    """The checks of ours' (21) in a peer's kernel: (domain test lines, finite test of y[0]).

    The guarded API (WIP_ERR_DOMAIN, WIP_ERR_NUMERIC, output unwritten on error) as a SymPy
    user would add it around ccode: |psi| <= the domain folded, alpha + beta cos psi >= the 5 %
    floor from the raw parameters at run time (SymPy has no prepare step)."""
    if k.name != "id":
        raise NotApplicable("ours has no guards here: same as the tool without them")
    suf = pr._get_func_suffix(real)
    if mode == "folded":
        cond = f"fabs{suf}(psi) <= {KN.psi_domain()!r}{suf}"
    else:
        from derive.wip import emit as WE
        rel = WE.run_time_domain()
        rel = rel.replace(lambda e: type(e).__name__ == "CAbs", lambda e: sp.Abs(e.args[0], evaluate=False))
        cond = pr.doprint(rel)
    return [f"    if (!({cond})) {{ return; }}"], "    if (!(y0 - y0 <= (real)0)) { return; }"


def sympy_ccode(k: KN.Kernel, mode: str, precision: str, use_cse: bool, guards: bool = False):
    exprs = k.expressions(mode)
    t0 = time.perf_counter()
    pr = _Printer(precision)
    body, _ = _unpack(k, mode)
    if guards:
        pre, post = _contract_guards(k, mode, pr)
        body += pre
    if use_cse:
        reps, red = sp.cse(exprs)
        body += [f"    const real {s} = {pr.doprint(e)};" for s, e in reps]
    else:
        red = exprs
    if guards:   # the output into a local, checked finite, then written
        body += [f"    const real y0 = {pr.doprint(red[0])};", post, "    y[0] = y0;"]
    else:
        body += [f"    y[{i}] = {pr.doprint(e)};" for i, e in enumerate(red)]
    gen = time.perf_counter() - t0
    fn = "sympy_kernel"
    src = (_prologue(precision) + "#include <math.h>\n"
           f"static void {fn}(const real *p, const real *x, real *y)\n{{\n" + "\n".join(body) + "\n}\n"
           + _default_prepare(_n_params(k, mode)) + _signature() + f"{{\n    {fn}(p, x, y);\n}}\n")
    return _silence_unused(src), False, fn, gen, []


def _silence_unused(src: str) -> str:
    """Unpacked inputs the expression does not use would warn (-Wunused-variable): cast them to void."""
    out = []
    for line in src.splitlines():
        m = re.match(r"    const real (\w+) = [xp]\[\d+\];", line)
        if m and len(re.findall(rf"\b{m.group(1)}\b", src)) == 1:
            continue
        out.append(line)
    return "\n".join(out) + "\n"


# --- CasADi ------------------------------------------------------------------------------
def _to_casadi(exprs, symbols, ca):
    mapping = {"sin": ca.sin, "cos": ca.cos, "sqrt": ca.sqrt, "sinh": ca.sinh, "cosh": ca.cosh,
               "Abs": ca.fabs, "Piecewise": None}
    syms = [ca.SX.sym(str(s)) for s in symbols]

    def conv(e):
        if e.is_Symbol:
            return syms[symbols.index(e)]
        if e.is_Number:
            return float(e)
        if isinstance(e, sp.Add):
            r = conv(e.args[0])
            for a in e.args[1:]:
                r = r + conv(a)
            return r
        if isinstance(e, sp.Mul):
            r = conv(e.args[0])
            for a in e.args[1:]:
                r = r * conv(a)
            return r
        if isinstance(e, sp.Pow):
            b, x = e.args
            if x == sp.Rational(1, 2):
                return ca.sqrt(conv(b))
            if x.is_Integer:
                return conv(b) ** int(x)
            return conv(b) ** conv(x)
        if isinstance(e, sp.Piecewise):
            (a, c1), (b, c2), (d, _) = e.args
            return ca.if_else(conv_rel(c1), conv(a), ca.if_else(conv_rel(c2), conv(b), conv(d)))
        name = type(e).__name__
        if name in mapping and mapping[name] is not None:
            return mapping[name](conv(e.args[0]))
        raise NotApplicable(f"no CasADi mapping for {name}")

    def conv_rel(c):
        a, b = conv(c.lhs), conv(c.rhs)
        return {"<=": a <= b, "<": a < b, ">": a > b, ">=": a >= b}[c.rel_op]

    return syms, [conv(e) for e in exprs]


def casadi(k: KN.Kernel, mode: str, precision: str, use_cse: bool):
    import casadi as ca
    exprs = k.expressions(mode)
    symbols = list(k.inputs) + (list(k.params) if mode == "runtime" else [])
    t0 = time.perf_counter()
    syms, out = _to_casadi(exprs, symbols, ca)
    x = ca.vertcat(*syms[:len(k.inputs)])
    ins = [x] + ([ca.vertcat(*syms[len(k.inputs):])] if mode == "runtime" else [])
    f = ca.Function("ckern", ins, [ca.vertcat(*out)], {"cse": use_cse})
    opts = {"with_header": False, "casadi_real": _ctype(precision)}
    cg = ca.CodeGenerator("ckern.c", opts)
    cg.add(f)
    text = cg.dump()
    gen = time.perf_counter() - t0
    sz_w, sz_iw = f.sz_w(), f.sz_iw()
    args = "{x, p}" if mode == "runtime" else "{x}"
    src = (_prologue(precision) + text + "\n" + _default_prepare(_n_params(k, mode)) + _signature()
           + "{\n" + f"    const casadi_real *arg[2] = {args};\n    casadi_real *res[1] = {{y}};\n"
           f"    casadi_real w[{max(sz_w, 1)}];\n    casadi_int iw[{max(sz_iw, 1)}];\n"
           + ("    (void)p;\n" if mode != "runtime" else "")
           + "    ckern(arg, res, iw, w, 0);\n}\n")
    return src, False, "casadi_f0", gen, []


# --- SymForce ----------------------------------------------------------------------------
def symforce(k: KN.Kernel, mode: str, precision: str):
    import tempfile
    import symengine
    import symforce as sfm
    import symforce.symbolic as sf
    from symforce import codegen
    from symforce.values import Values
    exprs = k.expressions(mode)
    symbols = list(k.inputs) + (list(k.params) if mode == "runtime" else [])
    t0 = time.perf_counter()
    ins = Values(**{str(s): sf.Symbol(str(s)) for s in symbols})
    sub = {symengine.sympify(s): ins[str(s)] for s in symbols}
    try:
        outs = Values(**{f"y{i}": symengine.sympify(e).xreplace(sub) for i, e in enumerate(exprs)})
        cg = codegen.Codegen(inputs=ins, outputs=outs, config=codegen.CppConfig(), name="sf_kernel",
                             return_key=None)
        with tempfile.TemporaryDirectory() as d:
            res = cg.generate_function(output_dir=d, skip_directory_nesting=True)
            text = Path(res.generated_files[0]).read_text()
    except NotApplicable:
        raise
    except Exception as e:   # noqa: BLE001 - a tool that fails on a kernel is a result, not a crash
        raise NotApplicable(f"SymForce: {type(e).__name__}: {str(e).splitlines()[0][:80]}")
    gen = time.perf_counter() - t0
    text = text.replace("#include <Eigen/Core>", "#include <cmath>")   # scalar outputs only: Eigen unused
    args = ", ".join([f"x[{i}]" for i in range(len(k.inputs))]
                     + ([f"p[{i}]" for i in range(len(k.params))] if mode == "runtime" else [])
                     + [f"&y[{i}]" for i in range(len(exprs))])
    src = (_prologue(precision) + text + '\nextern "C" {\n' + _default_prepare(_n_params(k, mode)) + _signature()
           + "{\n" + ("    (void)p;\n" if mode != "runtime" else "") + f"    sym::SfKernel<real>({args});\n}}\n}}\n")
    del sfm
    return src, True, "SfKernel", gen, []


# --- PyDy ----------------------------------------------------------------------------
def _pydy_model():
    """The WIP of Kimura Sec. 2 by sympy.physics.mechanics (LagrangesMethod): not derive/wip/kimura.py."""
    import sympy.physics.mechanics as me
    psi, th = me.dynamicsymbols("psi theta_w")
    dpsi, dth = me.dynamicsymbols("psi theta_w", 1)
    P = {s: sp.Symbol(str(s), positive=True) for s in KN.K.PARAMETERS}
    M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g = (P[s] for s in KN.K.PARAMETERS)
    tau = sp.Symbol("tau_w", real=True)
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", [psi, N.y])
    O = me.Point("O")
    axle = O.locatenew("axle", r_w * th * N.x + r_w * N.z)
    axle.set_vel(N, r_w * dth * N.x)
    cog = axle.locatenew("cog", l_g * B.z)
    cog.v2pt_theory(axle, N, B)
    body = me.RigidBody("body", cog, B, M_g, (me.inertia(B, 0, I_yy, 0), cog))
    body.potential_energy = M_g * g * cog.pos_from(O).dot(N.z)
    T_wheels = (m_w * r_w ** 2 + I_wa) * dth ** 2 / 2 + I_ra * gamma ** 2 * (dth - dpsi) ** 2 / 2
    L = me.Lagrangian(N, body) + T_wheels
    # The motor (tau_w between body and wheel) and the axle viscosity (Kimura (11)) as generalized forces.
    visc = c_w * (dth - dpsi)
    forces = [(B, (-tau + visc) * N.y), (me.ReferenceFrame("W"), 0 * N.y)]
    lm = me.LagrangesMethod(L, [psi, th], forcelist=[forces[0]], frame=N)
    lm.form_lagranges_equations()
    Mm, F = lm.mass_matrix, lm.forcing
    # The body torque gives only Q_psi: the wheel's share (+tau - visc on theta_w) is added by hand,
    # as a PyDy user adds a joint torque with an explicit generalized force.
    F = F + sp.Matrix([0, tau - visc])
    sub = {psi: KN.K.psi, th: KN.K.theta_w, dpsi: KN.K.dpsi, dth: KN.K.dtheta_w}
    sub_d = {sp.Derivative(psi, me.dynamicsymbols._t): KN.K.dpsi, sp.Derivative(th, me.dynamicsymbols._t): KN.K.dtheta_w}
    clean = lambda e: e.subs(sub_d).subs(sub).xreplace({P[s]: s for s in P})   # noqa: E731
    return Mm.applyfunc(clean), F.applyfunc(clean), tau


def pydy(k: KN.Kernel, mode: str, precision: str):
    if k.name == "zoh":
        raise NotApplicable("not a multibody function")
    if k.name == "gr":
        raise NotApplicable("the bench derives only the WIP with sympy.physics.mechanics")
    from pydy.codegen.c_code import CMatrixGenerator
    t0 = time.perf_counter()
    Mm, F, tau = _pydy_model()
    vals = KN.wip_values() if mode == "folded" else {}
    Mm, F = Mm.xreplace(vals), F.xreplace(vals)
    tau_sym = KN.K.tau_w
    F = F.xreplace({tau: tau_sym})
    if k.name == "id":
        # Kimura (21) as a PyDy user writes it: M [psi'', theta_w''] = F(tau), solve for (theta_w'', tau).
        dd = sp.Symbol("ddtheta_w")
        sol = sp.solve(list(Mm * sp.Matrix([KN.K.ddpsi, dd]) - F), [dd, tau_sym], dict=True)[0]
        mats = [sp.Matrix([sol[tau_sym]])]
        glue = "    y[0] = o0[0];\n"
    elif k.name == "fd":
        mats = [Mm, F]      # PyDy evaluates M and F and solves numerically: a 2x2 solve in the glue
        glue = ("    const real det = o0[0] * o0[3] - o0[1] * o0[2];\n"
                "    y[0] = (o0[3] * o1[0] - o0[1] * o1[1]) / det;\n"
                "    y[1] = (o0[0] * o1[1] - o0[2] * o1[0]) / det;\n")
    else:   # ab
        f = Mm.LUsolve(F)
        xs = [KN.K.psi, KN.K.theta_w, KN.K.dpsi, KN.K.dtheta_w]
        rhs = sp.Matrix([KN.K.dpsi, KN.K.dtheta_w, *f])
        mats = [rhs.jacobian(sp.Matrix(xs)), rhs.jacobian(sp.Matrix([tau_sym]))]
        glue = "    for (int i = 0; i < 16; ++i) { y[i] = o0[i]; }\n    for (int i = 0; i < 4; ++i) { y[16 + i] = o1[i]; }\n"
    args = [list(k.inputs)] + ([list(k.params)] if mode == "runtime" else [])
    used = set().union(*(m_.free_symbols for m_ in mats))
    args = [[s for s in a] for a in args]
    gen = CMatrixGenerator(args, mats)
    _, csrc = gen.doprint(prefix="pydy_kernel")
    t = time.perf_counter() - t0
    csrc = csrc.replace('#include "pydy_kernel.h"\n', "").replace("void evaluate(", "static void evaluate(")
    if precision == "float":    # PyDy prints double only: a float user edits the type
        csrc = csrc.replace("double ", "real ")
    n_in = len(k.inputs)
    call_args = ["xi"] + (["pi"] if mode == "runtime" else []) + [f"o{i}" for i in range(len(mats))]
    decl = (f"    real xi[{n_in}];\n    for (int i = 0; i < {n_in}; ++i) {{ xi[i] = x[i]; }}\n"
            + (f"    real pi[{len(k.params)}];\n    for (int i = 0; i < {len(k.params)}; ++i) {{ pi[i] = p[i]; }}\n"
               if mode == "runtime" else "    (void)p;\n")
            + "".join(f"    real o{i}[{m_.shape[0] * m_.shape[1]}];\n" for i, m_ in enumerate(mats)))
    src = (_prologue(precision) + csrc + "\n" + _default_prepare(_n_params(k, mode)) + _signature()
           + "{\n" + decl + f"    evaluate({', '.join(call_args)});\n" + glue + "}\n")
    del used
    return src, False, "evaluate", t, []


# --- hand ------------------------------------------------------------------------------
def hand(k: KN.Kernel, mode: str, precision: str):
    path = HAND / f"{k.name}.c"
    if not path.exists():
        raise NotApplicable("no hand version")
    consts = hand_constants_biped_full(precision) if k.name == "gr" else hand_constants(precision)
    src = (_prologue(precision) + consts + f"#define BENCH_{mode.upper()} 1\n" + f'#include "{path}"\n')
    return src, False, "bench_kernel", 0.0, []


def hand_unchecked(k: KN.Kernel, mode: str, precision: str):
    """The hand floor of an unchecked core (hand/<kernel>_unchecked.c): the row ours-unchecked is
    measured against (x hand), since the floor of the checked function checks what the core does not."""
    if mode not in k.core or not (HAND / f"{k.name}_unchecked.c").exists():
        raise NotApplicable("no unchecked core")
    consts = hand_constants(precision)
    src = (_prologue(precision) + consts + f"#define BENCH_{mode.upper()} 1\n"
           + f'#include "{HAND / f"{k.name}_unchecked.c"}"\n')
    return src, False, "bench_kernel", 0.0, []


def hand_constants(precision: str) -> str:
    """The folded constants of params/wip.toml for the hand versions (Kimura (19)-(20) shorthands)."""
    p = KN.plant()
    a = (p["M_g"] + p["m_w"]) * p["r_w"] ** 2 + p["I_wa"]
    b = p["M_g"] * p["r_w"] * p["l_g"]
    d = p["I_ra"] * p["gamma"] ** 2
    e = p["M_g"] * p["l_g"] ** 2 + p["I_yy"]
    k2 = p["M_g"] * p["g"] * p["l_g"]
    suf = "f" if precision == "float" else ""
    vals = {"H_ALPHA": a, "H_BETA": b, "H_DELTA": d, "H_D11": e + d, "H_D22": a + d, "H_K2": k2,
            "H_CW": p["c_w"], "H_DET0": (e + d) * (a + d) - d * d, "H_PSI_DOMAIN": KN.psi_domain()}
    lines = [f"#define {n} {v!r}{suf}" for n, v in vals.items()]
    lines.append("#define R(x) x##f" if suf else "#define R(x) x")
    lines.append("#define SIN sin" + suf + "\n#define COS cos" + suf + "\n#define SQRT sqrt" + suf
                 + "\n#define SINH sinh" + suf + "\n#define FABS fabs" + suf)
    return "#include <math.h>\n" + "\n".join(lines) + "\n"


def hand_constants_biped_full(precision: str) -> str:
    """The links of params/biped_full.toml for hand/gr.c (legs 0 and 1 are alike; checked here)."""
    import tomllib
    data = tomllib.loads((ROOT / "params" / "biped_full.toml").read_text())
    bodies = {b["name"]: b for b in data["body"]}
    for part in ("thigh", "shank", "foot"):
        a, b = bodies[f"{part}_0"], bodies[f"{part}_1"]
        if any(a.get(key) != b.get(key) for key in ("mass", "inertia", "com", "length")):
            raise NotApplicable(f"hand/gr.c assumes two equal legs ({part}_0 != {part}_1)")
        if part != "foot" and a["com"][0] != 0.0:
            raise NotApplicable(f"hand/gr.c assumes the {part}'s CoM on its axis (com x = 0)")
    suf = "f" if precision == "float" else ""
    vals = {"G_GRAVITY": data["robot"]["gravity"]}
    for part, name in (("TORSO", "torso"), ("THIGH", "thigh_0"), ("SHANK", "shank_0"), ("FOOT", "foot_0")):
        b = bodies[name]
        vals.update({f"G_{part}_M": b["mass"], f"G_{part}_I": b["inertia"], f"G_{part}_CX": b["com"][0],
                     f"G_{part}_CZ": b["com"][1]})
        if "length" in b:
            vals[f"G_{part}_L"] = b["length"]
    lines = [f"#define {n} {float(v)!r}{suf}" for n, v in vals.items()]
    lines.append("#define R(x) x##f" if suf else "#define R(x) x")
    lines.append("#define SIN sin" + suf + "\n#define COS cos" + suf)
    return "#include <math.h>\n" + "\n".join(lines) + "\n"


TOOLS = {
    "ours": None,    # set up by the runner with the generated/ folder
    "ours-unchecked": None,
    "hand": hand,
    "hand-unchecked": hand_unchecked,
    "sympy": lambda k, m, p: sympy_ccode(k, m, p, False),
    "sympy+cse": lambda k, m, p: sympy_ccode(k, m, p, True),
    "sympy+cse+guards": lambda k, m, p: sympy_ccode(k, m, p, True, guards=True),
    "casadi": lambda k, m, p: casadi(k, m, p, False),
    "casadi+cse": lambda k, m, p: casadi(k, m, p, True),
    "symforce": symforce,
    "pydy": pydy,
}
PEERS = ("sympy", "sympy+cse", "casadi", "casadi+cse", "symforce", "pydy")
# Ours without the checks (the unchecked core generated/ ships, where there is one): like with like
# against the peers, which check nothing; the row "ours" is the checked public function.
UNCHECKED = ("ours-unchecked",)
# Its floor: hand-minimized C that checks nothing either (the x hand of the rows in UNCHECKED).
HAND_UNCHECKED = ("hand-unchecked",)
# Not a peer of the goals (the issue compares the tools as they come): SymPy + cse with ours' checks of
# (21) added by hand, to show what the guarded API costs a peer (table rows only).
CONTRACT = ("sympy+cse+guards",)

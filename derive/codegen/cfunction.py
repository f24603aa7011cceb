"""A generated C function: arguments, CSE'd body, operation count.

``build_function`` takes SymPy expressions for the outputs in terms of the
input symbols, eliminates common subexpressions and prints the body with a
:class:`CPrinter`.  Templates render the signature and docstring from the
:class:`CFunction` it returns (see templates/common/util.jinja).
"""
from __future__ import annotations

import re

from dataclasses import dataclass, field
from typing import Sequence

import sympy as sp

from .cprinter import CPrinter, Precision
from .structure import common_factors, factor_numeric, shared_sums, topological


@dataclass
class Arg:
    """One argument.  Inputs carry symbols, outputs carry expressions.

    A scalar argument has one entry and ``array=False``; it is passed by value
    (input) or by pointer (output).  An array argument is a fixed-size C array.
    A struct input (``struct="type_t"``) is passed by const pointer and its
    entries (symbols) are read as ``name->symbol``.
    """
    name: str
    entries: Sequence
    unit: str
    doc: str
    array: bool = False
    struct: str | None = None
    fields: Sequence[str] = ()   # an output struct: the member written by each entry

    @property
    def size(self) -> int:
        return len(self.entries)


@dataclass
class CFunction:
    name: str
    summary: str
    equation: str            # paper reference, e.g. "Kimura (21)"
    inputs: list[Arg]
    outputs: list[Arg]
    body: list[str]
    ops: int
    ctype: str
    notes: list[str] = field(default_factory=list)
    # (C condition that is an error, status macro returned): checked first.
    guards: list[tuple[str, str]] = field(default_factory=list)
    status_type: str | None = None   # None: the function returns void
    ok_status: str = ""
    prelude: list[str] = field(default_factory=list)
    # Checked after the body has computed the outputs into locals, before any
    # output is written: (C condition that is an error, status, what it means).
    checks: list[tuple[str, str, str]] = field(default_factory=list)
    stores: list[str] = field(default_factory=list)   # output writes after the checks
    guard_docs: dict = field(default_factory=dict)     # guard condition -> its meaning, for the docstring
    on_error: list[str] = field(default_factory=list)  # statements run before every error return
    # What the C tests after the body, in order: (C condition that is an error, the status expression
    # returned).  The checks above, except that the finite check can share one branch with the last
    # late guard (see late_branches); empty: one branch per check.
    branches: list[tuple[str, str]] = field(default_factory=list)
    # File-scope C the function needs before its definition (a type, static helpers), in the .c only.
    helpers: list[str] = field(default_factory=list)
    # What an error return leaves in the outputs, for the docstring.
    error_outputs: str = "outputs are then left unwritten"

    @property
    def inline(self) -> bool:
        """Defined IPC_INLINE, except a function that calls static helpers: C99 6.7.4 keeps an inline
        function with external linkage from referring to them (clang: -Wstatic-in-inline)."""
        return not self.helpers

    @property
    def errors(self) -> list[tuple[str, str]]:
        """(status, when) of every error return, for the docstring."""
        return [(st, self.guard_docs.get(cond, cond)) for cond, st in self.guards] + [(st, doc) for _, st, doc in self.checks]

    @property
    def check_branches(self) -> list[tuple[str, str]]:
        return self.branches or [(cond, st) for cond, st, _ in self.checks]

    @property
    def return_type(self) -> str:
        return self.status_type or "void"

    def signature(self) -> str:
        parts = []
        for a in self.inputs:
            if a.struct:
                parts.append(f"const {a.struct} *{a.name}")
            else:
                parts.append(f"const {self.ctype} {a.name}[{a.size}]" if a.array else f"const {self.ctype} {a.name}")
        for a in self.outputs:
            if a.struct:
                parts.append(f"{a.struct} *{a.name}")
            else:
                parts.append(f"{self.ctype} {a.name}[{a.size}]" if a.array else f"{self.ctype} *{a.name}")
        return ", ".join(parts)


def _symbol_names(inputs: list[Arg]) -> dict:
    names = {}
    for a in inputs:
        for i, s in enumerate(a.entries):
            names[s] = f"{a.name}->{s}" if a.struct else (f"{a.name}[{i}]" if a.array else a.name)
    return names


NOT_FINITE = "_nf"   # the local that is 0 when every output is finite and NaN otherwise


def finite_sum(values: Sequence[str]) -> str:
    """C expression that is +0 when every one of ``values`` is finite and NaN otherwise.

    ``x - x`` is +0 for finite x and NaN for inf and NaN, and the NaNs survive
    the sum: one subtraction per value, one addition per extra value, no libm
    call, no branch per value.  (Compilers keep it unless told that no value
    is ever infinite or NaN: not under -ffast-math.)
    """
    if len(values) == 1:
        return f"{values[0]} - {values[0]}"
    return " + ".join(f"({v} - {v})" for v in values)


def finite_condition(values: Sequence[str]) -> tuple[str, str]:
    """(definition of the local NOT_FINITE, C condition that is true when one of ``values`` is NaN or inf).

    The condition is the self-compare ``_nf != _nf`` (true only for NaN): one
    compare of a register with itself and one branch on x86 (ucomisd, jp)
    and ARM, with no zero constant to load; ``!(_nf <= 0)`` needs the zero
    in a register on x86.
    """
    return f"{NOT_FINITE} = {finite_sum(values)}", f"{NOT_FINITE} != {NOT_FINITE}"


def late_branches(guards: Sequence[tuple[str, str, str, str, str]],
                  finite_status: str | None) -> list[tuple[str, str]]:
    """The branches after the body: late guards ``(cond, lhs, op, rhs, status)`` (``cond`` the C error
    condition, ``!(lhs op rhs)``), then, with ``finite_status``, the finite check on NOT_FINITE.

    The finite check joins the LAST guard in one compare: ``!(lhs + _nf op rhs)``.  _nf is +0 or
    NaN, and lhs + (+0) compares as lhs exactly (also -0 and inf), so the joined relation holds
    exactly when the guard holds and every output is finite; the status is then chosen on the cold
    path (``cond ? status : finite_status``: the guard's first, as before).  One compare and one
    branch on the hot path instead of two.  The earlier guards keep their own branches (their
    statuses come first)."""
    out = [(cond, st) for cond, _, _, _, st in guards]
    if finite_status is None:
        return out
    if not guards:
        return out + [(f"{NOT_FINITE} != {NOT_FINITE}", finite_status)]
    cond, lhs, op, rhs, st = guards[-1]
    return out[:-1] + [(f"!({lhs} + {NOT_FINITE} {op} {rhs})", f"{cond} ? {st} : {finite_status}")]


class CAbs(sp.Function):
    """|x| that SymPy never rewrites (Abs of a positive symbol would become the
    symbol): for run-time guards, where a parameter may hold any value."""
    nargs = 1


def build_function(name: str, summary: str, equation: str, inputs: list[Arg], outputs: list[Arg],
                   precision: Precision, ctype: str, notes: Sequence[str] = (),
                   guards: Sequence[tuple] = (), status: tuple[str, str] | None = None,
                   prelude: Sequence[tuple[sp.Symbol, str] | str] = (),
                   finite_status: str | None = None,
                   intermediates: Sequence[tuple[sp.Symbol, sp.Expr]] = (),
                   derived=None, on_error: Sequence[str] = (), helpers: Sequence[str] = (),
                   error_outputs: str = "outputs are then left unwritten") -> CFunction:
    """CSE and print the outputs of one function.  Deterministic: same input, same text.

    ``prelude`` defines local symbols by raw C expressions (e.g. a clamped
    normalized time) before the CSE'd body; a plain string in it is a C
    statement (or comment) printed as it is.  ``helpers`` is file-scope C
    (a type, static functions the prelude calls) printed before the
    function's definition in the .c.  ``guards`` are ``(cond, status)``
    pairs (or ``(cond, status, meaning)`` for the docstring): ``cond`` is either a C condition that means an error (checked
    before anything is computed) or a SymPy relation that must hold (printed
    as ``!(relation)``, so NaN fails it too), which joins the outputs in one
    CSE -- a guard on a denominator shares its terms with the body -- and is
    checked after the body, before any output is written.  ``status`` is
    ``(C type, OK macro)`` for a function that returns a status;
    ``finite_status`` is the status returned when an output is not finite
    (NaN or inf), so that such a function never returns OK with one.

    ``intermediates`` are named subexpressions ``(symbol, expression)`` that
    the outputs may use (see derive/codegen/structure.py): they keep the
    structure of the mechanics that expanding would lose.  Every expression
    then has its folded numeric coefficients collected (``factor_numeric``)
    and all of them share one CSE; the definitions are emitted in dependency
    order, unused ones dropped.

    ``derived`` (a derive.codegen.derived.DerivedSet) moves every
    parameter-only part of the expressions into the module's model struct,
    computed once per parameter set by its prepare function (and records
    which fields this function reads, for the prepare's comments).  ``on_error``
    statements run before each error return (e.g. a defined output state), and ``error_outputs``
    says in the docstring what an error return leaves in the outputs.
    """
    if (guards or finite_status) and status is None:
        raise ValueError(f"{name}: guards need a status type")
    early = [(g[0], g[1]) for g in guards if isinstance(g[0], str)]
    early_docs = {g[0]: g[2] for g in guards if isinstance(g[0], str) and len(g) > 2}
    late = [(g[0], g[1]) for g in guards if not isinstance(g[0], str)]
    exprs = [sp.sympify(e) for a in outputs for e in a.entries]
    n_out = len(exprs)
    exprs += [side for c, _ in late for side in (c.lhs, c.rhs)]
    hoist = derived.hoist if derived is not None else (lambda e: e)
    inline: dict = {}
    inter = []
    for sym, e in intermediates:        # numbers and plain symbols are not worth a name
        e = hoist(sp.sympify(e).xreplace(inline))
        if e.is_Number or e.is_Symbol:
            inline[sym] = e
        else:
            inter.append((sym, e))
    exprs = [hoist(e.xreplace(inline)) for e in exprs]
    if derived is not None:
        derived.note_readers(name, exprs + [e for _, e in inter])
    raw_lines = [p for p in prelude if isinstance(p, str)]
    prelude_text = [p if isinstance(p, str) else f"const {ctype} {p[0]} = {p[1]};" for p in prelude]
    prelude = [p for p in prelude if not isinstance(p, str)]
    allowed = {s for a in inputs for s in a.entries} | {s for s, _ in prelude} | {s for s, _ in inter}
    if derived is not None:
        allowed |= set(derived.fields.values())
    free = set().union(*(e.free_symbols for e in exprs + [e for _, e in inter])) if exprs else set()
    if not free <= allowed:
        raise ValueError(f"{name}: outputs depend on symbols that are not inputs: {sorted(map(str, free - allowed))}")
    groups, collected = factor_numeric([e for _, e in inter] + exprs,
                                       constants=set(derived.fields.values()) if derived is not None else ())
    # Then the factors the terms of a sum share (absolute rates of the mechanics path): one product each.
    groups = [(s, common_factors(e)) for s, e in groups]
    collected = [common_factors(e) for e in collected]
    defs_in = groups + [(s, e) for (s, _), e in zip(inter, collected)]
    exprs = collected[len(inter):]
    # Then pairs of terms with a by-value input that several sums share (x - tau_w in both rows of
    # M^-1 (Q - P)): one addition each, and the input read once.
    scalars = {s for a in inputs if not a.array and not a.struct for s in a.entries}
    sums, rewritten = shared_sums([e for _, e in defs_in] + exprs, inputs=scalars)
    defs_in = sums + [(s, e) for (s, _), e in zip(defs_in, rewritten)]
    exprs = rewritten[len(defs_in) - len(sums):]
    tmps = sp.numbered_symbols("_tmp")
    replacements, reduced = sp.cse([e for _, e in defs_in] + exprs, symbols=tmps, order="canonical")
    defs = list(replacements) + [(s, e) for (s, _), e in zip(defs_in, reduced)]
    reduced = reduced[len(defs_in):]
    # An intermediate that the CSE reduced to another symbol is only an alias: no name of its own.
    alias = {}
    for s, e in defs:
        e = e.xreplace(alias)
        if e.is_Symbol or e.is_Number:
            alias[s] = e
    if alias:
        defs = [(s, e.xreplace(alias)) for s, e in defs if s not in alias]
        reduced = [e.xreplace(alias) for e in reduced]
    defs = topological(defs, reduced)
    names = _symbol_names(inputs)
    if derived is not None:
        names.update(derived.names())
    for sym, _ in prelude:
        names[sym] = str(sym)
    for t, _ in defs:
        names[t] = str(t)
    printer = CPrinter(precision, names, evaluation_order=True)
    body = [f"const {ctype} {t} = {printer.doprint(e)};" for t, e in defs]
    targets = [f"{a.name}->{a.fields[i]}" if a.struct else f"{a.name}[{i}]" if a.array else f"*{a.name}"
               for a in outputs for i in range(a.size)]
    stores = []
    if status is None:
        body += [f"{tg} = {printer.doprint(e)};" for tg, e in zip(targets, reduced[:n_out])]
    else:
        # Outputs into locals first: on an error return they stay unwritten.
        for k, (tg, e) in enumerate(zip(targets, reduced[:n_out])):
            body.append(f"const {ctype} _out{k} = {printer.doprint(e)};")
            stores.append(f"{tg} = _out{k};")
    checks = []
    parts = []
    # The docstring prints a guard in the inputs' names, a struct's entries bare: wip_model_t holds derived
    # constants (c0, ...), not the raw parameters its entries stand for (model->M_g would not compile).
    doc_names = {s: n for s, n in _symbol_names([a for a in inputs if not a.struct]).items()}
    add = sp.printing.precedence.PRECEDENCE["Add"]
    for k, (c, st) in enumerate(late):
        lhs, rhs = reduced[n_out + 2 * k], reduced[n_out + 2 * k + 1]
        rel = type(c)(lhs, rhs, evaluate=False)
        cond = f"!({printer.doprint(rel)})"
        checks.append((cond, st, f"!({CPrinter(precision, doc_names).doprint(c)})"))
        parts.append((cond, printer.parenthesize(lhs, add), rel.rel_op, printer.parenthesize(rhs, add), st))
    finite = finite_status if finite_status and n_out else None
    if finite:
        nf_def, nf_cond = finite_condition([f"_out{k}" for k in range(n_out)])
        body.append(f"const {ctype} {nf_def};")
        checks.append((nf_cond, finite_status, "an output would not be finite (NaN or inf)"))
    branches = late_branches(parts, finite)
    # An input the outputs do not depend on (Kimura (21)'s theta_w' with no axle viscosity,
    # params damping = 0): named void so the user's -Werror=unused-parameter build still compiles.
    used = set().union(*(e.free_symbols for _, e in defs), *(e.free_symbols for e in reduced))
    raw_c = " ".join([c for _, c in prelude] + raw_lines + [g for g, _ in early] + list(on_error))
    used_c = " ".join(names.get(x, str(x)) for x in used) + " " + raw_c
    unused = [a.name for a in inputs if not re.search(rf"\b{re.escape(a.name)}\b", used_c)]
    body = [f"(void){n};" for n in unused] + body
    ops = sum(sp.count_ops(e) for _, e in defs) + sum(sp.count_ops(e) for e in reduced)
    return CFunction(name, summary, equation, inputs, outputs, body, int(ops), ctype, list(notes),
                     guards=list(early), guard_docs=early_docs, status_type=status[0] if status else None,
                     ok_status=status[1] if status else "",
                     prelude=prelude_text, helpers=list(helpers), error_outputs=error_outputs,
                     checks=checks, stores=stores, on_error=list(on_error), branches=branches)


def checked(core: CFunction, name: str, summary: str, precision: Precision, guards: Sequence[tuple],
            status: tuple[str, str], finite_status: str, notes: Sequence[str] = ()) -> CFunction:
    """The public, checked form of an unchecked ``core`` (a void function of build_function): the guards
    (C conditions that mean an error, checked before anything is computed), then the core into
    locals, the finite check of every output, then the stores; the same contract as
    build_function(..., guards, status, finite_status) gives, with the arithmetic in one place.
    The core stays public for a caller that validated its states itself (firmware that checks
    |psi| once per step); both are IPC_INLINE, so the checked call costs the checks only.
    """
    if core.status_type is not None or any(a.struct or a.array for a in core.outputs):
        raise ValueError(f"{name}: the core must return void with scalar outputs")
    outs = [f"_out{k}" for k in range(len(core.outputs))]
    args = [a.name for a in core.inputs] + [f"&{o}" for o in outs]
    nf_def, nf_cond = finite_condition(outs)
    body = ([f"{core.ctype} {o};" for o in outs] + [f"{core.name}({', '.join(args)});"]
            + [f"const {core.ctype} {nf_def};"])
    early = [(g[0], g[1]) for g in guards]
    docs = {g[0]: g[2] for g in guards if len(g) > 2}
    checks = [(nf_cond, finite_status, "an output would not be finite (NaN or inf)")]
    stores = [f"*{a.name} = {o};" for a, o in zip(core.outputs, outs)]
    return CFunction(name, summary, core.equation, list(core.inputs), list(core.outputs), body, core.ops,
                     core.ctype, list(notes), guards=early, guard_docs=docs, status_type=status[0],
                     ok_status=status[1], checks=checks, stores=stores)

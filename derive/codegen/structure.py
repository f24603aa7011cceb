"""Structure-keeping helpers of the emitter: named intermediates instead of expanded expressions.

SymPy distributes a number over a sum (``0.01*(a - b)`` becomes
``0.01*a - 0.01*b``) and ``simplify`` rebuilds a determinant from
``sin^2``, so folding parameters into an expanded expression costs
operations that the structure of the mechanics does not need.  These helpers
let an emitter keep that structure as named intermediates -- ``(symbol,
expression)`` pairs in dependency order, passed to ``build_function`` --
which the CSE then shares:

  factor_numeric      sums whose terms share a numeric coefficient become
                      ``k * g`` with ``g`` a new intermediate (the sum once)
  solve_linear        x = M^-1 b by the adjugate over named entries, the
                      determinant from those entries and one reciprocal; a folded
                      symmetric 2x2: Cramer for one unknown over a determinant
                      that does not cancel, back substitution for the other
  common_factors      a x + a y + b -> a (x + y) + b in every sum, greedily
  forward_derivatives d outputs / d variables through the intermediates
                      (chain rule, forward mode), so a Jacobian reuses the
                      intermediates of the function itself (and its one
                      reciprocal: d(1/u) = -(1/u)^2 du)
"""
from __future__ import annotations

from typing import Iterable, Sequence

import sympy as sp

Defs = list[tuple[sp.Symbol, sp.Expr]]


def factor_numeric(exprs: Sequence[sp.Expr], prefix: str = "_g", constants=()) -> tuple[Defs, list[sp.Expr]]:
    """Collect, in every sum, the terms that share a constant coefficient k (k != +-1) into k * g.

    k is the product of a term's floating-point number and its factors in
    ``constants`` (e.g. the derived constants of a run-time parameter set).
    Returns (new intermediates, rewritten expressions); the same sum (or its
    negative) anywhere gets the same symbol.  Only floating-point numbers
    (folded parameters) and ``constants`` count, so exact rationals (the
    trajectory polynomials, already in Horner form) stay as they are.
    """
    names = sp.numbered_symbols(prefix, real=True)
    memo: dict[sp.Expr, sp.Symbol] = {}
    defs: Defs = []

    def name_of(group: sp.Expr) -> sp.Expr:
        if group in memo:
            return memo[group]
        if -group in memo:
            return -memo[-group]
        g = next(names)
        memo[group] = g
        defs.append((g, group))
        return g

    constants = set(constants)

    def split(term):
        """(constant coefficient or None, the rest) of one term of a sum."""
        factors = term.args if isinstance(term, sp.Mul) else (term,)
        num = [f for f in factors if f.is_Number]
        con = [f for f in factors if f in constants]
        var = [f for f in factors if not f.is_Number and f not in constants]
        n = sp.Mul(*num)
        if not con and not (isinstance(n, sp.Float) and abs(n) != 1):
            return None, term
        if not var:
            return None, term
        if con:     # sign kept with the rest so that k*a - k*b groups under one k
            return sp.Mul(abs(n), *con) if n != 0 else None, sp.sign(n) * sp.Mul(*var)
        return n, sp.Mul(*var)

    def visit(e):
        if e.is_Atom:
            return e
        args = [visit(a) for a in e.args]
        if not isinstance(e, sp.Add):
            return e.func(*args) if args != list(e.args) else e
        groups: dict[sp.Expr, list] = {}
        rest = []
        for term in args:
            k, t = split(term)
            if k is not None and t != 1:
                groups.setdefault(abs(k) if k.is_Number else k, []).append((sp.sign(k) if k.is_Number else 1) * t)
            else:
                rest.append(term)
        for k, ts in groups.items():
            if len(ts) == 1:
                rest.append(k * ts[0])
            else:
                rest.append(k * name_of(sp.Add(*ts)))
        return sp.Add(*rest)

    out = [visit(sp.sympify(e)) for e in exprs]
    # A group may itself hold groups (visited bottom-up already); its own text is final.
    return defs, out


def solve_linear(M: sp.Matrix, b: Sequence[sp.Expr], prefix: str = "_m",
                 variables: Sequence[sp.Symbol] | None = None) -> tuple[Defs, list[sp.Expr]]:
    """x = M^-1 b for a small M (n <= 3): entries and right-hand side as intermediates, adjugate, one reciprocal.

    A symmetric M (by its expressions) shares the off-diagonal symbols.  For n = 2 with a
    diagonal entry M[j, j] that depends on none of ``variables`` (the state: the wheel's
    d22 = alpha + delta of Kimura (20)), x_j comes by back substitution from the other row,
    x_j = (b_j - M[j, i] x_i) / M[j, j]: the reciprocal of M[j, j] is then a folded number (or a
    derived constant of the run-time parameter set), one multiplication fewer than the
    adjugate row, and the two rows no longer have the same shape (which gcc -O2 otherwise
    packs into two-lane vector code with shuffles that cost more than they save).

    Symmetric n = 2 with both diagonal entries numbers (folded parameters): ``_solve_folded_2x2``,
    for accuracy.  x_i (i: the larger diagonal entry, the WIP's psi'') by Cramer, divided once by a
    determinant expanded over sin / cos so that its terms do not cancel; x_j by back substitution.
    WIP folded, err/(u kappa) (docs/bench_accuracy.md), double / float: fd 0.94 / 0.93 -> 0.81 / 0.82
    (SymPy 0.81 / 0.78), A,B 1.11 / 1.08 -> 1.03 / 0.88 (best fair peer 0.98 / 0.91); own Ir gcc fd
    48 -> 47, A,B 113 / 109 -> 116 / 112 (hand floor 52, 121 / 117; best peer 59, 136).
    """
    n = M.shape[0]
    if M.shape != (n, n) or n > 3:
        raise ValueError("solve_linear: square, n <= 3")
    defs: Defs = []
    E = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            if j < i and sp.simplify(M[i, j] - M[j, i]) == 0:
                E[i, j] = E[j, i]
                continue
            e = M[i, j]
            if e.is_Number:
                E[i, j] = e
            else:
                s = sp.Symbol(f"{prefix}{i}{j}", real=True)
                defs.append((s, e))
                E[i, j] = s
    r = []
    for i, e in enumerate(b):
        s = sp.Symbol(f"{prefix}b{i}", real=True)
        defs.append((s, e))
        r.append(s)
    if (n == 2 and variables is not None and E[1, 0] == E[0, 1]
            and all(sp.sympify(M[k, k]).is_Number and M[k, k] != 0 for k in (0, 1))):
        return _solve_folded_2x2(M, b, E, defs, prefix, set(variables))
    inv = sp.Symbol(f"{prefix}inv", real=True)
    defs.append((inv, 1 / E.det(method="berkowitz").expand()))
    adj = E.adjugate()
    if n == 2 and variables is not None:
        state = set(variables)
        order = (1, 0)
        for j in order:
            if not (sp.sympify(M[j, j]).free_symbols & state) and M[j, j] != 0:
                i = 1 - j
                xi = sp.Symbol(f"{prefix}x{i}", real=True)
                defs.append((xi, sp.expand(adj[i, 0] * r[0] + adj[i, 1] * r[1]) * inv))
                out: list = [None, None]
                out[i] = xi
                out[j] = (r[j] - E[j, i] * xi) / E[j, j]
                return defs, out
    return defs, [sp.expand(sum(adj[i, j] * r[j] for j in range(n))) * inv for i in range(n)]


def _solve_folded_2x2(M: sp.Matrix, b: Sequence[sp.Expr], E: sp.Matrix, defs: Defs, prefix: str,
                      state: set) -> tuple[Defs, list[sp.Expr]]:
    """x = M^-1 b for a symmetric 2x2 with a numeric (folded) diagonal, written for accuracy.

    Measured on the compiled WIP fd / A,B of every candidate (docs/bench_accuracy.md, "The forms
    measured"); the figures are err/(u kappa), median of 10 seeds, double / float:

    - Cramer for x_i, back substitution x_j = (b_j - M[j, i] x_i) / M[j, j] for the other, with i the
      unknown of the LARGER diagonal entry: x_j gets x_i's error times |M[j, i] / M[j, j]|, which in
      units of x_j's own size (|x_j| ~ |b| M[i, i] / det) is |M[i, j]| / M[i, i] -- 0.21 for the WIP's
      psi'' primary, 1.25 for theta_w'' primary.  (theta_w'' primary with the same numerator and
      det: 0.92 / 0.87, numpy emulation.)
    - The numerator M[j, j] b_i - M[i, j] b_j with M[j, j] multiplied into the numbers of b_i's own
      terms (one rounded constant, k_2 d22 = 0.061026048, on the gravity term instead of k_2 and
      1/d11); the terms of b_i that b_j has negated (motor torque, axle viscosity) stay one sum.
      With 0.0144 * mb0 unexpanded instead: 1.00 / 1.02 (numpy emulation).
    - One division by det, no reciprocal (fd: one rounding fewer, one instruction fewer; A,B shares
      1/det through the CSE): with 1/det and a product 0.88 / 0.82.
    - det from ``_det_form``: 0.000750816 + 0.00015552 cos psi + (0.0216 sin psi)^2, no cancellation;
      0.001230336 - d12^2 gives 1.01 / 0.86, Horner in cos 1.01 / 0.88.
    Taken: fd 0.81 / 0.82, A,B 1.03 / 0.88; the same emulation over 12 other parameter sets (each
    parameter x 0.3..3) gives the same ranking (mean 1.43 / 1.08 before, 1.25 / 0.84 now, SymPy's
    1.22 / 0.80), so the form is not fitted to how params/wip.toml's constants happen to round.
    """
    i = 0 if abs(M[0, 0]) >= abs(M[1, 1]) else 1      # Cramer for x_i, back substitution for x_j
    j = 1 - i
    # The force that acts equal and opposite on both rows (the WIP's motor torque and axle viscosity)
    # stays one named sum o; M[j, j] is folded into the numbers of the rest of b_i (k_2 d22: one
    # rounded constant on the gravity term instead of k_2 and 1/d11).
    t_i = sp.Add.make_args(sp.expand(b[i]))
    t_j = set(sp.Add.make_args(sp.expand(-b[j])))
    o = sp.Add(*[t for t in t_i if t in t_j])
    rest_i, rest_j = sp.expand(b[i]) - o, sp.expand(b[j]) + o
    defs = [(s, e) for s, e in defs if not str(s).startswith(f"{prefix}b")]
    mo: sp.Expr = sp.S.Zero
    if o != 0:
        mo = sp.Symbol(f"{prefix}o", real=True)
        defs.append((mo, o))
    # The off-diagonal entry named with the adjugate's sign (a = -M[0, 1]): a x + b, not -m x + b,
    # which gcc computes with an extra sign flip where -m is shared.
    m = E[0, 1]
    a = sp.Symbol(f"{prefix}a01", real=True)
    if m.is_Symbol:
        defs = [(a, -e) if s == m else (s, e) for s, e in defs]
        E = E.xreplace({m: -a})
    det_e, shared = _det_form(E, dict(defs), state, prefix)
    rj = sp.Symbol(f"{prefix}b{j}", real=True)
    for sym, e in shared:      # b_j's centrifugal term beta sin(psi) psi'^2 reads the named beta sin(psi)
        rest_j = sp.Add(*[_reuse(t, e, sym) for t in sp.Add.make_args(rest_j)])
    defs += shared
    defs.append((rj, -mo + rest_j))
    det = sp.Symbol(f"{prefix}det", real=True)
    defs.append((det, det_e))
    xi = sp.Symbol(f"{prefix}x{i}", real=True)
    defs.append((xi, (sp.expand(M[j, j] * rest_i) + M[j, j] * mo - E[i, j] * rj) / det))
    out: list = [None, None]
    out[i] = xi
    out[j] = (rj - E[j, i] * xi) / M[j, j]
    return defs, out


def _reuse(t: sp.Expr, e: sp.Expr, sym: sp.Symbol) -> sp.Expr:
    """t as +-(t / e) sym when t is e times a product without a number of its own, else t unchanged."""
    k, q = (t / e).as_coeff_Mul()
    if abs(float(k)) == 1.0 and not (q.free_symbols & e.free_symbols) and not q.has(*e.atoms(sp.Function)):
        return sp.sign(k) * q * sym
    return t


def _coefficient_l1(e: sp.Expr) -> float:
    """Sum of |numeric coefficient| over the terms of e: with |sin|, |cos| <= 1, a bound on the sum of
    the terms' magnitudes, so the smaller it is against det itself, the less the sum cancels."""
    return float(sum(abs(t.as_coeff_Mul()[0]) for t in sp.Add.make_args(e)))


def _det_form(E: sp.Matrix, entries: dict, state: set, prefix: str) -> tuple[sp.Expr, Defs]:
    """det E of a folded 2x2: over the named entries (d11 d22 - a^2), or, when it is smaller by
    _coefficient_l1, expanded over sin / cos of the state with sin^2 + cos^2 = 1 applied either way.
    A k sin^2 (k cos^2) term with k = r^2, r the coefficient of cos (sin) in an entry, becomes (r sin)^2
    with r sin named (returned as a definition for the caller to place): the WIP's beta^2 sin^2 psi =
    (beta sin psi)^2, beta sin psi also in the centrifugal term.  Returns (det, definitions)."""
    named = E.det(method="berkowitz").expand()
    full = sp.expand(named.xreplace(entries))
    if not full.free_symbols <= state or not full.atoms(sp.sin, sp.cos):
        return named, []
    best = full
    for x in sorted({f.args[0] for f in full.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key):
        for old, new in ((sp.cos(x) ** 2, 1 - sp.sin(x) ** 2), (sp.sin(x) ** 2, 1 - sp.cos(x) ** 2)):
            cand = sp.expand(best.subs(old, new))
            if _coefficient_l1(cand) < _coefficient_l1(best):
                best = cand
    if _coefficient_l1(best) >= _coefficient_l1(full):
        return named, []
    other = {sp.sin: sp.cos, sp.cos: sp.sin}
    roots = [(t.as_coeff_Mul()[0], f) for e in entries.values() for t in sp.Add.make_args(sp.expand(e))
             for f in sp.Mul.make_args(t) if isinstance(f, (sp.sin, sp.cos))]
    terms, shared = [], []
    for t in sp.Add.make_args(best):
        k, rest = t.as_coeff_Mul()
        if isinstance(rest, sp.Pow) and rest.exp == 2 and isinstance(rest.base, (sp.sin, sp.cos)) and k > 0:
            r = next((abs(r) for r, f in roots if type(f) is other[type(rest.base)] and f.args == rest.base.args
                      and abs(float(r * r - k)) <= 1e-15 * float(k)), None)
            if r is not None:
                sym = sp.Symbol(f"{prefix}r{len(shared)}", real=True)
                shared.append((sym, r * rest.base))
                t = sym ** 2
        terms.append(t)
    return sp.Add(*terms), shared


def forward_derivatives(defs: Defs, outputs: Sequence[sp.Expr], variables: Sequence[sp.Symbol],
                        prefix: str = "_d") -> tuple[Defs, list[list[sp.Expr]]]:
    """d outputs[i] / d variables[j] by the chain rule through ``defs`` (forward mode).

    Each intermediate with a non-zero derivative gets a new intermediate for
    it, defined from the derivatives of what it depends on; returns (the new
    intermediates, in dependency order after ``defs``, and the Jacobian).
    """
    syms = [s for s, _ in defs]
    recip = {s: e.base for s, e in defs if isinstance(e, sp.Pow) and e.exp == -1}
    deriv: dict[tuple[sp.Symbol, sp.Symbol], sp.Expr] = {}
    new: Defs = []

    def total(e, v):
        r = next((f for f in e.args if f in recip), None) if isinstance(e, sp.Mul) else None
        if r is not None:
            # e = n / u with r = 1/u: de = r (dn - e du), the quotient rule over the one reciprocal
            # (no r^2 and no second division; e itself is usually an output already).
            n = e / r
            du = total(recip[r], v)
            dn = total(n, v)
            return r * (dn - e * du) if du != 0 else r * dn
        d = sp.diff(e, v)
        for s in e.free_symbols & set(syms):
            ds = deriv.get((s, v), 0)
            if ds != 0:
                d += sp.diff(e, s) * ds
        return d

    quot = {}
    for s, e in defs:
        den = next((f.base for f in sp.Mul.make_args(e) if isinstance(f, sp.Pow) and f.exp == -1
                    and f.base in syms), None) if isinstance(e, sp.Mul) else None
        if den is not None:
            quot[s] = (e * den, den)
    for s, e in defs:
        for j, v in enumerate(variables):
            if s in quot:
                # s = n / u (a division, not a reciprocal): ds = (dn - s du) / u, one division again.
                n, u = quot[s]
                du = total(u, v)
                dn = total(n, v)
                d = (dn - s * du) / u if du != 0 else dn / u
            elif s in recip:
                # s = 1/u: ds = -s^2 du reuses the reciprocal (no second division by u^2).
                du = total(recip[s], v)
                d = -s * s * du if du != 0 else sp.S.Zero
            else:
                d = total(e, v)
            if d == 0:
                continue
            if d.is_Number or d.is_Symbol or (isinstance(d, sp.Mul) and len(d.args) == 2 and d.args[0].is_Number):
                # No name for k*x (x a symbol or one call, e.g. -0.0216 sin psi): signs and numbers then
                # cancel where it is used, and the CSE still computes x once.
                deriv[(s, v)] = d
            else:
                ds = sp.Symbol(f"{prefix}{s}_{j}", real=True)
                new.append((ds, d))
                deriv[(s, v)] = ds
    return new, [[total(o, v) for v in variables] for o in outputs]


def topological(defs: Iterable[tuple[sp.Symbol, sp.Expr]], roots: Iterable[sp.Expr]) -> Defs:
    """The definitions the roots need, each after the ones it uses (stable: first listed first)."""
    defs = list(defs)
    table = dict(defs)
    needed: set = set()
    stack = [s for r in roots for s in sp.sympify(r).free_symbols if s in table]
    while stack:
        s = stack.pop()
        if s in needed:
            continue
        needed.add(s)
        stack += [t for t in table[s].free_symbols if t in table and t not in needed]
    out, done = [], set()
    pending = [(s, e) for s, e in defs if s in needed]
    while pending:
        for k, (s, e) in enumerate(pending):
            if all(t in done or t not in table for t in e.free_symbols):
                out.append((s, e))
                done.add(s)
                del pending[k]
                break
        else:
            raise ValueError(f"cyclic intermediates: {[str(s) for s, _ in pending]}")
    return out


def common_factors(e: sp.Expr) -> sp.Expr:
    """Pull factors shared by several terms of a sum out of it, greedily: a x + a y + b -> a (x + y) + b.

    The mechanics path expands absolute rates (theta_b' + hip'), so a sum repeats a factor over
    its terms (``c dq3 + c dq2``); one multiplication per group instead of one per term, and the
    CSE then shares the inner sums.  Numbers are left to factor_numeric, powers are whole factors;
    the most frequent factor goes first (ties: the one printed first), bottom-up.
    """
    if e.is_Atom:
        return e
    args = [common_factors(a) for a in e.args]
    if not isinstance(e, sp.Add):
        return e.func(*args) if args != list(e.args) else e
    return _factor_sum(args)


def _factor_sum(terms: list) -> sp.Expr:
    def factors(t):
        return {f for f in (t.args if isinstance(t, sp.Mul) else (t,)) if not f.is_Number}
    counts: dict = {}
    for t in terms:
        for f in factors(t):
            counts[f] = counts.get(f, 0) + 1
    shared = [f for f, n in counts.items() if n >= 2]
    if not shared:
        return sp.Add(*terms)
    most = max(counts[f] for f in shared)
    top = min((f for f in shared if counts[f] == most), key=sp.default_sort_key)
    inner = [t / top for t in terms if top in factors(t)]
    rest = [t for t in terms if top not in factors(t)]
    grouped = top * _factor_sum(inner)
    return sp.Add(grouped, _factor_sum(rest)) if rest else grouped


def shared_sums(exprs: Sequence[sp.Expr], inputs=(), prefix: str = "_s") -> tuple[Defs, list[sp.Expr]]:
    """Name a pair of terms with an input in it that several sums share (up to one sign): a + b + c, d - a - b -> s + c, d - s.

    The CSE shares only whole subexpressions, and SymPy flattens sums, so ``x - tau`` inside
    ``x + 4.2 sin psi - tau`` and ``-x + ... + tau`` (the two rows of M^-1 (Q - P)) is computed
    twice.  Greedy: the pair found in the most distinct sums first (ties: the one printed first),
    until no pair is in two sums.  Saves an addition per reuse, and an input that then appears in
    one place only is read where it is used (after the sin/cos call, not kept across it: an
    input passed by value and used twice stays in a register over the call, which x86-64
    spills).  Only pairs with a symbol of ``inputs`` in them (the by-value scalars): naming
    every shared pair of a large kernel (the biped's ground reaction) lengthens what stays live.
    """
    inputs = set(inputs)
    names = sp.numbered_symbols(prefix, real=True)
    defs: Defs = []
    out = [sp.sympify(e) for e in exprs]

    def key(a, b):
        k = sp.Add(a, b)
        return (-k, -1) if k.could_extract_minus_sign() else (k, 1)

    while True:
        counts: dict = {}
        seen = set()
        for e in out + [d for _, d in defs]:
            for node in sp.preorder_traversal(e):
                if not isinstance(node, sp.Add) or node in seen:
                    continue
                seen.add(node)
                terms = node.args
                if len(terms) < 3:      # a pair that is the whole sum: the CSE shares it already
                    pairs = []
                else:
                    mine = [t for t in terms if t.free_symbols & inputs]
                    pairs = {key(a, b)[0] for a in mine for b in terms if a != b}
                for k in pairs:
                    counts[k] = counts.get(k, 0) + 1
        best = [k for k, n in counts.items() if n >= 2]
        if not best:
            return defs, out
        most = max(counts[k] for k in best)
        pick = min((k for k in best if counts[k] == most), key=sp.default_sort_key)
        s = next(names)
        a, b = pick.args

        def rewrite(e):
            if e.is_Atom:
                return e
            args = [rewrite(x) for x in e.args]
            if isinstance(e, sp.Add) and len(args) >= 3:
                ts = list(args)
                for sign in (1, -1):
                    if sign * a in ts and sign * b in ts:
                        ts.remove(sign * a)
                        ts.remove(sign * b)
                        return sp.Add(sign * s, *ts)
            return e.func(*args) if args != list(e.args) else e
        out = [rewrite(e) for e in out]
        defs = [(t, rewrite(d)) for t, d in defs] + [(s, pick)]

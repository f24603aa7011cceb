"""M = L^T D L with the sparsity of a kinematic tree, as straight-line intermediates (for the emitters).

In a tree, M[i][j] != 0 only if one of the coordinates i, j moves the other
(is its ancestor).  Factorized from the leaves up (Featherstone's LTDL,
Rigid Body Dynamics Algorithms Sec. 6.5) the factor keeps exactly that
pattern -- no fill-in between the branches (the two legs of the biped) -- and
needs no square root:

  for k = n-1 .. 0:   D_k = H_kk,  L_ki = H_ki / D_k,  H_ij -= L_ki H_kj   (i, j ancestors of k, j above i)

and M x = b is  L^T y = b (from the leaves up), z = D^-1 y, L x = z (from the root down).
Emitted unrolled (the pattern is known when the C is generated): one reciprocal
per coordinate and one multiply-add per non-zero, no index arithmetic.
"""
from __future__ import annotations

import sympy as sp

from .description import Description


def coordinate_parents(desc: Description) -> list[int]:
    """Parent of each coordinate (the previous coordinate of its joint, else the last one of the joint that
    places its parent body; -1 at the world).  A file whose coordinates do not list every parent before its
    children gets the chain i - 1 (a dense factorization, still exact)."""
    index = {c: i for i, c in enumerate(desc.coords)}
    last = {"world": -1}
    parent = [-1] * len(desc.coords)
    for j in desc.joints:            # parents before children
        up = last[j.parent]
        for c in j.coords:
            parent[index[c]] = up
            up = index[c]
        last[j.child] = up
    if any(p >= i for i, p in enumerate(parent)):
        return list(range(-1, len(parent) - 1))
    return parent


def ancestors(parent: list[int], k: int) -> list[int]:
    out = []
    i = parent[k]
    while i >= 0:
        out.append(i)
        i = parent[i]
    return out


def pattern(parent: list[int]) -> list[tuple[int, int]]:
    """(k, i) of every off-diagonal non-zero L_ki, i an ancestor of k, in storage order."""
    return [(k, i) for k in range(len(parent)) for i in ancestors(parent, k)]


def factor(parent: list[int], M):
    """(intermediates, pivots D, reciprocals 1/D, {(k, i): L_ki}) of M = L^T D L; M[i][j] symbols or
    expressions of the lower triangle (i >= j)."""
    n = len(parent)
    H = {(i, j): M[i][j] for i in range(n) for j in [i] + ancestors(parent, i)}
    defs, D, R, L = [], [None] * n, [None] * n, {}
    for k in range(n - 1, -1, -1):
        D[k] = H[(k, k)]
        R[k] = sp.Symbol(f"_r{k}", real=True)
        defs.append((R[k], 1 / D[k]))
        up = ancestors(parent, k)
        for i in up:
            L[(k, i)] = sp.Symbol(f"_l{k}_{i}", real=True)
            defs.append((L[(k, i)], H[(k, i)] * R[k]))
        for i in up:
            for j in [i] + ancestors(parent, i):
                s = sp.Symbol(f"_h{k}_{i}_{j}", real=True)
                defs.append((s, H[(i, j)] - L[(k, i)] * H[(k, j)]))
                H[(i, j)] = s
    return defs, D, R, L


def solve(parent: list[int], R, L, b):
    """(intermediates, x) of L^T D L x = b, with R the reciprocal pivots."""
    n = len(parent)
    y = list(b)
    defs = []
    for k in range(n - 1, -1, -1):
        for i in ancestors(parent, k):
            s = sp.Symbol(f"_y{k}_{i}", real=True)
            defs.append((s, y[i] - L[(k, i)] * y[k]))
            y[i] = s
    x = [None] * n
    for k in range(n):
        e = y[k] * R[k] - sum(L[(k, i)] * x[i] for i in ancestors(parent, k))
        x[k] = sp.Symbol(f"_x{k}", real=True)
        defs.append((x[k], e))
    return defs, x

"""The peer comparison of `make bench`: every tool x kernel x mode x precision, the table and the chart."""
from __future__ import annotations

import json
import math
import time
from dataclasses import asdict
from pathlib import Path

from . import kernels as KN
from . import tools as TL
from .measure import Result, measure
ROOT = Path(__file__).resolve().parents[2]

PRECISIONS = ("double", "float")
ORDER = ("ours", *TL.UNCHECKED, "hand", *TL.HAND_UNCHECKED, *TL.PEERS, *TL.CONTRACT)


def run(tools=ORDER, kernels=None, precisions=PRECISIONS, generated: Path = ROOT / "generated",
        work: Path = ROOT / "build" / "bench" / "peers", n_random: int = KN.N_RANDOM, log=print,
        modes=None, accuracy_only: bool = False) -> list[Result]:
    results = []
    ks = [KN.BY_NAME[n] for n in (kernels or [k.name for k in KN.KERNELS])]
    for k in ks:
        rand, special = KN.states(k.name, n_random, KN.SEEDS[0])
        extra = [KN.states(k.name, n_random, seed)[0] for seed in KN.SEEDS[1:k.n_seeds]]
        for mode in (m for m in k.modes if not modes or m in modes):
            for prec in precisions:
                for tool in tools:
                    res = Result(tool, k.name, mode, prec)
                    try:
                        t0 = time.perf_counter()
                        if tool in ("ours", *TL.UNCHECKED):
                            src, cpp, fn, gen, inc = TL.ours(k, mode, prec, generated, core=tool in TL.UNCHECKED)
                        else:
                            src, cpp, fn, gen, inc = TL.TOOLS[tool](k, mode, prec)
                        res.gen_s = gen if gen else time.perf_counter() - t0
                    except TL.NotApplicable as e:
                        res.ok, res.reason = False, str(e)
                        results.append(res)
                        continue
                    measure(res, src, cpp, fn, inc, k, rand, special, work / f"{k.name}_{mode}_{prec}_{tool}",
                            extra, accuracy_only)
                    results.append(res)
                    if res.ok and accuracy_only:
                        log(f"bench: {k.name:4s} {mode:8s} {prec:6s} {tool:11s} err {res.err_random:.1e} "
                            f"gmean {res.err_gmean:.1e} scaled {res.scaled_random:.2f}/{res.scaled_max:.2f}/"
                            f"{res.scaled_special:.2f}")
                    elif res.ok:
                        log(f"bench: {k.name:4s} {mode:8s} {prec:6s} {tool:11s} own gcc "
                            f"{res.own.get('gcc', math.nan):7.1f} clang {res.own.get('clang', math.nan):7.1f} "
                            f"libm {res.libm.get('gcc', math.nan):6.1f} err {res.err_random:.1e}/{res.err_special:.1e} "
                            f"gmean {res.err_gmean:.1e} scaled {res.scaled_random:.2f}/{res.scaled_special:.2f}")
                    else:
                        log(f"bench: {k.name:4s} {mode:8s} {prec:6s} {tool:11s} n/a: {res.reason}")
    return results


def _fmt(v, spec=".1f"):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def table(results: list[Result]) -> str:
    """Markdown: one row per (kernel, mode, precision, tool), ratios to the best peer and to hand (gcc own Ir)."""
    lines = ["## Peer comparison: instructions per call, size, accuracy", "",
             "own / libm = callgrind Ir per call inside `bench_kernel` over the random states (x86-64, -O2; the "
             "tool's code / shared libm), gcc and clang; x peer = own(gcc) / best peer's own(gcc); x hand = "
             "own(gcc) / hand's own(gcc) (rows ours-unchecked and hand-unchecked: / hand-unchecked's, the "
             "floor that checks nothing); flops = + - * / and math calls in the tool's source; M4F = .text "
             "bytes of the kernel on Cortex-M4F (-O2, hard float) and the double operations it needs "
             "(float: any is a defect); warn = warnings under the project's flags; gen = generation seconds; "
             "err random / special = issue 11's figure, unchanged: the largest error relative to the state's "
             "largest |output| vs mpmath (40 digits) over the 1000 random states of the first seed / the special "
             "points (domain edges, w2 = 0, +-1e-300, the series edge); err gmean = geometric mean over the "
             f"{len(KN.SEEDS)} seeds {KN.SEEDS[0]}-{KN.SEEDS[-1]} of each seed's err random (gr, zoh: the first "
             "seed only).  Near a zero of an output (tau_w of (21) crosses zero in the domain) these are set by "
             "the one state closest to it and rank chance (docs/bench_accuracy.md), so the goal judges on "
             "err/(u kappa) = max over a seed's states and the outputs of |y - ref| / (u (sum |x df/dx| + "
             "sum |p df/dp| + |ref|)), u = 2^-53 / 2^-24: the error in units of what rounding the inputs and "
             "parameters once costs (about 1: as good as any order of evaluation; more: more roundings on the "
             "large terms); random: the median over the seeds of that max / the max over all seeds; special: "
             "the special points.  gr: the reference is the numpy planar model in double, so its "
             "double err is agreement between two double computations, not distance to the exact value; its "
             "kappa omits the parameters.", "",
             "| function | mode | prec | tool | own gcc | own clang | libm | x peer | x hand | flops | M4F .text "
             "| double ops (M4F) | warn | gen [s] | err random | err special | err gmean | err/(u kappa) random "
             "| err/(u kappa) special |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- "
             "| --- | --- |"]
    groups = {}
    for r in results:
        groups.setdefault((r.kernel, r.mode, r.precision), []).append(r)
    for (kern, mode, prec), rs in groups.items():
        peers = [r.own["gcc"] for r in rs if r.ok and r.tool in TL.PEERS and "gcc" in r.own]
        best = min(peers) if peers else math.nan
        hand = next((r.own.get("gcc") for r in rs if r.tool == "hand" and r.ok), None)
        hand_u = next((r.own.get("gcc") for r in rs if r.tool in TL.HAND_UNCHECKED and r.ok), None)
        for r in rs:
            if not r.ok and r.tool in TL.CONTRACT + TL.UNCHECKED + TL.HAND_UNCHECKED:
                continue
            if not r.ok:
                lines.append(f"| {kern} | {mode} | {prec} | {r.tool} | n/a: {r.reason} |" + " |" * 14)
                continue
            g = r.own.get("gcc", math.nan)
            floor = hand_u if r.tool in TL.UNCHECKED + TL.HAND_UNCHECKED and hand_u else hand
            lines.append(
                f"| {kern} | {mode} | {prec} | {r.tool} | {_fmt(g)} | {_fmt(r.own.get('clang'))} | "
                f"{_fmt(r.libm.get('gcc'))} | {_fmt(g / best, '.2f')} | {_fmt(g / floor if floor else None, '.2f')} | "
                f"{r.flops} | {_fmt(r.text_m4f, 'd') if r.text_m4f else 'n/a: ' + r.m4f_note} | {' '.join(r.double_m4f) or 'none'} | {r.warnings} | "
                f"{r.gen_s:.2f} | {r.err_random:.1e} | {r.err_special:.1e} | {r.err_gmean:.1e} | "
                f"{r.scaled_random:.2f} / {r.scaled_max:.2f} | {r.scaled_special:.2f} |")
    return "\n".join(lines) + "\n"


def goals(results: list[Result]) -> str:
    """The targets of issue 11, checked on this run."""
    out = ["## Goals of issue 11 on this run", ""]
    groups = {}
    for r in results:
        groups.setdefault((r.kernel, r.mode, r.precision), {})[r.tool] = r
    for (kern, mode, prec), rs in groups.items():
        o = rs.get("ours")
        if not o or not o.ok:
            continue
        peers = [r for t, r in rs.items() if t in TL.PEERS and r.ok]
        hand = rs.get("hand")
        g = o.own.get("gcc", math.nan)
        best_peer = min((r.own["gcc"] for r in peers), default=math.nan)
        msgs = [f"own {g:.1f} vs best peer {best_peer:.1f}"]
        if hand and hand.ok:
            h = hand.own["gcc"]
            if mode == "runtime":
                msgs.append(f"{'OK' if g <= min(h, best_peer) else 'behind'}: at or below min(hand {h:.1f}, peers)")
            else:
                msgs.append(f"{'OK' if g < best_peer and g <= 1.10 * h else 'behind'}: "
                            f"< every peer and <= 1.10 x hand {h:.1f} ({g / h:.2f})")
        hu = next((rs[t] for t in TL.HAND_UNCHECKED if t in rs and rs[t].ok), None)
        for t in TL.UNCHECKED:
            u = rs.get(t)
            if u and u.ok:
                ug = u.own["gcc"]
                msgs.append(f"{t} (the unchecked core generated/ ships; the peers check nothing) {ug:.1f}: "
                            f"{'OK' if ug < best_peer and (not hu or ug <= 1.10 * hu.own['gcc']) else 'behind'}: "
                            "< every peer"
                            + (f" and <= 1.10 x {hu.tool} {hu.own['gcc']:.1f}, the floor that checks nothing "
                               f"({ug / hu.own['gcc']:.2f})" if hu else "")
                            + (f"; {ug / hand.own['gcc']:.2f} x hand, which checks" if hand and hand.ok else ""))
        for t in TL.CONTRACT:
            c = rs.get(t)
            if c and c.ok:
                msgs.append(f"{t} (a peer with the same checks as ours) {c.own['gcc']:.1f}: ours "
                            f"{'below' if g < c.own['gcc'] else 'NOT below'}")
        msgs.append(accuracy_goal(o, peers, prec))
        if prec == "float":
            sizes = [r.text_m4f for r in peers if r.text_m4f]
            msgs.append(f"M4F double ops: {' '.join(o.double_m4f) or 'none'}; .text {o.text_m4f} vs best peer "
                        f"{min(sizes) if sizes else 'n/a'}")
        out.append(f"- {kern} {mode} {prec}: " + "; ".join(msgs))
    return "\n".join(out) + "\n"


# err/(u kappa) of ours may exceed the best peer's by this factor and still count as "as accurate": the
# spread of the statistic for the same code (docs/bench_accuracy.md: the median of five seeds' maxima
# against that of the other five differs by up to about this much).
ACCURACY_TOLERANCE = 1.10


def accuracy_goal(o: Result, peers: list[Result], prec: str) -> str:
    """"As accurate as the best peer", judged on err/(u kappa) (median over the seeds of each seed's max):
    a float build of a peer that
    links double operations on Cortex-M4F (PyDy and CasADi compute in double there) is listed but is not
    the yardstick of a float build.  err random (one seed) and err gmean are given alongside."""
    fair = [r for r in peers if prec == "double" or not r.double_m4f]
    best = min(fair, key=lambda r: r.scaled_random, default=None)
    if best is None:
        return "accuracy: no peer"
    ok = o.scaled_random <= ACCURACY_TOLERANCE * best.scaled_random
    text = (f"accuracy {'OK' if ok else 'behind'}: err/(u kappa) {o.scaled_random:.2f} vs best peer {best.tool} "
            f"{best.scaled_random:.2f} (median of {len(o.scaled_seeds)} seeds' max; OK <= {ACCURACY_TOLERANCE:.2f} x)")
    skipped = [r for r in peers if r not in fair]
    if skipped:
        dbl = min(skipped, key=lambda r: r.scaled_random)
        text += f" [{dbl.tool}, computing in double, {dbl.scaled_random:.2f}]"
    b1 = min(peers, key=lambda r: r.err_random)
    bg = min(peers, key=lambda r: r.err_gmean)
    return (text + f"; err random {o.err_random:.1e} vs best peer {b1.tool} {b1.err_random:.1e}; "
            f"err gmean {o.err_gmean:.1e} vs best peer {bg.tool} {bg.err_gmean:.1e}")


def chart(results: list[Result], path: Path) -> Path | None:
    """Bars: own instructions per call (gcc) per tool, one panel per (function, mode), double precision."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    groups = {}
    for r in results:
        if r.ok and r.precision == "double" and "gcc" in r.own:
            groups.setdefault((r.kernel, r.mode), []).append(r)
    if not groups:
        return None
    fig, axes = plt.subplots(1, len(groups), figsize=(3.2 * len(groups), 3.6), squeeze=False)
    for ax, ((kern, mode), rs) in zip(axes[0], groups.items()):
        rs = sorted(rs, key=lambda r: ORDER.index(r.tool))
        ax.bar(range(len(rs)), [r.own["gcc"] for r in rs],
               color=["tab:red" if r.tool == "ours" else "tab:gray" if r.tool in ("hand", *TL.HAND_UNCHECKED) else "tab:blue" for r in rs])
        ax.set_xticks(range(len(rs)), [r.tool for r in rs], rotation=70, fontsize=7)
        ax.set_title(f"{kern} ({mode})", fontsize=9)
        ax.set_ylabel("own instructions per call (gcc -O2)", fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def save(results: list[Result], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps([asdict(r) for r in results], indent=1, default=float))

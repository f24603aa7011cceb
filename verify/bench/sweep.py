"""python -m verify.bench.sweep [--kernels id ab] [--tools ...] [--modes folded] [--precisions float]

The accuracy of the peer comparison over every seed of kernels.SEEDS, without instruction counts
(gcc builds only): per (kernel, mode, precision) and tool, the per-seed largest relative error (the
table's "err random" is the first seed's), how our rank among the peers moves from seed to seed, the
condition-scaled error (kernels.scaled_error), and the worst states of ours and of the best peer on
the first seed with their condition kappa = sensitivity / |ref|.  The evidence behind
docs/bench_accuracy.md; not part of `make bench`.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import kernels as KN
from . import peers
from . import tools as TL


def _worst(r, n_show: int = 2) -> list[str]:
    ps = r.per_state
    s = ps["seeds"][0]
    rel = ps["rel"][s]
    out = []
    for i in np.argsort(rel)[::-1][:n_show]:
        ref, y, sens = ps["refs"][i], ps["ys"][i], ps["sens"][i]
        j = int(np.argmax(np.abs(y - ref)))
        kappa = sens[j] / abs(ref[j]) if ref[j] else float("inf")
        x = " ".join(f"{v:.3g}" for v in ps["rows"][i][:6])
        out.append(f"state {i} (x = {x}): rel {rel[i]:.2e}, output {j}: ref {ref[j]:.3g}, "
                   f"largest |ref| {np.max(np.abs(ref)):.3g}, kappa {kappa:.3g}, scaled {ps['scaled'][i]:.2f}")
    return out


def report(results) -> str:
    lines = []
    groups = {}
    for r in results:
        if r.ok:
            groups.setdefault((r.kernel, r.mode, r.precision), {})[r.tool] = r
    for (kern, mode, prec), rs in groups.items():
        lines.append(f"## {kern} {mode} {prec}")
        o = rs.get("ours")
        peer = {t: r for t, r in rs.items() if t in TL.PEERS}
        lines.append("| tool | err seed " + " | ".join(str(s) for s in KN.SEEDS[:len(o.err_seeds)])
                     + " | gmean | median | scaled: median of the seeds' max | scaled: max over all |")
        lines.append("| --- " * (len(o.err_seeds) + 5) + "|")
        for t, r in rs.items():
            lines.append(f"| {t} | " + " | ".join(f"{e:.1e}" for e in r.err_seeds)
                         + f" | {r.err_gmean:.2e} | {np.median(r.err_seeds):.2e} | {r.scaled_random:.2f} | "
                         f"{r.scaled_max:.2f} |")
        if o and peer:
            ranks = []
            for i in range(len(o.err_seeds)):
                vals = sorted([p.err_seeds[i] for p in peer.values()] + [o.err_seeds[i]])
                ranks.append(vals.index(o.err_seeds[i]) + 1)
            sranks = []
            for i in range(len(o.scaled_seeds)):
                vals = sorted([p.scaled_seeds[i] for p in peer.values()] + [o.scaled_seeds[i]])
                sranks.append(vals.index(o.scaled_seeds[i]) + 1)
            lines.append(f"- rank of ours by the per-seed scaled max: {sranks}")
            half = len(o.scaled_seeds) // 2
            if half:
                split = {t: np.median(r.scaled_seeds[:half]) / np.median(r.scaled_seeds[half:]) for t, r in rs.items()}
                lines.append("- scaled, median of the seeds' max, first half of the seeds / second half: "
                             + ", ".join(f"{t} {v:.2f}" for t, v in split.items()))
            lines.append("- per-seed scaled max: " + "; ".join(
                f"{t} " + " ".join(f"{v:.2f}" for v in r.scaled_seeds) for t, r in rs.items()))
            best = min(peer.values(), key=lambda r: r.err_random)
            lines.append(f"- rank of ours among ours + {len(peer)} peers by the per-seed max: {ranks}; "
                         f"seeds where ours <= every peer: {sum(r == 1 for r in ranks)} of {len(ranks)}")
            bs = min(peer.values(), key=lambda r: r.scaled_random)
            lines.append(f"- best peer on seed {KN.SEEDS[0]}: {best.tool} {best.err_random:.1e}; "
                         f"on the gmean: {min(peer.values(), key=lambda r: r.err_gmean).tool}; on scaled: "
                         f"{bs.tool} {bs.scaled_random:.2f} (ours {o.scaled_random:.2f}, "
                         f"{o.scaled_random / bs.scaled_random:.2f} x)")
            for t, r in (("ours", o), (best.tool, best)):
                lines += [f"  - {t}: {w}" for w in _worst(r)]
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m verify.bench.sweep", description=__doc__.splitlines()[0])
    ap.add_argument("--kernels", nargs="*", default=["fd", "id", "ab"])
    ap.add_argument("--tools", nargs="*", default=["ours", "hand", *TL.PEERS])
    ap.add_argument("--modes", nargs="*")
    ap.add_argument("--precisions", nargs="*", default=list(peers.PRECISIONS))
    ap.add_argument("--generated", type=Path, default=peers.ROOT / "generated",
                    help="folder of the emitted C measured as 'ours' (default: generated/)")
    a = ap.parse_args(argv)
    results = peers.run(tools=a.tools, kernels=a.kernels, precisions=a.precisions, modes=a.modes,
                        accuracy_only=True, work=peers.ROOT / "build" / "bench" / "sweep", generated=a.generated,
                        log=lambda m: print(m, file=sys.stderr))
    print(report(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())

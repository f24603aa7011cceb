"""python -m verify.bench [--quick] [--skip-programs] [--generated DIR] [--out FILE]

Writes build/report/bench.md (and bench.png, bench.json) and
build/report/firmware_summary.md, and prints the tables.  --quick is the
smoke run of the test suite: one tool pair, one kernel, a few states.
"""
from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from . import host, peers, programs
ROOT = Path(__file__).resolve().parents[2]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m verify.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "build" / "report" / "bench.md")
    ap.add_argument("--generated", type=Path, default=ROOT / "generated",
                    help="folder of the emitted C measured as 'ours' (default: generated/, what ships)")
    ap.add_argument("--quick", action="store_true", help="smoke run: ours and hand, fd only, 20 states")
    ap.add_argument("--skip-programs", action="store_true", help="no whole-program section")
    ap.add_argument("--kernels", nargs="*", help="subset of fd id ab zoh gr")
    ap.add_argument("--tools", nargs="*", help="subset of " + " ".join(peers.ORDER))
    a = ap.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("bench: valgrind is not installed (apt-get install valgrind)")
        return 1
    parts = ["# Benchmark: instruction counts, sizes, accuracy\n"]
    if a.quick:
        results = peers.run(tools=("ours", "hand"), kernels=["fd"], precisions=("double",), n_random=20,
                            generated=a.generated, work=a.out.parent / "bench_quick")
    else:
        results = peers.run(tools=tuple(a.tools or peers.ORDER), kernels=a.kernels, generated=a.generated)
    parts += [peers.table(results), peers.goals(results)]
    png = peers.chart(results, a.out.with_suffix(".png"))
    if png:
        parts.append(f"![own instructions per call, double]({png.name})\n")
    peers.save(results, a.out.with_suffix(".json"))
    if not a.quick:
        if all((ROOT / "build" / p / "host_bench").exists() for p in host.PRECISIONS):
            fw = "# Instruction counts and sizes\n\n" + host.host_table(host.host_counts()) + "\n" + host.firmware_tables()
            (ROOT / "build" / "report").mkdir(parents=True, exist_ok=True)
            (ROOT / "build" / "report" / "firmware_summary.md").write_text(fw)
            parts.append(fw.replace("# Instruction counts and sizes", "## Generated functions and the controller step"))
        if not a.skip_programs:
            parts.append(programs.markdown(programs.sim_wip_vs_python(), programs.biped_per_cycle(),
                                           programs.generation_times()))
    text = "\n".join(parts)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(text)
    print(text)
    print(f"bench: wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""build/report/index.md: one page that shows every figure and links every summary.

    python -m verify.report.index build/report
"""
from __future__ import annotations

import sys
from pathlib import Path

TITLES = {
    "summary.md": "WIP stand-up (Kimura et al.): checks, paper results, model mismatch, hardware demands",
    "biped_summary.md": "BIPED compensation (Takenaka et al.): figures and checks",
    "biped_running_summary.md": "BIPED running at 6 and 9 km/h (Takenaka Sec. 5, Figs. 12-14): four motions on the full model",
    "firmware_summary.md": "Firmware: instruction counts and sizes (make bench)",
    "exact_stop.md": "WIP exact stand-up residuals and balancing (issue 10)",
    "limits.md": "WIP limits: (22), (27), the exact stop and the CasADi/IPOPT optimal stand-ups (issue 10)",
    "montecarlo.md": "WIP Monte Carlo: the paper's controller vs ours on robots off by +-20 % (make montecarlo N=...)",
}


def main(argv=None) -> int:
    folder = Path((argv or sys.argv[1:] or ["build/report"])[0])
    lines = ["# Report", "", "Made by `make` from our own runs (`make bench` adds the firmware tables).", ""]
    for name, title in TITLES.items():
        if (folder / name).exists():
            lines.append(f"- [{title}]({name})")
    lines.append("")
    for png in sorted(folder.glob("*.png")):
        lines += [f"## {png.stem}", "", f"![{png.stem}]({png.name})", ""]
    tmp = folder / ".index.md.tmp"
    tmp.write_text("\n".join(lines))
    tmp.replace(folder / "index.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())

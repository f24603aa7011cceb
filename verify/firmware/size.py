"""Size table of the firmware builds (.text/.data/.bss), from the objects.

`make firmware` runs `python -m verify.firmware.size --build build/firmware
--out build/firmware/size.md`.  Control code = wip_controller + the generated
wip_dynamics + wip_trajectory (what firmware links); plant = wip_plant +
wip_standup (simulation only); program = the whole linked stand-up ELF of
the emulated board (with libm, libgcc soft float, newlib semihosting).
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
from pathlib import Path

CONTROL = ("wip_controller.o", "wip_dynamics.o", "wip_trajectory.o")
PLANT = ("wip_plant.o", "wip_standup.o")
BIPED = ("biped_kernels.o", "biped_comp.o")
TARGETS = (("m4f", "Cortex-M4F", "arm-none-eabi-size"),
           ("m0p", "Cortex-M0+", "arm-none-eabi-size"),
           ("sh2", "SH-2 (big endian, no FPU)", "sh4-linux-gnu-size"))
PRECISIONS = ("float", "double")


def size_of(tool: str, files: list[Path]) -> tuple[int, int, int]:
    """Sum of text, data, bss (Berkeley format of binutils size)."""
    out = subprocess.run([tool, "-B", *map(str, files)], check=True, capture_output=True, text=True).stdout
    text = data = bss = 0
    for line in out.splitlines()[1:]:
        cols = line.split()
        text, data, bss = text + int(cols[0]), data + int(cols[1]), bss + int(cols[2])
    return text, data, bss


def objdir(build: Path, target: str, precision: str) -> Path:
    return build / "sh2" / precision if target == "sh2" else build / target / precision / "obj"


def table(build: Path) -> list[dict]:
    rows = []
    for target, name, tool in TARGETS:
        if shutil.which(tool) is None:
            continue
        for p in PRECISIONS:
            d = objdir(build, target, p)
            ctrl = [d / o for o in CONTROL]
            if not all(f.exists() for f in ctrl):
                continue
            row = {"target": target, "name": name, "precision": p,
                   "control": size_of(tool, ctrl),
                   "plant": size_of(tool, [d / o for o in PLANT]) if all((d / o).exists() for o in PLANT) else None,
                   "biped": size_of(tool, [d / o for o in BIPED]) if all((d / o).exists() for o in BIPED) else None,
                   "program": None}
            elf = build / target / p / "standup.elf"
            if elf.exists():
                row["program"] = size_of(tool, [elf])
            rows.append(row)
    return rows


def markdown(rows: list[dict]) -> str:
    def cell(v):
        return "-" if v is None else f"{v[0]:,} / {v[1]:,} / {v[2]:,}"
    lines = ["## Firmware size (.text / .data / .bss, bytes)", "",
             "Compiled with `-O2 -fno-math-errno -ffunction-sections`.  Object sizes: WIP control code = "
             "wip_controller + wip_dynamics + wip_trajectory (what firmware links), plant = wip_plant + "
             "wip_standup, BIPED = biped_kernels + biped_comp (its state, two biped_comp_t of about "
             "12 KB (float) / 25 KB (double) each in sim_biped, is the caller's).  The program column is "
             "the linked stand-up ELF of the QEMU board with libm, libgcc and newlib semihosting.", "",
             "| target | precision | WIP control code | WIP plant + stand-up loop | WIP stand-up program | BIPED compensation |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['precision']} | {cell(r['control'])} | {cell(r['plant'])} | {cell(r['program'])} | {cell(r['biped'])} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", type=Path, default=Path("build/firmware"))
    ap.add_argument("--out", type=Path, default=Path("build/firmware/size.md"))
    a = ap.parse_args(argv)
    rows = table(a.build)
    if not rows:
        print("firmware_size: no firmware objects found")
        return 1
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Before/after figures of the emitter: two bench.json files of `python -m verify.bench`, ours only.

    python -m verify.bench.compare BEFORE.json AFTER.json [LABEL_BEFORE LABEL_AFTER]
"""
from __future__ import annotations

import json
import sys


def rows(path):
    return {(r["kernel"], r["mode"], r["precision"]): r for r in json.load(open(path)) if r["tool"] == "ours"}


def table(before: str, after: str, lb: str = "before", la: str = "after") -> str:
    b, a = rows(before), rows(after)
    hand = {(r["kernel"], r["mode"], r["precision"]): r for r in json.load(open(after)) if r["tool"] == "hand"}
    out = [f"| function | mode | prec | own gcc {lb} | own gcc {la} | change | hand | {la} / hand | flops {lb} -> {la} "
           f"| M4F .text {lb} -> {la} |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for key, ra in a.items():
        rb = b.get(key)
        h = hand.get(key)
        g_a = ra["own"].get("gcc") if ra["ok"] else None
        g_b = rb["own"].get("gcc") if rb and rb["ok"] else None
        hh = h["own"].get("gcc") if h and h["ok"] else None
        out.append(f"| {key[0]} | {key[1]} | {key[2]} | {g_b if g_b is not None else 'n/a'} | "
                   f"{g_a if g_a is not None else 'n/a'} | "
                   f"{f'{100 * (g_a - g_b) / g_b:+.0f} %' if g_a and g_b else 'n/a'} | {hh or 'n/a'} | "
                   f"{f'{g_a / hh:.2f}' if g_a and hh else 'n/a'} | {rb['flops'] if rb else 'n/a'} -> {ra['flops']} | "
                   f"{rb.get('text_m4f') if rb else 'n/a'} -> {ra.get('text_m4f')} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    print(table(*sys.argv[1:]))

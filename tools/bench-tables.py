#!/usr/bin/env python3
"""Rewrite the noise, fog and glow tables of BENCHMARKS.md from a bench run.

    python3 tools/bench-tables.py DIR   # DIR holds bench.csv and overhead.csv of one run

The floor is the fastest `copy_wg*` row of overhead.csv (1080p Rgba16Float, 16 B/px);
"x floor" = row median / (row bytes at that rate): fog 20 B/px, glow 16 B/px, noise 16 B/px.
Prints the floor so the Setup table can be updated by hand.
"""
import csv
import sys

d = sys.argv[1]
rows = list(csv.DictReader(open(f"{d}/bench.csv")))
over = list(csv.DictReader(open(f"{d}/overhead.csv")))
copies = [(float(r["gpu_ms_median"]), r["case"]) for r in over if r["case"].startswith("copy_wg")]
floor_ms, floor_case = min(copies)
w, h = int(rows[0]["width"]), int(rows[0]["height"])
rate = w * h * 16 / (floor_ms * 1e-3)  # bytes per second
print(f"floor {floor_case} {floor_ms:.5f} ms = {rate / 1e12:.2f} TB/s", file=sys.stderr)
BYTES = {"fog": 20, "glow": 16, "noise": 16}


def g(x, sig=4):
    v = float(x)
    if v == 0:
        return "0"
    if abs(v) < 1e-3:
        return f"{v:.2e}"
    if abs(v) >= 100:
        return f"{v:.1f}"
    return f"{v:.{sig}g}" if abs(v) >= 1 else f"{v:.4f}"


def table(effect):
    out = ["| knob | value | median ms | p90 ms | × floor | rel RMSE | max abs | FLIP | NaN | Inf |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["effect"] != effect:
            continue
        med = float(r["gpu_ms_median"])
        fl = w * h * BYTES[effect] / rate * 1e3
        out.append("| {} | {} | {} | {} | {:.1f} | {} | {} | {} | {} | {} |".format(
            r["knob"], r["value"], g(r["gpu_ms_median"]), g(r["gpu_ms_p90"]), med / fl,
            g(r["rel_rmse"]), g(r["max_abs"]), g(r["flip_mean"]), r["nan_count"], r["inf_count"]))
    return out


lines = open("BENCHMARKS.md").read().split("\n")
res, i, k = [], 0, 0
order = ["noise", "fog", "glow"]
while i < len(lines):
    if lines[i].startswith("| knob | value |") and k < len(order):
        res.extend(table(order[k]))
        k += 1
        i += 1
        while i < len(lines) and lines[i].startswith("|"):
            i += 1
        continue
    res.append(lines[i])
    i += 1
open("BENCHMARKS.md", "w").write("\n".join(res))

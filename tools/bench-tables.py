#!/usr/bin/env python3
"""Rewrite the noise, fog and glow tables of BENCHMARKS.md from a bench run.

    python3 tools/bench-tables.py DIR   # DIR holds bench.csv and overhead.csv of one run

DIR may also hold passes.csv (per-pass times of the same rows). The floor is the fastest
`copy_wg*` pass of overhead.csv (1080p Rgba16Float, 16 B/px, its pass scope `node/copy`; older
runs: `copy`); "x floor" = the row's pass time (sum of its passes in passes.csv; the node
median without it) / (row bytes at that rate): fog 20 B/px, glow 16 B/px, noise 16 B/px. Pass
against pass: the copy and the rows are timed by the same kind of timestamps. Prints the floor
and the copy's node-scope time so the Setup table can be updated by hand.
"""
import os
import csv
import sys

d = sys.argv[1]
rows = list(csv.DictReader(open(f"{d}/bench.csv")))
over = list(csv.DictReader(open(f"{d}/overhead.csv")))
copies = [(float(r["gpu_ms_median"]), r["case"]) for r in over
          if r["case"].startswith("copy_wg") and r["scope"] in ("copy", "node/copy")]
floor_ms, floor_case = min(copies)
node_copy = [float(r["gpu_ms_median"]) for r in over
             if r["case"] == floor_case and r["scope"] == "node"]
passes = {}
if os.path.exists(f"{d}/passes.csv"):
    for r in csv.DictReader(open(f"{d}/passes.csv")):
        if "/" in r["scope"]:
            key = (r["effect"], r["knob"], r["value"])
            passes[key] = passes.get(key, 0.0) + float(r["gpu_ms_median"])
w, h = int(rows[0]["width"]), int(rows[0]["height"])
rate = w * h * 16 / (floor_ms * 1e-3)  # bytes per second
print(f"floor {floor_case} {floor_ms:.5f} ms = {rate / 1e12:.2f} TB/s; node scope {node_copy}",
      file=sys.stderr)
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
    out = ["| knob | value | median ms | p90 ms | pass ms | × floor | rel RMSE | max abs | FLIP | NaN | Inf |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["effect"] != effect:
            continue
        key = (r["effect"], r["knob"], r["value"])
        pm = passes.get(key, float(r["gpu_ms_median"]))
        fl = w * h * BYTES[effect] / rate * 1e3
        out.append("| {} | {} | {} | {} | {} | {:.2f} | {} | {} | {} | {} | {} |".format(
            r["knob"], r["value"], g(r["gpu_ms_median"]), g(r["gpu_ms_p90"]), g(pm), pm / fl,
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

#!/usr/bin/env python3
"""Markdown table of results.csv (or of the labels given): setting, lambda/l, a/l, periodicity,
cycles, rms/floor, spatula contact %, mean theta, theta std, heap, seed, max overlap, wall time.
Usage: table.py [--csv results.csv] [LABEL ...]     Python 3 stdlib only."""
import argparse, csv, os

HERE = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("--csv", default=os.path.join(HERE, "results.csv"))
ap.add_argument("labels", nargs="*")
a = ap.parse_args()
rows = list(csv.DictReader(open(a.csv)))
if a.labels:
    by = {r["label"]: r for r in rows}
    rows = [by[l] for l in a.labels if l in by]


def f(v, fmt="%.3g", scale=1.0):
    try:
        return fmt % (float(v) * scale)
    except ValueError:
        return "–"


print("| run | --set | λ/l | a/l | periodicity | cycles | rms/floor | spatula % | ⟨θ⟩ ° | σθ ° | ⟨S_h⟩ | seed | max δ/d | wall s | stable |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print("| %s | `%s` | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
        r["label"], r["sets"] or "(base)", f(r["lambda_over_l"]), f(r["a_over_l"], "%.3f"), f(r["periodicity"], "%.2f"),
        r["cycles"], f(r["rms_over_floor"], "%.2f"), f(r["spatula_contact_fraction"], "%.0f", 100),
        f(r["mean_theta_deg"], "%.1f"), f(r["theta_std_deg"], "%.1f"), f(r["mean_heap_grains"], "%.0f"), r["seed"],
        f(r["max_overlap_over_d"], "%.1e"), f(r["wall_seconds"], "%.0f"),
        "exit %s" % r["exit"] if r["exit"] != "0" else r["stable"]))

#!/usr/bin/env python3
"""Append the runs of a `sandslider sweep` folder to results.csv as rows of run_list.py's format.

Usage: sweep_rows.py SWEEP_DIR --prefix PREFIX [--csv results.csv] [--scene-label NAME]

Each finished run (DIR/runs/<id>/summary.json) becomes one row: label PREFIX + its overrides in
short form (e.g. map_sp0.5_m0.009174_s1), sets = its --set overrides (bed.seed included), the
summary.json fields and the signal statistics of run_list.py. Labels already in the CSV are
skipped. Python 3 stdlib only.
"""
import argparse, csv, json, os, sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from run_list import append_row, signal_stats, summary_fields  # noqa: E402

SHORT = {"slider.disk_spacing_ratio": "sp", "slider.mass_g": "m", "bed.seed": "s"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sweep_dir")
    ap.add_argument("--prefix", required=True)
    ap.add_argument("--csv", default=os.path.join(HERE, "results.csv"))
    ap.add_argument("--scene-label", default="")
    a = ap.parse_args()
    man = json.load(open(os.path.join(a.sweep_dir, "manifest.json")))
    scene = a.scene_label or os.path.basename(man.get("scene", ""))
    done = set()
    if os.path.exists(a.csv):
        with open(a.csv) as f:
            done = {r["label"] for r in csv.DictReader(f)}
    n = 0
    for r in man["runs"]:
        run = os.path.join(a.sweep_dir, "runs", r["id"])
        sp = os.path.join(run, "summary.json")
        if not os.path.exists(sp):
            continue
        parts = []
        for o in r["overrides"]:
            k, v = o.split("=", 1)
            parts.append(SHORT.get(k, k.split(".")[-1]) + v)
        label = a.prefix + "_".join(parts)
        if label in done:
            continue
        summ = json.load(open(sp))
        row = {"label": label, "sets": " ".join(r["overrides"]), "scene": scene}
        row.update(summary_fields(summ))
        row.update(signal_stats(os.path.join(run, "signals.csv")))
        row["exit"] = 0
        row["elapsed_s"] = "%.0f" % summ.get("wall_seconds", 0)
        append_row(a.csv, row)
        n += 1
        print("%s: periodicity %s lambda/l %s a/l %s stable %s" % (
            label, row["periodicity"], row["lambda_over_l"], row["a_over_l"], row["stable"]))
    print("%d rows appended to %s" % (n, a.csv))


if __name__ == "__main__":
    main()

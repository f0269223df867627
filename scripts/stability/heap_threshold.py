#!/usr/bin/env python3
"""The heap threshold control: S_h counted at 50 % and 75 % of v against the setting's 62.5 %, on
runs of the same physics (the threshold only counts; the pitch signal must be the same). Prints, per
bed, the mean S_h at each threshold and the correlation of the S_h traces along the track.

  python3 scripts/stability/heap_threshold.py RUNS_ROOT BED...

RUNS_ROOT holds rs_s<bed>, rs_h050_s<bed> and rs_h075_s<bed> (scripts/stability/lists/07_controls.txt).
"""
import csv, math, os, sys


def col(path, name):
    with open(path) as f:
        return [float(row[name]) for row in csv.DictReader(f)]


def corr(a, b):
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    ma, mb = sum(a) / n, sum(b) / n
    sa = math.sqrt(sum((x - ma) ** 2 for x in a))
    sb = math.sqrt(sum((y - mb) ** 2 for y in b))
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / (sa * sb) if sa > 0 and sb > 0 else float("nan")


def main():
    root = sys.argv[1]
    for bed in sys.argv[2:]:
        base_dir = os.path.join(root, "rs_s%s" % bed)
        if not os.path.exists(os.path.join(base_dir, "signals.csv")):
            print("bed %s: no run at 62.5 %%" % bed)
            continue
        base = col(os.path.join(base_dir, "signals.csv"), "heap_grains")
        theta = col(os.path.join(base_dir, "signals.csv"), "theta_deg")
        for h, pct in (("h050", 50), ("h075", 75)):
            path = os.path.join(root, "rs_%s_s%s" % (h, bed), "signals.csv")
            if not os.path.exists(path):
                continue
            o = col(path, "heap_grains")
            same = col(path, "theta_deg") == theta
            print("bed %s, %d %%: mean S_h %.1f (62.5 %%: %.1f), correlation of the S_h traces %.3f, the same pitch signal: %s"
                  % (bed, pct, sum(o) / len(o), sum(base) / len(base), corr(base, o), "yes" if same else "NO"))


if __name__ == "__main__":
    main()

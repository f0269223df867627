#!/usr/bin/env python3
"""Text summary of one run's signals, per bin of travel (default: l/2).

Usage: sigsummary.py RUN_DIR [--bin-mm B]
Per bin: theta mean/min/max (deg), y - y0 (mm), heap S_h mean/max (grains), spatula contact
fraction, rear-corner trace h_rear (mm) and the wake h - h0 (mm, topography.csv) with a bar.
Python 3 stdlib only.
"""
import argparse, csv, json, os


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--bin-mm", type=float, default=0.0)
    a = ap.parse_args()
    summ = json.load(open(os.path.join(a.run, "summary.json")))
    l = summ["slider_length_mm"]
    b = a.bin_mm or l / 2
    sig = list(csv.DictReader(open(os.path.join(a.run, "signals.csv"))))
    topo = list(csv.DictReader(open(os.path.join(a.run, "topography.csv"))))
    bins = {}
    for r in sig:
        k = int(float(r["x_mm"]) // b)
        bins.setdefault(k, {"th": [], "y": [], "hp": [], "tf": [], "hr": []})
        d = bins[k]
        d["th"].append(float(r["theta_deg"]))
        d["y"].append(float(r["y_minus_y0_mm"]))
        d["hp"].append(float(r["heap_grains"]))
        d["tf"].append(1.0 if int(r["touching_front"]) > 0 else 0.0)
        d["hr"].append(float(r["h_rear_minus_h0_mm"]))
    tb = {}
    for r in topo:
        k = int(float(r["x_mm"]) // b)
        tb.setdefault(k, []).append(float(r["h_minus_h0_mm"]))
    mean = lambda v: sum(v) / len(v) if v else float("nan")
    print("%s: l=%g mm, P=%.3g Pa, periodicity=%.3g lambda/l=%s a/l=%s cycles=%s rms/floor=%s stable=%s" % (
        a.run, l, summ["pressure_Pa"], summ["periodicity"], summ["lambda_over_l"], summ["a_over_l"],
        summ["cycles"], summ["rms_over_floor"], summ["stable"]))
    print("%7s %6s %6s %6s %7s %6s %5s %5s %7s %7s  wake" % ("x/l", "th", "thmin", "thmax", "y-y0", "Sh", "Shmx",
                                                         "spat", "h_rear", "h-h0"))
    for k in sorted(bins):
        d = bins[k]
        h = mean(tb.get(k, []))
        bar = ""
        if h == h:
            n = int(round(h / 0.05))  # one character per 0.05 mm
            bar = ("|" + "+" * min(n, 40)) if n >= 0 else ("-" * min(-n, 40) + "|").rjust(41)[-41:]
        print("%7.2f %6.2f %6.2f %6.2f %7.3f %6.1f %5d %5.2f %7.3f %7.3f  %s" % (
            k * b / l, mean(d["th"]), min(d["th"]), max(d["th"]), mean(d["y"]), mean(d["hp"]), max(d["hp"]),
            mean(d["tf"]), mean(d["hr"]), h, bar))


if __name__ == "__main__":
    main()

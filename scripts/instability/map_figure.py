#!/usr/bin/env python3
"""The map figure of docs/instability.md (img/instability_map.png): periodicity, lambda/l and a/l against P,
one colour per bottom disk spacing, a symbol per bed, the mean over beds as a line.

Usage: map_figure.py SWEEP_DIR OUT.png [--title T]    (needs gnuplot with pngcairo)
Reads SWEEP_DIR/manifest.json and each run's summary.json (runs not finished are left out).
"""
import argparse, json, os, subprocess, tempfile

ap = argparse.ArgumentParser()
ap.add_argument("sweep_dir")
ap.add_argument("out")
ap.add_argument("--title", default="RS map: periodicity, lambda/l, a/l against P and bottom disk spacing")
a = ap.parse_args()
man = json.load(open(os.path.join(a.sweep_dir, "manifest.json")))
rows = []
for r in man["runs"]:
    p = os.path.join(a.sweep_dir, "runs", r["id"], "summary.json")
    if not os.path.exists(p):
        continue
    s = json.load(open(p))
    ov = dict(o.split("=", 1) for o in r["overrides"])
    sp = float(ov.get("slider.disk_spacing_ratio", "0.5"))
    f = lambda v: "NaN" if v is None else "%.6g" % v
    rows.append((sp, round(s["pressure_Pa"]), r["seed"], f(s["periodicity"]), f(s["lambda_over_l"]),
                 f(s["a_over_l"]), 0 if s["stable"] else 1))
spacings = sorted({r[0] for r in rows})
seeds = sorted({r[2] for r in rows})
tmp = tempfile.mkdtemp()
colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
points = ["7", "5", "9", "13"]  # filled circle, filled square, filled triangle
open_points = ["6", "4", "8", "12"]
files = {}
for i, sp in enumerate(spacings):
    off = (i - (len(spacings) - 1) / 2) * 0.8  # small offsets in P so symbols do not overlap
    for sd in seeds:
        fn = os.path.join(tmp, "sp%g_s%d.dat" % (sp, sd))
        with open(fn, "w") as fh:
            for r in sorted(rows):
                if r[0] == sp and r[2] == sd:
                    fh.write("%g %s %s %s %d\n" % (r[1] + off, r[3], r[4], r[5], r[6]))
        files[(sp, sd)] = fn
    fn = os.path.join(tmp, "sp%g_mean.dat" % sp)
    with open(fn, "w") as fh:
        for P in sorted({r[1] for r in rows}):
            vals = [r for r in rows if r[0] == sp and r[1] == P]
            def mean(j):
                v = [float(x[j]) for x in vals if x[j] != "NaN"]
                return "%.6g" % (sum(v) / len(v)) if v else "NaN"
            fh.write("%g %s %s %s\n" % (P + off, mean(3), mean(4), mean(5)))
    files[(sp, "mean")] = fn


def panel(col, ylabel, extra="", key=True):
    cmds = []
    for i, sp in enumerate(spacings):
        c = colours[i % len(colours)]
        cmds.append('"%s" using 1:%d with lines lw 2 lc rgb "%s" title "%s"' % (
            files[(sp, "mean")], col, c, "spacing %g: mean over beds" % sp if key else ""))
        for j, sd in enumerate(seeds):
            # filled symbol: stable = false (ripples); open: stable
            cmds.append('"%s" using 1:($5==1?$%d:1/0) with points pt %s ps 1.6 lc rgb "%s" notitle' % (
                files[(sp, sd)], col, points[j], c))
            cmds.append('"%s" using 1:($5==0?$%d:1/0) with points pt %s ps 1.6 lc rgb "%s" notitle' % (
                files[(sp, sd)], col, open_points[j], c))
    if key:
        for j, sd in enumerate(seeds):
            cmds.append('1/0 with points pt %s ps 1.6 lc rgb "black" title "bed %d, ripples"' % (points[j], sd))
            cmds.append('1/0 with points pt %s ps 1.6 lc rgb "black" title "bed %d, stable"' % (open_points[j], sd))
    return 'set ylabel "%s"\n%s\nplot %s\n' % (ylabel, extra, ", \\\n  ".join(cmds))


gp = """set terminal pngcairo size 1000,1100 font ",11" noenhanced
set output "%s"
set multiplot layout 3,1 title "%s"
set grid
set lmargin 11
set xrange [10:40]
set key outside right top
set rmargin 30
set xtics (15, 25, 35)
""" % (a.out, a.title)
gp += panel(2, "periodicity", 'set yrange [-0.2:0.8]\nset arrow 1 from 10,0.3 to 40,0.3 nohead dt 2 lc rgb "black"')
gp += 'unset arrow 1\nset yrange [0:12]\n' + panel(3, "lambda / l (only where periodic)", key=False)
gp += 'set yrange [0:0.08]\nset xlabel "P (Pa)"\n' + panel(4, "a / l", key=False)
gp += "unset multiplot\n"
open(os.path.join(tmp, "map.gp"), "w").write(gp)
subprocess.run(["gnuplot", os.path.join(tmp, "map.gp")], check=True)
print("wrote %s (%d runs; gnuplot script %s)" % (a.out, len(rows), os.path.join(tmp, "map.gp")))

#!/usr/bin/env python3
"""The long-track figure of docs/instability.md (img/instability_long_track.png): the periodicity of 30 l stretches of
each wake along the track (`sandslider analyze --window-mm 30l --step-mm 10l`, the run's own
analysis), the whole-track value in the key, the threshold 0.3 dashed; below, the wake h - h0 of
one run (--wake; averaged over 5 d for the eye) with the stretches whose verdict says "ripples" shaded.

Usage: stretch_figure.py --bin SANDSLIDER [--wake RUN_DIR] OUT.png RUN_DIR...   (needs gnuplot with pngcairo)
Prints the stretch table (run, from_mm, periodicity, verdict) on stdout as well.
"""
import argparse, csv, io, json, os, subprocess, tempfile

ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True, help="the sandslider binary")
ap.add_argument("--window-l", type=float, default=30.0, help="stretch length in slider lengths")
ap.add_argument("--step-l", type=float, default=10.0, help="stretch step in slider lengths")
ap.add_argument("--title", default="RS over 90 l", help="what the runs are (the start of the title)")
ap.add_argument("--wake", help="the run whose wake the lower panel shows (default: the first)")
ap.add_argument("out")
ap.add_argument("runs", nargs="+")
a = ap.parse_args()

tmp = tempfile.mkdtemp()
series = []
for run in a.runs:
    s = json.load(open(os.path.join(run, "summary.json")))
    l = s["slider_length_mm"]
    out = subprocess.run([a.bin, "analyze", run, "--window-mm", str(a.window_l * l), "--step-mm", str(a.step_l * l)],
                         check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    name = os.path.basename(os.path.normpath(run))
    fn = os.path.join(tmp, name + ".dat")
    with open(fn, "w") as fh:
        for r in rows:
            centre = 0.5 * (float(r["from_mm"]) + float(r["to_mm"])) / l
            fh.write("%g %s %d\n" % (centre, r["periodicity"], 1 if r["stable"] == "false" else 0))
            print("%s from %s mm: periodicity %.2f, %s" % (name, r["from_mm"], float(r["periodicity"]), r["reason"]))
    series.append((name, fn, s["periodicity"], l, rows))

colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f"]
cmds = []
for i, (name, fn, per, l, rows) in enumerate(series):
    c = colours[i % len(colours)]
    cmds.append('"%s" using 1:2 with linespoints lw 2 pt 7 ps 0.8 lc rgb "%s" title "%s (whole track %.2f)"' % (fn, c, name, per))
    cmds.append('"%s" using 1:($3==1?$2:1/0) with points pt 7 ps 2.2 lc rgb "%s" notitle' % (fn, c))
w_run = a.wake or a.runs[0]
w_idx = [os.path.normpath(r) for r in a.runs].index(os.path.normpath(w_run))
name0, _, per0, l0, rows0 = series[w_idx]
topo = os.path.join(tmp, "topo.dat")
# display only: a centred moving average over 5 samples (5 d), the smoothing the analysis applies first
tp = list(csv.DictReader(open(os.path.join(w_run, "topography.csv"))))
def ma(col, k):
    lo, hi = max(0, k - 2), min(len(tp), k + 3)
    return sum(float(tp[j][col]) for j in range(lo, hi)) / (hi - lo)
with open(topo, "w") as fh:
    for k, r in enumerate(tp):
        fh.write("%g %.6g %.6g\n" % (float(r["x_mm"]) / l0, ma("h_minus_h0_mm", k), ma("initial_h_minus_h0_mm", k)))
xmax = float(tp[-1]["x_mm"]) / l0  # the wake of the --wake run sets both panels' x range
rects = ""
for k, r in enumerate(rows0):
    if r["stable"] == "false":
        rects += 'set object %d rect from %g, graph 0 to %g, graph 1 fc rgb "#ffe0a0" fs solid 0.5 noborder behind\n' % (
            k + 1, float(r["from_mm"]) / l0, float(r["to_mm"]) / l0)
gp = """set terminal pngcairo size 1100,900 font ",11" noenhanced
set output "%s"
set multiplot layout 2,1 title "%s: periodicity of %g l stretches every %g l (sandslider analyze), filled = verdict ripples"
set grid
set lmargin 11
set xrange [0:%g]
set key outside right top
set rmargin 36
set ylabel "periodicity of the stretch"
set xlabel "stretch centre / l"
set yrange [-0.4:0.9]
set arrow 1 from 0,0.3 to %g,0.3 nohead dt 2 lc rgb "black"
plot %s
unset arrow 1
set yrange [*:*]
set ylabel "h - h0 (mm)"
set xlabel "x / l"
set key inside left bottom opaque box
%s
plot "%s" using 1:3 with lines lc rgb "#b0b0b0" title "untouched bed", "%s" using 1:2 with lines lw 1.5 lc rgb "#1f77b4" title "wake of %s, 5 d average (shaded: verdict ripples)"
unset multiplot
""" % (a.out, a.title, a.window_l, a.step_l, xmax, xmax, ", \\\n  ".join(cmds), rects, topo, topo, name0)
open(os.path.join(tmp, "stretch.gp"), "w").write(gp)
subprocess.run(["gnuplot", os.path.join(tmp, "stretch.gp")], check=True)
print("wrote %s (%d runs; gnuplot script %s)" % (a.out, len(series), os.path.join(tmp, "stretch.gp")))

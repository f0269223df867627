#!/usr/bin/env python3
"""The pressure line of RS over 90 l (docs/img/instability_p_line.png): whole-track periodicity of each bed against P,
the verdict "ripples" filled, the mean of the beds as a line; from scripts/instability/results.csv.
Needs gnuplot.

  python3 scripts/instability/p_line_figure.py OUT.png
"""
import csv
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
# label prefix -> P (Pa); RS itself (25 Pa) is RS90_s<bed>
LINES = [("RS90_P125_s", 12.5), ("RS90_P15_s", 15.0), ("RS90_P175_s", 17.5), ("RS90_P20_s", 20.0), ("RS90_s", 25.0)]


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "p_line.png"
    rows = list(csv.DictReader(open(os.path.join(HERE, "results.csv"))))
    pts, means = [], []
    for prefix, p in LINES:
        vals = []
        for r in rows:
            lab = r["label"]
            if lab.startswith(prefix) and lab[len(prefix):].isdigit() and r["periodicity"]:
                per = float(r["periodicity"])
                vals.append(per)
                pts.append((p, per, 1 if r["stable"] == "False" else 0, int(lab[len(prefix):])))
        if vals:
            m = sum(vals) / len(vals)
            sd = (sum((v - m) ** 2 for v in vals) / max(1, len(vals) - 1)) ** 0.5
            means.append((p, m, sd, len(vals)))
    with tempfile.TemporaryDirectory() as d:
        fp, fm = os.path.join(d, "pts.dat"), os.path.join(d, "mean.dat")
        with open(fp, "w") as f:
            for p, per, rip, bed in pts:
                # a small offset per bed so that the six points of one P do not hide each other
                f.write("%g %g %d %d\n" % (p + 0.12 * (bed - 3.5), per, rip, bed))
        with open(fm, "w") as f:
            for p, m, sd, n in means:
                f.write("%g %g %g %d\n" % (p, m, sd, n))
        gp = f'''
set terminal pngcairo size 900,560 font ",11"
set output "{out}"
set title "RS over 90 l on the beds of session 4: whole-track periodicity against P"
set xlabel "P (Pa)"
set ylabel "periodicity (90 l)"
set xrange [11:26.5]
set yrange [0:0.65]
set grid
set key top right
set arrow from 11,0.3 to 26.5,0.3 nohead dt 2 lc rgb "#888888"
set label "threshold 0.3" at 11.2,0.315 tc rgb "#666666"
plot "{fm}" using 1:2:3 with yerrorlines lw 2 lc rgb "#1f4e9c" title "mean of the beds, +- sd", \\
     "{fp}" using 1:($3==0 ? $2 : 1/0) with points pt 6 ps 1.4 lc rgb "#333333" title "one bed (verdict: stable)", \\
     "{fp}" using 1:($3==1 ? $2 : 1/0) with points pt 7 ps 1.4 lc rgb "#c0392b" title "one bed (verdict: ripples)"
'''
        subprocess.run(["gnuplot"], input=gp, text=True, check=True)
    for p, m, sd, n in means:
        print("P = %g Pa: %d beds, mean %.3f, sd %.3f" % (p, n, m, sd))


if __name__ == "__main__":
    main()

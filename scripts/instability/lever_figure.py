#!/usr/bin/env python3
"""The lever figure of docs/instability.md (img/instability_levers_p20.png): each lever at the
low-pressure setting (RS at P = 20 Pa, 90 l), the whole-track periodicity of each run, one column
per lever, against the same setting with the defaults on its six 1150 mm beds (the first column);
the verdict "ripples" filled, the bed as the label. From scripts/instability/results.csv. Needs
gnuplot.

  python3 scripts/instability/lever_figure.py OUT.png
"""
import csv
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
# column label -> run label prefix (followed by the bed number)
LEVERS = [
    ("defaults", "RS90_P20_s"),
    ("e_n 0.1", "RS90_P20_en01_s"),
    ("e_n 0.9", "RS90_P20_en09_s"),
    ("k_T/k_N 0.1", "RS90_P20_kt01_s"),
    ("k_T/k_N 1", "RS90_P20_kt1_s"),
    ("mu_r 0.1", "RS90_P20_mur01_s"),
    ("settled at mu 0", "RS90_P20_settle0_s"),
]


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "levers.png"
    rows = list(csv.DictReader(open(os.path.join(HERE, "results.csv"))))
    pts = []
    for x, (name, prefix) in enumerate(LEVERS):
        for r in rows:
            lab = r["label"]
            if lab.startswith(prefix) and lab[len(prefix):].isdigit() and r["periodicity"]:
                pts.append((x, float(r["periodicity"]), 1 if r["stable"] == "False" else 0, int(lab[len(prefix):])))
    with tempfile.TemporaryDirectory() as d:
        fp = os.path.join(d, "pts.dat")
        with open(fp, "w") as f:
            for x, per, rip, bed in pts:
                f.write("%g %g %d %d\n" % (x + 0.06 * (bed - 3.5), per, rip, bed))
        xt = ", ".join('"%s" %d' % (name, x) for x, (name, _) in enumerate(LEVERS))
        gp = f'''
set terminal pngcairo size 1000,560 font ",11"
set output "{out}"
set title "RS at P = 20 Pa over 90 l: whole-track periodicity, one lever at a time (numbers: the bed)"
set ylabel "periodicity (90 l)"
set xrange [-0.6:{len(LEVERS) - 0.4}]
set yrange [0:0.6]
set xtics ({xt})
set grid ytics
set key top right
set arrow from -0.6,0.3 to {len(LEVERS) - 0.4},0.3 nohead dt 2 lc rgb "#888888"
set label "threshold 0.3" at -0.5,0.315 tc rgb "#666666"
plot "{fp}" using 1:($3==0 ? $2 : 1/0) with points pt 6 ps 1.6 lc rgb "#333333" title "verdict: stable", \\
     "{fp}" using 1:($3==1 ? $2 : 1/0) with points pt 7 ps 1.6 lc rgb "#c0392b" title "verdict: ripples", \\
     "{fp}" using ($1 + 0.12):2:(sprintf("%d", $4)) with labels font ",9" tc rgb "#555555" notitle
'''
        subprocess.run(["gnuplot"], input=gp, text=True, check=True)
    for x, (name, _) in enumerate(LEVERS):
        v = [p for (xx, p, _, _) in pts if xx == x]
        if v:
            print("%-16s %d runs, mean %.3f, range %.2f-%.2f" % (name, len(v), sum(v) / len(v), min(v), max(v)))


if __name__ == "__main__":
    main()

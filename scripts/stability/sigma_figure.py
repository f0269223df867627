#!/usr/bin/env python3
"""The growth-rate map as a figure: sigma (the pitch's growth per cycle after the kicks) of each run,
one column per setting, its bed as the label, and the mean over the beds with its standard error.
An open triangle is a run whose kicks died within one swing (sigma is then an upper bound).
Needs gnuplot (scripts/install-deps.sh installs it).

  python3 scripts/stability/sigma_figure.py RESULTS.csv OUT.png "TITLE" name=prefix [name=prefix ...]

name=prefix: a column called `name` holding the runs whose label is `prefix` followed by `_s<bed>`.
Prints the table of the columns (mean, standard error, n) on stdout.
"""
import csv, math, os, subprocess, sys, tempfile


def columns(rows, specs):
    out = []
    for name, prefix in specs:
        pts = []
        for r in rows:
            lab = r["label"]
            if lab.startswith(prefix + "_s") and lab[len(prefix) + 2:].isdigit() and r["growth_per_cycle"]:
                bound = r.get("k1_bound") == "true" and r.get("k2_bound") in ("true", "")
                pts.append((int(lab[len(prefix) + 2:]), float(r["growth_per_cycle"]), bound))
        g = [p[1] for p in pts]
        n = len(g)
        mean = sum(g) / n if n else float("nan")
        se = math.sqrt(sum((v - mean) ** 2 for v in g) / (n - 1) / n) if n > 1 else float("nan")
        out.append((name, pts, mean, se, n))
    return out


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    res, png, title = sys.argv[1:4]
    specs = [a.split("=", 1) for a in sys.argv[4:]]
    rows = list(csv.DictReader(open(res)))
    cols = columns(rows, specs)
    print("| setting | sigma (mean) | standard error | beds | per bed |")
    print("|---|---|---|---|---|")
    for name, pts, mean, se, n in cols:
        per = ", ".join("%d: %+.2f%s" % (b, g, " (bound)" if bd else "") for b, g, bd in sorted(pts))
        print("| %s | %+.2f | %.2f | %d | %s |" % (name, mean, se, n, per))
    with tempfile.TemporaryDirectory() as d:
        fp, fm = os.path.join(d, "pts.dat"), os.path.join(d, "mean.dat")
        with open(fp, "w") as f:
            for x, (name, pts, mean, se, n) in enumerate(cols):
                for bed, g, bd in pts:
                    f.write("%g %g %d %d\n" % (x - 0.15 + 0.05 * bed, g, 1 if bd else 0, bed))
        with open(fm, "w") as f:
            for x, (name, pts, mean, se, n) in enumerate(cols):
                if n:
                    f.write("%g %g %g\n" % (x + 0.3, mean, se if se == se else 0))
        xt = ", ".join('"%s" %d' % (name, x) for x, (name, *_r) in enumerate(cols))
        gp = f'''
set terminal pngcairo size 1100,600 font ",11"
set output "{png}"
set title "{title}"
set ylabel "growth per cycle {{/Symbol s}} of the pitch after the kicks"
set xrange [-0.6:{len(cols) - 0.4}]
set xtics ({xt})
set grid ytics
set bmargin 7
set key at screen 0.5,0.04 center horizontal
set arrow from -0.6,0 to {len(cols) - 0.4},0 nohead lw 1.5 lc rgb "#888888"
set label "sustained above, damped below" at -0.5,0.08 tc rgb "#666666"
plot "{fp}" using 1:($3==0 ? $2 : 1/0) with points pt 6 ps 1.4 lc rgb "#333333" title "one bed", \\
     "{fp}" using 1:($3==1 ? $2 : 1/0) with points pt 8 ps 1.4 lc rgb "#333333" title "one bed, bound", \\
     "{fp}" using ($1 + 0.07):2:(sprintf("%d", $4)) with labels font ",8" tc rgb "#777777" notitle, \\
     "{fm}" using 1:2:3 with yerrorbars pt 5 ps 1.3 lw 2 lc rgb "#c0392b" title "mean over the beds +- standard error"
'''
        subprocess.run(["gnuplot"], input=gp, text=True, check=True)


if __name__ == "__main__":
    main()

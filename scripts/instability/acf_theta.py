#!/usr/bin/env python3
"""Supplementary diagnostic (not the verdict, which is summary.json's `periodicity` of the wake):
the first autocorrelation peak after the first minimum of a slider signal (theta by default),
linearly detrended, skipping the first l of travel, with the same walk as analysis.h
(prominence 0.05). Usage: acf_theta.py RUN_DIR [COLUMN]  -> column, ACF peak height, its lag / l.
Python 3 stdlib only (O(n^2), fine for a few thousand samples)."""
import csv, json, os, sys

run = sys.argv[1]
col = sys.argv[2] if len(sys.argv) > 2 else "theta_deg"
l = json.load(open(os.path.join(run, "summary.json")))["slider_length_mm"]
rows = list(csv.DictReader(open(os.path.join(run, "signals.csv"))))
xs = [float(r["x_mm"]) for r in rows]
vs = [float(r[col]) for r in rows]
pts = [(x, v) for x, v in zip(xs, vs) if x >= l]
x = [p[0] for p in pts]; v = [p[1] for p in pts]
n = len(v)
mx, mv = sum(x) / n, sum(v) / n
sxx = sum((a - mx) ** 2 for a in x)
b = sum((a - mx) * (c - mv) for a, c in zip(x, v)) / sxx
v = [c - mv - b * (a - mx) for a, c in zip(x, v)]
dx = (x[-1] - x[0]) / (n - 1)
acf = []
for k in range(n // 2):
    s = sum(v[i] * v[i + k] for i in range(n - k))
    e1 = sum(v[i] ** 2 for i in range(n - k)); e2 = sum(v[i] ** 2 for i in range(k, n))
    acf.append(s / (e1 * e2) ** 0.5 if e1 > 0 and e2 > 0 else 0.0)
prom = 0.05
kmin, found = 0, None
for k in range(1, len(acf)):
    if acf[k] < acf[kmin]:
        kmin = k
    elif acf[k] > acf[kmin] + prom:
        break
else:
    kmin = None
if kmin is not None:
    kmax = kmin
    for k in range(kmin, len(acf)):
        if acf[k] > acf[kmax]:
            kmax = k
        elif acf[k] < acf[kmax] - prom:
            found = kmax
            break
if found is None:
    print("%s %s: no ACF peak" % (run, col))
else:
    print("%s %s: ACF peak %.2f at lag %.2f l (first minimum %.2f at %.2f l)" % (
        run, col, acf[found], found * dx / l, acf[kmin], kmin * dx / l))

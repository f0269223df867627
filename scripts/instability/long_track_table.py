#!/usr/bin/env python3
"""The long-track table of docs/instability.md (the 90 l runs on 1150 mm beds): for each 90 l run, the whole-track
periodicity, a/l, cycles, mean cycle and ACF wavelength over l, the three non-overlapping 30 l
stretches, and how many 30 l stretches every 10 l reach periodicity 0.3 and get the verdict
"ripples" -- all from `sandslider analyze`, the run's own analysis, unchanged.

Usage: long_track_table.py --bin SANDSLIDER RUN_DIR...   (Markdown table, then the pooled counts)
"""
import argparse, csv, io, json, os, statistics as st, subprocess

ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True, help="the sandslider binary (analyze)")
ap.add_argument("runs", nargs="+")
a = ap.parse_args()


def analyze(run, *args):
    out = subprocess.run([a.bin, "analyze", run, *args], check=True, capture_output=True, text=True).stdout
    return list(csv.DictReader(io.StringIO(out)))


whole, nonov, step, verdicts = [], [], [], 0
print("| run | bed | periodicity 90 l | a/l | cycles | mean cycle / l | ACF λ / l | "
      "30 l stretches (0-30, 30-60, 60-90 l) | stretches ≥ 0.3 (step 10 l) | verdict ripples |")
print("|---|---|---|---|---|---|---|---|---|---|")
for r in a.runs:
    s = json.load(open(os.path.join(r, "summary.json")))
    l = s["slider_length_mm"]
    w = analyze(r)[0]
    n3 = analyze(r, "--window-mm", str(round(30 * l) - 1))   # 359 mm at l = 12: three stretches fit
    s10 = analyze(r, "--window-mm", str(30 * l), "--step-mm", str(10 * l))
    whole.append(float(w["periodicity"]))
    nonov += [float(x["periodicity"]) for x in n3]
    step += [float(x["periodicity"]) for x in s10]
    rip = sum(x["stable"] == "false" for x in s10)
    verdicts += rip
    f = lambda v: "–" if v == "" else "%.2f" % (float(v) / l)
    print("| %s | %d | %.2f | %.3f | %s | %s | %s | %s | %d of %d | %d of %d |" % (
        os.path.basename(os.path.normpath(r)), s["seed"], float(w["periodicity"]), s["a_over_l"], w["cycles"],
        f(w["cycle_mean_mm"]), f(w["wavelength_acf_mm"]), ", ".join("%.2f" % float(x["periodicity"]) for x in n3),
        sum(float(x["periodicity"]) >= 0.3 for x in s10), len(s10), rip, len(s10)))
print()
sd = lambda v: st.stdev(v) if len(v) > 1 else float("nan")
print("whole track: n=%d mean %.3f sd %.3f min %.2f max %.2f" % (len(whole), st.mean(whole), sd(whole), min(whole), max(whole)))
print("30 l non-overlapping stretches: n=%d mean %.3f sd %.3f, >= 0.3: %d" % (len(nonov), st.mean(nonov), sd(nonov), sum(v >= 0.3 for v in nonov)))
print("30 l stretches every 10 l: n=%d, >= 0.3: %d, verdict ripples: %d" % (len(step), sum(v >= 0.3 for v in step), verdicts))

#!/usr/bin/env python3
"""Run a list of sandslider settings one at a time and collect summary.json into a CSV.

Usage: run_list.py LIST [--scene base.toml] [--out-root DIR] [--csv results.csv]
                        [--bin PATH] [--cache DIR] [--force]

LIST: one run per line, `label key=value key=value ...` (the --set overrides of that run);
`#` starts a comment. A run whose label is already in the CSV is skipped (resume) unless
--force. Runs are strictly sequential (one simulation at a time). Python 3 stdlib only.
"""
import argparse, csv, json, os, shlex, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
FIELDS = ["wavelength_mm", "amplitude_mm", "lambda_over_l", "a_over_l", "periodicity", "cycles",
          "rms_over_floor", "stable", "reason", "mean_theta_deg", "spatula_contact_fraction",
          "mean_heap_grains", "drag_over_mg", "pressure_Pa", "distance_mm", "wall_seconds",
          "grain_steps_per_second", "seed"]
EXTRA = ["max_overlap_over_d", "theta_std_deg", "heap_max", "heap_zero_fraction", "exit", "elapsed_s"]


def signal_stats(path):
    """max overlap, std of theta, heap max and fraction of samples with an empty heap."""
    out = {"max_overlap_over_d": "", "theta_std_deg": "", "heap_max": "", "heap_zero_fraction": ""}
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError:
        return out
    if not rows:
        return out
    ov = [float(r["max_overlap_over_d"]) for r in rows]
    th = [float(r["theta_deg"]) for r in rows]
    hp = [float(r["heap_grains"]) for r in rows]
    m = sum(th) / len(th)
    out["max_overlap_over_d"] = "%.3g" % max(ov)
    out["theta_std_deg"] = "%.3g" % (sum((t - m) ** 2 for t in th) / len(th)) ** 0.5
    out["heap_max"] = "%d" % max(hp)
    half = hp[len(hp) // 4:]  # after the first quarter of the track
    out["heap_zero_fraction"] = "%.3g" % (sum(1 for h in half if h == 0) / len(half))
    return out


def summary_fields(summ):
    """The FIELDS of a summary.json as results.csv writes them ("" where missing)."""
    row = {}
    for k in FIELDS:
        v = summ.get(k, "")
        row[k] = "" if v is None else ("%.4g" % v if isinstance(v, float) else v)
    return row


def append_row(csv_path, row):
    """One row appended to results.csv, its header first when the file is new."""
    new_file = not os.path.exists(csv_path)
    with open(csv_path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["label", "sets", "scene"] + FIELDS + EXTRA)
        if new_file:
            w.writeheader()
        w.writerow(row)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("list")
    ap.add_argument("--scene", default=os.path.join(HERE, "base.toml"))
    ap.add_argument("--out-root", default="/tmp/instability-runs")
    ap.add_argument("--csv", default=os.path.join(HERE, "results.csv"))
    ap.add_argument("--bin", default="/work/main/build-explore/sandslider")
    ap.add_argument("--cache", default="/tmp/sandslider-cache")
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args()

    done = set()
    if os.path.exists(a.csv):
        with open(a.csv) as f:
            done = {r["label"] for r in csv.DictReader(f)}
    runs = []
    with open(a.list) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                parts = shlex.split(line)
                runs.append((parts[0], parts[1:]))
    for label, sets in runs:
        if label in done and not a.force:
            print("skip %s (in %s)" % (label, a.csv))
            continue
        out = os.path.join(a.out_root, label)
        cmd = [a.bin, "run", a.scene, "--out", out, "--cache", a.cache, "-q"]
        for s in sets:
            cmd += ["--set", s]
        print("run %s: %s" % (label, " ".join(shlex.quote(c) for c in cmd)), flush=True)
        t0 = time.time()
        p = subprocess.run(cmd, capture_output=True, text=True)
        el = time.time() - t0
        row = {"label": label, "sets": " ".join(sets), "scene": os.path.relpath(a.scene, HERE)}
        summ = {}
        if p.returncode == 0:
            with open(os.path.join(out, "summary.json")) as f:
                summ = json.load(f)
        else:
            sys.stderr.write(p.stderr[-2000:])
        row.update(summary_fields(summ))
        row.update(signal_stats(os.path.join(out, "signals.csv")))
        row["exit"] = p.returncode
        row["elapsed_s"] = "%.0f" % el
        append_row(a.csv, row)
        print("  -> per=%s lam/l=%s a/l=%s cyc=%s rms/fl=%s spat=%s th=%s heap=%s ov=%s %s (%.0f s)" % (
            row["periodicity"], row["lambda_over_l"], row["a_over_l"], row["cycles"], row["rms_over_floor"],
            row["spatula_contact_fraction"], row["mean_theta_deg"], row["mean_heap_grains"],
            row["max_overlap_over_d"], row["stable"], el), flush=True)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Run a list of kicked runs (N at a time, niced) and collect their kick responses into a CSV.

Usage: run_kicks.py LIST [--scene assets/scenes/stability_small.toml] [--bin build/sandslider]
                         [--out-root DIR] [--csv scripts/stability/results.csv] [--jobs 2]

LIST: one run per line, `label key=value key=value ...` (the --set overrides of that run);
`#` starts a comment. A label already in the CSV is skipped, so a stopped list resumes. Each row
holds the run's overrides, the headline of summary.json's "kick" (the pitch's growth per cycle
over the kicks, its standard error, lambda/l), the start's response, the wake's, and the wake
analysis' periodicity and verdict. Python 3 stdlib only.

--refit: run nothing; refit the kick responses of the list's existing run folders with BIN's
`analyze --kicks` (a newer analysis on older runs) and write their rows to --csv.
"""
import argparse, csv, json, os, shlex, subprocess, sys, threading, time

FIELDS = ["label", "sets", "seed", "growth_per_cycle", "growth_err", "n_fitted", "lambda_over_l", "late_over_first",
          "k1_growth", "k1_bound", "k2_growth", "k2_bound", "start_growth", "start_bound",
          "start_lambda_over_l", "wake_k1_growth", "wake_k2_growth", "wake_start_growth",
          "periodicity", "stable", "a_over_l", "mean_theta_deg", "spatula_contact_fraction",
          "mean_heap_grains", "drag_over_mg", "pressure_Pa", "max_overlap_over_d", "wall_seconds",
          "exit", "binary", "first_swing_deg", "late_swing_deg"]


def append_rows(path, rows):
    """Appends rows to the CSV, in the columns of its own header when it has one (a CSV begun by
    an older runner keeps its columns; new fields are left out of it)."""
    header = FIELDS
    if os.path.exists(path) and os.path.getsize(path) > 0:
        with open(path, newline="") as f:
            header = next(csv.reader(f))
    new = not os.path.exists(path) or os.path.getsize(path) == 0
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerows(rows)


def cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "%.6g" % v
    return str(v)


def row_of(label, sets, summary, code, binary):
    r = {"label": label, "sets": " ".join(sets), "exit": code, "binary": binary}
    if summary is None:
        return r
    k = summary.get("kick", {})
    r.update({f: summary.get(f) for f in ["periodicity", "stable", "a_over_l", "mean_theta_deg",
                                          "spatula_contact_fraction", "mean_heap_grains", "drag_over_mg",
                                          "pressure_Pa", "max_overlap_over_d", "wall_seconds", "seed"]})
    r.update({f: k.get(f) for f in ["growth_per_cycle", "growth_err", "n_fitted", "lambda_over_l", "late_over_first"]})
    kicks = [x for x in k.get("responses", []) if x.get("kind") == "kick"]
    start = [x for x in k.get("responses", []) if x.get("kind") == "start"]
    for name, resp in [("k1", kicks[0] if kicks else None), ("k2", kicks[1] if len(kicks) > 1 else None),
                       ("start", start[0] if start else None)]:
        if resp is None:
            continue
        r[name + "_growth"] = resp["theta"].get("growth_per_cycle")
        r[name + "_bound"] = resp["theta"].get("upper_bound")
        r["wake_" + name + "_growth"] = resp["wake"].get("growth_per_cycle")
        if name == "start":
            r["start_lambda_over_l"] = resp["theta"].get("lambda_over_l")
    # the pitch's first and late swings after the kicks (mean over the kicks, degrees): a late swing
    # well above the noise floor is a sustained oscillation, whatever the first swings' decay says
    for f, key in [("first_swing_deg", "first_swing_deg"), ("late_swing_deg", "late_swing_deg")]:
        v = [x["theta"].get(key) for x in kicks if isinstance(x.get("theta", {}).get(key), (int, float))]
        r[f] = sum(v) / len(v) if v else None
    return {f: cell(r.get(f)) for f in FIELDS}


def refit(a, runs):
    """Rows of the list's existing runs, their kick responses refitted by a.bin's analyze --kicks."""
    rows = []
    for label, sets in runs:
        out = os.path.join(a.out_root, label)
        try:
            with open(os.path.join(out, "summary.json")) as f:
                summary = json.load(f)
        except (OSError, ValueError):
            continue
        # runs made before summary.json had it: the scene's signal grid, so that the refit uses the run's own
        summary.setdefault("signal_every_mm", 0.25)
        with open(os.path.join(out, "summary.json"), "w") as f:
            json.dump(summary, f, indent=2)
        p = subprocess.run([a.bin, "analyze", out, "--kicks", "--json"], capture_output=True, text=True)
        if p.returncode != 0:
            print("run_kicks: refit of %s failed: %s" % (label, p.stderr.strip()), file=sys.stderr)
            continue
        summary["kick"] = json.loads(p.stdout)
        rows.append(row_of(label, sets, summary, 0, a.bin + " (refit)"))
    append_rows(a.csv, rows)
    print("run_kicks: refitted %d runs into %s" % (len(rows), a.csv), file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("list")
    ap.add_argument("--scene", default="assets/scenes/stability_small.toml")
    ap.add_argument("--bin", default="build/sandslider")
    ap.add_argument("--out-root", default="/tmp/stability_runs")
    ap.add_argument("--csv", default="scripts/stability/results.csv")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--refit", action="store_true", help="refit the existing runs' kick responses; run nothing")
    a = ap.parse_args()
    runs = []
    for line in open(a.list):
        line = line.split("#", 1)[0].strip()
        if line:
            parts = shlex.split(line)
            runs.append((parts[0], parts[1:]))
    if a.refit:
        refit(a, runs)
        return
    done = set()
    if os.path.exists(a.csv):
        with open(a.csv) as f:
            done = {r["label"] for r in csv.DictReader(f)}
    todo = [r for r in runs if r[0] not in done]
    print("run_kicks: %d runs, %d done, %d to run, %d at a time" % (len(runs), len(runs) - len(todo), len(todo), a.jobs),
          file=sys.stderr)
    lock = threading.Lock()

    def worker():
        while True:
            with lock:
                if not todo:
                    return
                label, sets = todo.pop(0)
            out = os.path.join(a.out_root, label)
            cmd = ["nice", "-n", "15", a.bin, "run", a.scene, "--out", out, "-q"]
            for s in sets:
                cmd += ["--set", s]
            t0 = time.time()
            with open(out + ".log", "w") if os.path.isdir(a.out_root) else open(os.devnull, "w") as log:
                code = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
            summary = None
            try:
                with open(os.path.join(out, "summary.json")) as f:
                    summary = json.load(f)
            except (OSError, ValueError):
                pass
            row = row_of(label, sets, summary, code, a.bin)
            with lock:
                append_rows(a.csv, [row])
                print("run_kicks: %s exit %d in %.0f s: growth %s +- %s" %
                      (label, code, time.time() - t0, row.get("growth_per_cycle"), row.get("growth_err")), file=sys.stderr)

    os.makedirs(a.out_root, exist_ok=True)
    threads = [threading.Thread(target=worker) for _ in range(a.jobs)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


if __name__ == "__main__":
    main()

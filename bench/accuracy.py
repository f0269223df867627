#!/usr/bin/env python3
"""Speed against error: a ladder of `sandslider run SCENE --set ...` settings, one lever
at a time against a reference setting, then a CSV table and a PNG plot of cost against the
relative error of lambda and a.

  python3 bench/accuracy.py --dry-run                 # list the runs and their commands
  python3 bench/accuracy.py --only dt_tc10,kn50       # run some of the ladder (others skipped)
  python3 bench/accuracy.py                           # run every missing rung, then table + plot
  python3 bench/accuracy.py --table-only              # no simulation: table + plot of what exists

Each rung is run in OUT/<label>/ as two timed processes (nice -n NICE, one at a time):
  sandslider bed SCENE --set ... --cache CACHE -q --out OUT/<label>/bed   (the bed of that setting:
      k_N and dt are part of the bed's hash, so those levers settle their own bed)
  sandslider run SCENE --set ... --cache CACHE -q --out OUT/<label>
and their wall and CPU seconds (user + sys, from wait4) go to OUT/<label>/bench_timing.json.
Resumable: a rung whose summary.json exists is not run again.

Runs made elsewhere (same scene, same binary) join the table with --reuse LABEL=DIR[:LEVER]
(repeatable), e.g. the seed runs that give the seed-to-seed spread; their CPU time is unknown
unless DIR/bench_timing.json exists (the table then says "-" and the plot uses the wall time
from summary.json, marked as such).

Relative errors are against the rung --ref (default "ref") or, for a rung on another bed
(bed.seed=N), against the reference setting's run on that bed (a seed row, column `vs`; the
seed rows themselves are given against --ref: that is the spread):
(x - x_ref) / x_ref for lambda/l and a/l. lambda/l is the analysis' verdict wavelength: null (no regular train) gives no error ("-").
The seed spread: every row whose lever is "seed" (and the reference) gives the band min..max of
lambda/l, a/l and periodicity that the other levers are compared with (column `in_spread`); the
wide spread adds the rows of lever "perturbed" (--reuse LABEL=DIR:perturbed: the reference
setting changed by far less than any physical effect, e.g. the slider mass by 0.06 %, i.e. more
realizations of the same chaotic run; column `in_spread_wide`).

Python 3 stdlib only; the plot is made by gnuplot (pngcairo) when it is on PATH.
"""
import argparse, csv, json, os, shutil, subprocess, sys, time

from timing import timed  # bench/timing.py

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# label, lever, --set overrides (against the scene as it is)[, another scene, relative to the repository]
LADDER = [
    ("ref",       "reference", []),
    ("dt_tc10",   "dt",  ["run.dt_over_tc=0.1"]),
    ("dt_tc50",   "dt",  ["run.dt_over_tc=0.02"]),
    ("dt_tc100",  "dt",  ["run.dt_over_tc=0.01"]),
    ("kn10",      "k_N", ["contact.kn_N_per_m=10"]),
    ("kn25",      "k_N", ["contact.kn_N_per_m=25"]),
    ("kn50",      "k_N", ["contact.kn_N_per_m=50"]),
    ("kn200",     "k_N", ["contact.kn_N_per_m=200"]),
    ("kn1000",    "k_N", ["contact.kn_N_per_m=1000"]),
    # the fine reference: dt = t_c/100 at the paper's k_N (15.8x the reference's steps)
    ("fine",      "fine", ["contact.kn_N_per_m=1000", "run.dt_over_tc=0.01"]),
    ("fine_s3",   "fine", ["contact.kn_N_per_m=1000", "run.dt_over_tc=0.01", "bed.seed=3"]),
    ("v10",       "v",   ["drive.speed_mm_s=10"]),
    ("v160",      "v",   ["drive.speed_mm_s=160"]),
    ("v400",      "v",   ["drive.speed_mm_s=400"]),
    # the window half as long ahead and behind (default 20 and 30 mm)
    ("win05",     "window", ["window.ahead_mm=10", "window.behind_mm=15"]),
    # the two cheap levers that came closest, together
    ("v80_dt10",  "combined", ["drive.speed_mm_s=80", "run.dt_over_tc=0.1"]),
    # the same levers on another bed: compared with that bed's reference run (same seed)
    ("kn200_s3",  "k_N", ["contact.kn_N_per_m=200", "bed.seed=3"]),
    ("kn1000_s3", "k_N", ["contact.kn_N_per_m=1000", "bed.seed=3"]),
    ("dt_tc10_s3", "dt", ["run.dt_over_tc=0.1", "bed.seed=3"]),
    ("dt_tc50_s3", "dt", ["run.dt_over_tc=0.02", "bed.seed=3"]),
    ("v80_s3",    "v",   ["drive.speed_mm_s=80", "bed.seed=3"]),
    ("v80_s2",    "v",   ["drive.speed_mm_s=80", "bed.seed=2"]),
    ("v80_s4",    "v",   ["drive.speed_mm_s=80", "bed.seed=4"]),
    # the faithful preset (paper's k_N and h0) over two short stretches: its cost per mm is the
    # difference of the two (the rest phase and the start cancel); not compared for error
    ("faithful_20mm", "cost", ["run.distance_mm=20"], "assets/scenes/faithful.toml"),
    ("faithful_50mm", "cost", ["run.distance_mm=50"], "assets/scenes/faithful.toml"),
    # and over its whole 360 mm: the measured speed-up of fast over faithful, and faithful's own wake
    ("faithful",  "cost", [], "assets/scenes/faithful.toml"),
]
# the lever of the fine reference rungs: every run's errors are also taken against the one of its bed
FINE_LEVER = "fine"
# rungs not run unless named in --only (too costly for a shared 2-core machine)
OPTIONAL = {"dt_tc100", "fine", "fine_s3", "kn10", "v10", "v160", "v400", "win05", "v80_dt10", "kn25", "faithful_20mm", "faithful_50mm", "faithful", "kn200_s3", "kn1000_s3", "dt_tc10_s3", "dt_tc50_s3", "v80_s3", "v80_s2", "v80_s4"}

COLUMNS = ["label", "lever", "set", "wall_s", "cpu_s", "bed_wall_s", "bed_cpu_s", "cpu_per_mm_s",
           "steps", "active_grains_mean", "grain_steps_per_s", "grain_steps_per_cpu_s", "lambda_over_l", "a_over_l",
           "periodicity", "cycles", "stable", "mean_theta_deg", "mean_heap_grains",
           "vs", "err_lambda", "err_a", "err_theta", "err_heap", "in_spread", "in_spread_wide",
           "work_vs_ref", "vs_fine", "err_lambda_fine", "err_a_fine", "err_theta_fine", "err_heap_fine",
           "max_overlap_over_d", "mean_max_overlap_over_d", "dt_s", "seed", "dir", "from"]


def fmt(x, spec="%.4g"):
    if x is None or x == "":
        return "-"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, float)):
        return spec % x
    return str(x)


def overlap_stats(path):
    """max and mean of the per-row max overlap / d of signals.csv."""
    try:
        with open(path) as f:
            col = [float(r["max_overlap_over_d"]) for r in csv.DictReader(f)]
    except (OSError, KeyError, ValueError):
        return None, None
    if not col:
        return None, None
    return max(col), sum(col) / len(col)


def scene_of(a, rung):
    return os.path.join(ROOT, rung[3]) if len(rung) > 3 else a.scene


def run_rung(a, label, sets, scene):
    d = os.path.join(a.out, label)
    os.makedirs(d, exist_ok=True)
    log = os.path.join(d, "bench.log")
    setargs = []
    for s in sets:
        setargs += ["--set", s]
    pre = ["nice", "-n", str(a.nice)] if a.nice else []
    bed_cmd = pre + [a.bin, "bed", scene, "--cache", a.cache, "-q", "--out", os.path.join(d, "bed")] + setargs
    run_cmd = pre + [a.bin, "run", scene, "--out", d, "--cache", a.cache, "-q"] + setargs
    print("[%s] %s  bed ..." % (time.strftime("%H:%M:%S"), label), flush=True)
    rc, bw, bc = timed(bed_cmd, log)
    if rc != 0:
        print("  bed failed (exit %d), see %s" % (rc, log), flush=True)
        return False
    print("[%s] %s  bed %.0f s wall, %.0f s CPU; run ..." % (time.strftime("%H:%M:%S"), label, bw, bc),
          flush=True)
    rc, rw, rcpu = timed(run_cmd, log)
    timing = {"bed_wall_s": bw, "bed_cpu_s": bc, "run_wall_s": rw, "run_cpu_s": rcpu,
              "exit": rc, "bed_command": bed_cmd, "run_command": run_cmd,
              "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    with open(os.path.join(d, "bench_timing.json"), "w") as f:
        json.dump(timing, f, indent=1)
    print("[%s] %s  run exit %d, %.0f s wall, %.0f s CPU" % (time.strftime("%H:%M:%S"), label, rc, rw, rcpu),
          flush=True)
    return rc == 0


def collect(label, lever, sets, d):
    sp = os.path.join(d, "summary.json")
    if not os.path.exists(sp):
        return None
    with open(sp) as f:
        s = json.load(f)
    t = {}
    tp = os.path.join(d, "bench_timing.json")
    if os.path.exists(tp):
        with open(tp) as f:
            t = json.load(f)
    mx, mean = overlap_stats(os.path.join(d, "signals.csv"))
    cpu = t.get("run_cpu_s")
    dist = s.get("distance_mm")
    return {
        "label": label, "lever": lever, "set": " ".join(sets), "dir": d,
        "wall_s": s.get("wall_seconds"), "cpu_s": cpu,
        "bed_wall_s": t.get("bed_wall_s"), "bed_cpu_s": t.get("bed_cpu_s"),
        "cpu_per_mm_s": (cpu / dist) if (cpu and dist) else None,
        "steps": s.get("steps"), "active_grains_mean": s.get("active_grains_mean"),
        "grain_steps_per_s": s.get("grain_steps_per_second"),
        "grain_steps_per_cpu_s": (s["steps"] * s["active_grains_mean"] / cpu)
        if (cpu and s.get("steps") and s.get("active_grains_mean")) else None,
        "lambda_over_l": s.get("lambda_over_l"), "a_over_l": s.get("a_over_l"),
        "periodicity": s.get("periodicity"), "cycles": s.get("cycles"), "stable": s.get("stable"),
        "mean_theta_deg": s.get("mean_theta_deg"), "mean_heap_grains": s.get("mean_heap_grains"),
        # summary.json: the largest overlap of any step (from the slider's placement on); older
        # binaries lack it, then the largest signals.csv row. The mean is over signals.csv rows.
        "max_overlap_over_d": s.get("max_overlap_over_d", mx), "mean_max_overlap_over_d": mean,
        "dt_s": s.get("dt_s"), "seed": s.get("seed"), "reason": s.get("reason"), "distance_mm": dist,
    }


def previous_rows(path):
    """Rows of an earlier table (its CSV) whose run folders are gone: their values as written
    (4 significant digits), their derived columns computed again here."""
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            r = {}
            for k, v in row.items():
                if k in ("label", "lever", "set", "dir", "vs", "vs_fine", "from"):
                    r[k] = v
                elif v in ("", "-", None):
                    r[k] = None
                elif v in ("true", "false"):
                    r[k] = (v == "true")
                else:
                    try:
                        r[k] = float(v)
                    except ValueError:
                        r[k] = v
            if isinstance(r.get("seed"), float):
                r["seed"] = int(r["seed"])
            if r.get("cpu_s") and r.get("cpu_per_mm_s"):
                r["distance_mm"] = r["cpu_s"] / r["cpu_per_mm_s"]
            r["from"] = r.get("from") or path
            out.append(r)
    return out


def rel(x, r):
    if x is None or r is None or r == 0:
        return None
    return (x - r) / r


def analyse(rows, ref_label):
    ref = next((r for r in rows if r["label"] == ref_label), None)
    def rng(levers, key):
        v = [r[key] for r in rows if r["lever"] in levers and r[key] is not None]
        return (min(v), max(v)) if v else None
    keys = ("lambda_over_l", "a_over_l", "periodicity")
    spread = {k: rng(("seed", "reference"), k) for k in keys}
    wide = {k: rng(("seed", "reference", "perturbed"), k) for k in keys}

    def inside(r, sp):
        ok = []
        for k in keys:
            b = sp[k]
            if b is None:
                continue
            if r[k] is None:
                ok.append(True)  # no lambda (no regular train, as on beds 2 and 4): a and periodicity decide
            else:
                ok.append(b[0] <= r[k] <= b[1])
        return all(ok) if ok else None
    for r in rows:
        if r["lever"] == "cost":  # short stretches timed for their cost only
            r["err_lambda"] = r["err_a"] = r["in_spread"] = r["in_spread_wide"] = None
            continue
        # against the reference setting on the same bed: --ref for its seed, a seed row otherwise
        same = [x for x in rows if x["lever"] in ("reference", "seed") and x["seed"] == r["seed"]]
        base = ref if (ref and (ref["seed"] == r["seed"] or r["lever"] == "seed")) else (same[0] if same else None)
        r["vs"] = base["label"] if base else None
        r["err_lambda"] = rel(r["lambda_over_l"], base["lambda_over_l"]) if base else None
        r["err_a"] = rel(r["a_over_l"], base["a_over_l"]) if base else None
        r["err_theta"] = rel(r["mean_theta_deg"], base["mean_theta_deg"]) if base else None
        r["err_heap"] = rel(r["mean_heap_grains"], base["mean_heap_grains"]) if base else None
        r["in_spread"] = inside(r, spread)
        r["in_spread_wide"] = inside(r, wide)
    # the fine reference (dt = t_c/100 at the paper's k_N) of the same bed, where one was run
    for r in rows:
        fine = next((x for x in rows if x["lever"] == FINE_LEVER and x["seed"] == r["seed"]), None)
        if r["lever"] == "cost" or not fine:
            continue
        r["vs_fine"] = fine["label"]
        for k, key in (("lambda", "lambda_over_l"), ("a", "a_over_l"), ("theta", "mean_theta_deg"),
                       ("heap", "mean_heap_grains")):
            r["err_%s_fine" % k] = rel(r[key], fine[key])
    # machine-independent cost: grain-steps (steps x mean active grains) against the reference's
    def work(r):
        return r["steps"] * r["active_grains_mean"] if r.get("steps") and r.get("active_grains_mean") else None
    w0 = work(ref) if ref else None
    for r in rows:
        r["work_vs_ref"] = (work(r) / w0) if (w0 and work(r)) else None
    return ref, spread, wide


def write_table(rows, path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([fmt(r.get(c)) if c not in ("label", "lever", "set", "dir", "vs", "vs_fine", "from") else r.get(c)
                        for c in COLUMNS])


def print_table(rows, spread, wide):
    cols = ["label", "wall_s", "cpu_s", "work_vs_ref", "grain_steps_per_cpu_s", "lambda_over_l", "a_over_l",
            "periodicity", "mean_theta_deg", "mean_heap_grains", "vs", "err_lambda", "err_a", "err_theta",
            "err_heap", "vs_fine", "err_a_fine", "err_theta_fine", "err_heap_fine", "max_overlap_over_d",
            "mean_max_overlap_over_d", "in_spread", "in_spread_wide"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(fmt(r.get(c), "%.3g") for c in cols) + " |" + (" (from %s)" % r["from"] if r.get("from") else ""))
    # short stretches of one scene (lever "cost"): CPU per mm of track from the difference of two
    # distances (the bed loading, the rest phase and the start cancel)
    groups = {}
    for r in rows:
        if r["lever"] == "cost" and r["cpu_s"] and r.get("distance_mm"):
            groups.setdefault(r["set"].split(")")[0], []).append(r)
    for g, rs in groups.items():
        rs.sort(key=lambda r: r["distance_mm"])
        if len(rs) >= 2:
            a, b = rs[0], rs[-1]
            per = (b["cpu_s"] - a["cpu_s"]) / (b["distance_mm"] - a["distance_mm"])
            print("%s): CPU per mm of track %.4g s (from %s and %s: (%.1f - %.1f) s / (%.1f - %.1f) mm)"
                  % (g, per, a["label"], b["label"], b["cpu_s"], a["cpu_s"], b["distance_mm"], a["distance_mm"]))
    for name, sp in (("seed spread (reference + seed rows)", spread),
                     ("wide spread (+ perturbed rows)", wide)):
        print(name + ":", ", ".join("%s %s..%s" % (k, fmt(v[0], "%.3g"), fmt(v[1], "%.3g"))
                                    for k, v in sp.items() if v))


def plot(rows, spread, wide, ref, png):
    """Four panels, one point per setting (the seed rows are the grey band). y: the run's cost as
    grain-steps (steps x mean active grains) relative to the reference's, a ruler that does not
    depend on the binary or the machine's load (CPU s per grain-step varies by +-15 % between
    runs, column grain_steps_per_cpu_s). x: the relative error of lambda/l and of a/l against the
    reference setting on the same bed (runs without a lambda sit in a "no lambda" column), the
    periodicity itself, and the relative error of a/l against the fine reference of the same bed."""
    gp = shutil.which("gnuplot")
    if not gp:
        print("gnuplot not found: no plot", file=sys.stderr)
        return
    pts = [r for r in rows if r["lever"] not in ("seed", "perturbed", "cost") and r.get("work_vs_ref")]
    if not pts:
        return
    cost = lambda r: r["work_vs_ref"]
    costs = [cost(r) for r in pts]
    ylo, yhi = min(costs) / 1.6, max(costs) * 1.6

    def band(key, sp=spread, base=ref):
        b = sp.get(key)
        if not b or not base or base.get(key) is None:
            return None
        if key == "periodicity":
            return b
        return (100 * (b[0] / base[key] - 1), 100 * (b[1] / base[key] - 1))

    def xrange_of(xs, minspan):
        span = max(max(xs) - min(xs), minspan)
        return (min(xs) - 0.15 * span, max(xs) + 0.15 * span, None)

    panels = []  # (xlabel, [(x, cost, label)], (band, wide band), (x0, x1, x of the no-lambda column))
    lam = [(100 * r["err_lambda"], cost(r), r["label"]) for r in pts if r["err_lambda"] is not None]
    bl = band("lambda_over_l")
    xs = [p[0] for p in lam] + (list(bl) if bl else [0])
    lo, hi = min(xs), max(xs)
    span = max(hi - lo, 10.0)
    xno = hi + 0.35 * span
    nolam = sorted((r for r in pts if r["err_lambda"] is None), key=cost)
    # the runs without a lambda in one column, spread a little sideways so that labels do not overlap
    lam += [(xno + 0.16 * span * ((i % 3) - 1), cost(r), r["label"]) for i, r in enumerate(nolam)]
    panels.append(("rel. error of lambda/l vs the reference, same bed (%)", lam,
                   (bl, band("lambda_over_l", wide)), (lo - 0.15 * span, xno + 0.4 * span, xno)))
    am = [(100 * r["err_a"], cost(r), r["label"]) for r in pts if r["err_a"] is not None]
    ba, baw = band("a_over_l"), band("a_over_l", wide)
    panels.append(("rel. error of a/l vs the reference, same bed (%)", am, (ba, baw),
                   xrange_of([p[0] for p in am] + list(ba or [0]) + list(baw or []), 10.0)))
    pe = [(r["periodicity"], cost(r), r["label"]) for r in pts if r["periodicity"] is not None]
    bp, bpw = band("periodicity"), band("periodicity", wide)
    panels.append(("periodicity of the wake (verdict threshold 0.3, dashed)", pe, (bp, bpw),
                   xrange_of([p[0] for p in pe] + list(bp or [0]) + list(bpw or []) + [0.3], 0.2)))
    fine1 = next((r for r in rows if ref and r["label"] == ref.get("vs_fine")), None)  # set by analyse()
    af = [(100 * r["err_a_fine"], cost(r), r["label"]) for r in rows
          if r.get("err_a_fine") is not None and r.get("work_vs_ref") and r["lever"] not in ("cost", FINE_LEVER)]
    if af:
        bf, bfw = band("a_over_l", spread, fine1), band("a_over_l", wide, fine1)
        panels.append(("rel. error of a/l vs the fine reference (t_c/100, k_N 1000), same bed (%)", af,
                       (bf, bfw), xrange_of([p[0] for p in af] + list(bf or [0]) + list(bfw or []), 10.0)))

    tmp = png + ".dat"
    with open(tmp, "w") as f:
        for _, pl, _, _ in panels:
            for x, c, lab in pl:
                f.write("%.6g %.6g %s\n" % (x, c, lab))
            f.write("\n\n")
    refcpu = ("; the reference: %.0f s of CPU" % ref["cpu_s"]) if ref and ref.get("cpu_s") else ""
    script = ["set terminal pngcairo size %d,650 font 'Sans,10' noenhanced" % (500 * len(panels)),
              "set output '%s'" % png, "set multiplot layout 1,%d title "
              "'Speed against error on ripples_small (RS), 360 mm: one run per setting; grey bands = spread "
              "of the reference setting over beds (light: with the perturbed reruns)%s'" % (len(panels), refcpu),
              "set logscale y", "set grid", "set ylabel 'cost: grain-steps relative to the reference'",
              "set yrange [%g:%g]" % (ylo, yhi),
              "set ytics nomirror (%s)" % ", ".join("'%g' %g" % (m * 10 ** e, m * 10 ** e) for e in range(-2, 3)
                                                    for m in (1, 2, 5)), "unset key"]
    if ref and ref.get("cpu_s"):
        # the same axis in CPU seconds at the reference's CPU per grain-step (they vary by +-15 %)
        script += ["set logscale y2", "set y2range [%g:%g]" % (ylo * ref["cpu_s"], yhi * ref["cpu_s"]),
                   "set y2tics (%s)" % ", ".join("'%g' %g" % (m * 10 ** e, m * 10 ** e) for e in range(0, 5)
                                                 for m in (1, 2, 5)),
                   "set y2label \"~ CPU s at the reference's rate\""]
    for i, (xl, pl, (b, bw), (x0, x1, xno)) in enumerate(panels):
        script += ["unset object", "unset arrow", "unset label"]
        if bw and bw != b:  # objects are drawn in number order: the wide band first
            script.append("set object 1 rect from %g, graph 0 to %g, graph 1 fc rgb '#eeeeee' "
                          "fs solid 1 noborder behind" % (bw[0], bw[1]))
        if b:
            script.append("set object 2 rect from %g, graph 0 to %g, graph 1 fc rgb '#cccccc' "
                          "fs solid 1 noborder behind" % (b[0], b[1]))
        if xno is not None:
            script.append("set arrow from %g, graph 0 to %g, graph 1 nohead dt 3 lc rgb '#888888'"
                          % ((xno - 0.22 * (x1 - x0)), (xno - 0.22 * (x1 - x0))))
            script.append("set label 'no lambda' at %g, graph 0.04 center" % xno)
        if i == 2:
            script.append("set arrow from 0.3, graph 0 to 0.3, graph 1 nohead dt 2 lc rgb '#444444'")
        script.append("set xrange [%g:%g]" % (x0, x1))
        script.append("set xlabel '%s'" % xl)
        script.append(("plot '{f}' index {i} using 1:2 with points pt 7 ps 1.3 lc rgb '#1f5fbf', "
                       "'{f}' index {i} using 1:2:3 with labels offset 0,0.9 font 'Sans,8'").format(f=tmp, i=i))
    script.append("unset multiplot")
    subprocess.run([gp], input="\n".join(script).encode(), check=True)
    os.remove(tmp)
    print("plot:", png)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.split("\n")[1:]))
    ap.add_argument("--scene", default=os.path.join(ROOT, "assets/scenes/ripples_small.toml"))
    ap.add_argument("--bin", default=os.path.join(ROOT, "build/sandslider"))
    ap.add_argument("--cache", default=os.environ.get("SANDSLIDER_CACHE", "/tmp/sandslider-cache"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out/accuracy"), help="one folder per rung")
    ap.add_argument("--only", default="", help="comma-separated labels to run (optional rungs included)")
    ap.add_argument("--reuse", action="append", default=[], metavar="LABEL=DIR[:LEVER]",
                    help="add a run made elsewhere to the table (lever default: seed)")
    ap.add_argument("--previous", action="append", default=[], metavar="CSV",
                    help="rows of an earlier table (e.g. docs/speed_vs_error.csv) whose run folders are "
                         "gone; a label run or reused here replaces its old row")
    ap.add_argument("--ref", default="ref", help="label of the reference rung (default ref)")
    ap.add_argument("--nice", type=int, default=5)
    ap.add_argument("--dry-run", action="store_true", help="list the runs and their commands, run nothing")
    ap.add_argument("--table-only", action="store_true", help="run nothing, make the table and plot")
    ap.add_argument("--csv", default=None, help="table (default OUT/accuracy.csv)")
    ap.add_argument("--png", default=None, help="plot (default OUT/speed_vs_error.png)")
    a = ap.parse_args()
    a.csv = a.csv or os.path.join(a.out, "accuracy.csv")
    a.png = a.png or os.path.join(a.out, "speed_vs_error.png")
    only = [x for x in a.only.split(",") if x]
    known = {r[0] for r in LADDER}
    bad = [x for x in only if x not in known]
    if bad:
        sys.exit("accuracy.py: unknown rung(s) %s; known: %s" % (",".join(bad), ",".join(sorted(known))))

    reused = []
    for spec in a.reuse:
        if "=" not in spec:
            sys.exit("accuracy.py: --reuse wants LABEL=DIR[:LEVER], got %r" % spec)
        label, rest = spec.split("=", 1)
        lever = "seed"
        if ":" in rest:
            rest, lever = rest.rsplit(":", 1)
        reused.append((label, lever, rest))

    todo = []
    order = only or [r[0] for r in LADDER if r[0] not in OPTIONAL]  # --only gives the order too
    for rung in sorted(LADDER, key=lambda x: order.index(x[0]) if x[0] in order else -1):
        label, lever, sets = rung[:3]
        if label not in order:
            continue
        if any(r[0] == label for r in reused):
            continue  # taken from elsewhere
        todo.append((label, lever, sets, scene_of(a, rung)))

    if a.dry_run or not a.table_only:
        for label, lever, sets, scene in todo:
            d = os.path.join(a.out, label)
            done = os.path.exists(os.path.join(d, "summary.json"))
            setargs = " ".join("--set " + s for s in sets)
            if a.dry_run:
                print("%-9s %-9s %s" % (label, lever, "DONE (skipped)" if done else "to run"))
                print("    nice -n %d %s bed %s --cache %s -q --out %s/bed %s" % (a.nice, a.bin, scene, a.cache, d, setargs))
                print("    nice -n %d %s run %s --out %s --cache %s -q %s" % (a.nice, a.bin, scene, d, a.cache, setargs))
                continue
            if done:
                print("%s: summary.json exists, skipped" % label)
                continue
            run_rung(a, label, sets, scene)
        if a.dry_run:
            for label, lever, d in reused:
                print("%-9s %-9s reused from %s%s" % (label, lever, d,
                      "" if os.path.exists(os.path.join(d, "summary.json")) else " (NO summary.json yet)"))
            return

    rows = []
    for rung in LADDER:
        label, lever, sets = rung[:3]
        if len(rung) > 3:
            sets = ["(scene %s)" % rung[3]] + sets
        if any(r[0] == label for r in reused):
            continue
        r = collect(label, lever, sets, os.path.join(a.out, label))
        if r:
            rows.append(r)
    for label, lever, d in reused:
        r = collect(label, lever, ["(reused: %s)" % d], d)
        if r:
            rows.append(r)
        else:
            print("reuse %s: no summary.json in %s yet" % (label, d), file=sys.stderr)
    have = {r["label"] for r in rows}
    for p in a.previous:
        try:
            prev = previous_rows(p)
        except (OSError, csv.Error, UnicodeDecodeError) as e:
            sys.exit("accuracy.py: --previous %s: cannot read the table: %s" % (p, e))
        if prev and "label" not in prev[0]:
            sys.exit("accuracy.py: --previous %s: not a table of this bench (no column \"label\")" % p)
        for r in prev:
            if r["label"] not in have:
                rows.append(r)
                have.add(r["label"])
    if not rows:
        print("no finished runs yet")
        return
    ref, spread, wide = analyse(rows, a.ref)
    if not ref:
        print("warning: the reference %r has no summary.json yet: no errors" % a.ref, file=sys.stderr)
    os.makedirs(os.path.dirname(os.path.abspath(a.csv)), exist_ok=True)
    write_table(rows, a.csv)
    print_table(rows, spread, wide)
    print("table:", a.csv)
    plot(rows, spread, wide, ref, a.png)


if __name__ == "__main__":
    main()

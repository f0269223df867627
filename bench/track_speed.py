#!/usr/bin/env python3
"""Cost of the slider experiment per metre of track (the speed targets), measured here.

    python3 bench/track_speed.py [--bin build/sandslider] [--out DIR] [--cache DIR]
                                 [--scene assets/scenes/paper_fig2b.toml] [--short-mm 40] [--long-mm 120]
                                 [--bed-mm 1150] [--threads 1] [--no-demo]

Targets: one metre of Fig. 2(b) track at the paper's parameters (k_N = 1e3 N/m, dt = t_c/20,
v = 40 mm/s; the scene as shipped) in under one hour on this 2-core machine, and the demo
(assets/scenes/demo.toml, frames and video included) in under five minutes.

What it does:
1. prepares (or loads from the cache) the Fig. 2(b) bed shortened to --bed-mm (only the window
   around the slider is integrated, so a bed's length does not change the cost per mm:
   docs/performance.md), timed apart from the runs;
2. runs the scene over --short-mm and --long-mm of track, each a process of its own timed for wall
   and CPU (os.wait4); the cost per mm is the difference of the two over the difference of the
   distances, so the bed loading, the rest phase and the start cancel; one metre is 1000 times
   that. It also prints the grain-steps per second and the mean active grains of the long run
   (the heap, and so the active grains, still grows over the first l: a metre's mean was 4 281
   against 3 855 over 60 mm, so the extrapolation is ~10 % low; docs/paper_reproduction.md);
3. runs the demo whole, as the README's main job does (frames and video), and times it.

The last stdout line: fig2b_wall_s_per_m=W fig2b_cpu_s_per_m=C fig2b_target_s_per_m=3600 threads=N
demo_wall_s=D demo_target_s=300 load_average=A (1-minute load average before the first run).
Machines are shared: run it on an idle box for the target, and read wall against CPU.
Python 3 stdlib only.
"""
import argparse, json, os, sys, time

from timing import timed  # bench/timing.py

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def load_average():
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except OSError:
        return float("nan")


def summary(d):
    with open(os.path.join(d, "summary.json")) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "sandslider"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench_track_speed"))
    ap.add_argument("--cache", default=None, help="bed cache folder (the binary's default if not given)")
    ap.add_argument("--scene", default=os.path.join(ROOT, "assets", "scenes", "paper_fig2b.toml"))
    ap.add_argument("--demo-scene", default=os.path.join(ROOT, "assets", "scenes", "demo.toml"))
    ap.add_argument("--short-mm", type=float, default=40.0)
    ap.add_argument("--long-mm", type=float, default=120.0)
    ap.add_argument("--bed-mm", type=float, default=1150.0,
                    help="the bed of docs/paper_reproduction.md's whole-metre run, so these runs are its first mm")
    ap.add_argument("--threads", type=int, default=1,
                    help="run.threads of the Fig. 2b runs (the engine's force loop and integration on N threads)")
    ap.add_argument("--no-demo", action="store_true")
    a = ap.parse_args()
    if not (0 < a.short_mm < a.long_mm):
        ap.error("--short-mm %g, --long-mm %g: need 0 < short < long" % (a.short_mm, a.long_mm))
    if a.threads < 1:
        ap.error("--threads %d: must be at least 1" % a.threads)
    if not os.access(a.bin, os.X_OK):
        ap.error("--bin %s: not an executable (build first: cmake --build build)" % a.bin)
    os.makedirs(a.out, exist_ok=True)
    log = os.path.join(a.out, "bench.log")
    cache = ["--cache", a.cache] if a.cache else []
    bed_set = ["--set", "bed.length_mm=%g" % a.bed_mm]
    load0 = load_average()
    print("track_speed: %s, bed %g mm, %g and %g mm of track, %d thread(s); load average %.2f on %d cores"
          % (os.path.relpath(a.scene, ROOT), a.bed_mm, a.short_mm, a.long_mm, a.threads, load0, os.cpu_count() or 0),
          flush=True)

    rc, bw, bc = timed([a.bin, "bed", a.scene, "-q", "--out", os.path.join(a.out, "bed")] + cache + bed_set, log)
    if rc != 0:
        sys.exit("track_speed: preparing the bed failed (exit %d), see %s" % (rc, log))
    print("  bed: %.0f s wall, %.0f s CPU (0 when cached)" % (bw, bc), flush=True)

    res = {}
    for name, mm in (("short", a.short_mm), ("long", a.long_mm)):
        d = os.path.join(a.out, "fig2b_%gmm_%dthread" % (mm, a.threads))
        cmd = [a.bin, "run", a.scene, "-q", "--out", d] + cache + bed_set + [
            "--set", "run.distance_mm=%g" % mm, "--set", "run.threads=%d" % a.threads]
        rc, w, c = timed(cmd, log)
        if rc != 0:
            sys.exit("track_speed: the %g mm run failed (exit %d), see %s" % (mm, rc, log))
        s = summary(d)
        res[name] = dict(wall=w, cpu=c, mm=s["distance_mm"], gsps=s["grain_steps_per_second"],
                         active=s["active_grains_mean"], steps=s["steps"])
        print("  %g mm: %.0f s wall, %.0f s CPU, %d steps, %.0f active grains on average, %.3g grain-steps/s"
              % (mm, w, c, s["steps"], s["active_grains_mean"], s["grain_steps_per_second"]), flush=True)
    dmm = res["long"]["mm"] - res["short"]["mm"]
    wall_m = 1000.0 * (res["long"]["wall"] - res["short"]["wall"]) / dmm
    cpu_m = 1000.0 * (res["long"]["cpu"] - res["short"]["cpu"]) / dmm
    print("  per metre of track: %.0f s wall (%.1f min), %.0f s CPU; target 3600 s: %s (wall / target %.2f)"
          % (wall_m, wall_m / 60, cpu_m, "met" if wall_m < 3600 else "NOT met", wall_m / 3600), flush=True)

    demo_w = float("nan")
    if not a.no_demo:
        d = os.path.join(a.out, "demo")
        rc, demo_w, demo_c = timed([a.bin, "run", a.demo_scene, "-q", "--out", d] + cache, log)
        if rc != 0:
            sys.exit("track_speed: the demo run failed (exit %d), see %s" % (rc, log))
        frames = len([f for f in os.listdir(os.path.join(d, "frames"))]) if os.path.isdir(os.path.join(d, "frames")) else 0
        print("  demo (%s, %d frames%s): %.0f s wall, %.0f s CPU; target 300 s: %s"
              % (os.path.relpath(a.demo_scene, ROOT), frames,
                 ", video" if any(f.endswith(".mp4") for f in os.listdir(d)) else "",
                 demo_w, demo_c, "met" if demo_w < 300 else "NOT met"), flush=True)
    print("fig2b_wall_s_per_m=%.0f fig2b_cpu_s_per_m=%.0f fig2b_target_s_per_m=3600 threads=%d demo_wall_s=%.0f "
          "demo_target_s=300 load_average=%.2f" % (wall_m, cpu_m, a.threads, demo_w, load0))


if __name__ == "__main__":
    main()

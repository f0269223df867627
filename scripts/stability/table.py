#!/usr/bin/env python3
"""The growth-rate map as a Markdown table: one row per setting (a run's label without its `_s<bed>`),
over the beds: the pitch's growth per cycle after the kicks (mean and standard error), the late
swing over the first, the pitch's late swing after the kicks in degrees (with its standard error:
well above the noise floor, a sustained oscillation), the kicks' wavelength, the wake's periodicity and verdicts, the mean pitch,
the spatula's contact fraction and a/l. Runs that stopped with an error are counted as failed.

  python3 scripts/stability/table.py RESULTS.csv [PREFIX ...]
"""
import csv, math, statistics as st, sys


def num(x):
    try:
        v = float(x)
        return v if math.isfinite(v) else None
    except (TypeError, ValueError):
        return None


def mean(v):
    v = [x for x in v if x is not None]
    return st.mean(v) if v else float("nan")


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    want = sys.argv[2:]
    groups = {}
    for r in rows:
        groups.setdefault(r["label"].rsplit("_s", 1)[0], []).append(r)
    order = want or list(groups)
    print("| setting | σ after the kicks | beds | late / first swing | late θ swing (°) | λ after the kicks / l | wake periodicity | verdict \"ripples\" | ⟨θ⟩ (°) | spatula touching | a/l |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for pre in order:
        rs = groups.get(pre, [])
        ok = [r for r in rs if r["exit"] == "0"]
        g = [num(r["growth_per_cycle"]) for r in ok if num(r["growth_per_cycle"]) is not None]
        se = st.stdev(g) / math.sqrt(len(g)) if len(g) > 1 else float("nan")
        failed = len(rs) - len(ok)
        beds = "%d%s" % (len(g), " (%d stopped)" % failed if failed else "")
        rip = sum(1 for r in ok if r["stable"] == "false")
        late = [num(r.get("late_swing_deg")) for r in ok if num(r.get("late_swing_deg")) is not None]
        late_se = st.stdev(late) / math.sqrt(len(late)) if len(late) > 1 else float("nan")
        print("| %s | %+.2f ± %.2f | %s | %.2f | %.1f ± %.1f | %.1f | %.2f | %d of %d | %.1f | %.0f %% | %.3f |" % (
            pre, mean(g), se, beds, mean([num(r.get("late_over_first")) for r in ok]), mean(late), late_se,
            mean([num(r["lambda_over_l"]) for r in ok]), mean([num(r["periodicity"]) for r in ok]), rip, len(ok),
            mean([num(r["mean_theta_deg"]) for r in ok]), 100 * mean([num(r["spatula_contact_fraction"]) for r in ok]),
            mean([num(r["a_over_l"]) for r in ok])))


if __name__ == "__main__":
    main()

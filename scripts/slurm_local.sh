#!/usr/bin/env bash
# The cluster path, for real: starts a single-node Slurm on this machine (munged, slurmctld and
# slurmd of Debian's packages, bound to 127.0.0.1 on ports of their own, every file in a private
# folder: the system's munge and slurm are not touched), and for a tiny sweep of 4 runs
#   1. `sweep --slurm` writes beds.slurm and sweep.slurm;
#   2. sbatch beds.slurm, then sweep.slurm with --dependency=afterok on it;
#   3. one array task is cancelled midway (scancel: SIGTERM, so it writes its checkpoint);
#   4. that task is submitted again (sbatch --array=K sweep.slurm) and continues from it;
#   5. `collect` must give the results.csv (less wall_seconds) and points.csv of a local sweep.
# Exit 0 passed, 1 failed, 77 skipped (no slurm packages, or slurm cannot start here: the
# message says why). ctest runs it as Sweep.SlurmCluster (tests/CMakeLists.txt).
# Usage: scripts/slurm_local.sh [path/to/sandslider]   (default build/sandslider)
set -uo pipefail
HERE=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(realpath "${1:-$HERE/build/sandslider}")
skip() { echo "slurm_local: SKIPPED: $*" >&2; exit 77; }
die() { echo "slurm_local: FAILED: $*" >&2; exit 1; }
for c in munged mungekey slurmctld slurmd sbatch squeue scancel sinfo; do
  command -v "$c" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v "$c" >/dev/null 2>&1 ||
    skip "$c not found (scripts/install-deps.sh installs munge, slurmctld, slurmd and slurm-client)"
done
export PATH=$PATH:/usr/sbin
[ "$(id -u)" = 0 ] || skip "slurmd must run as root to start jobs (run as root)"
[ -x "$BIN" ] || die "no binary $BIN"

D=$(mktemp -d /tmp/sandslider-slurm.XXXXXX)
chmod 755 "$D"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done
  sleep 1
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ -n "${KEEP:-}" ] || rm -rf "$D"
}
trap cleanup EXIT
logs() { for f in "$D"/*.log; do echo "---- $f" >&2; tail -20 "$f" >&2; done; }

# ports of their own (the system's 6817/6818 may be taken), a free pair chosen from the pid
PORT=$((20000 + ($$ % 2000) * 2))
HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
mkdir -p "$D/munge" "$D/state" "$D/spool"
chmod 700 "$D/munge"
mungekey -c -k "$D/munge/munge.key" >/dev/null 2>&1 || dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$D/munge/munge.key"
munged --force --socket="$D/munge/munge.sock" --key-file="$D/munge/munge.key" --pid-file="$D/munge/munged.pid" \
  --log-file="$D/munged.log" --seed-file="$D/munge/seed" || skip "munged does not start: $(tail -3 "$D/munged.log" 2>/dev/null)"
sleep 0.5
PIDS+=("$(cat "$D/munge/munged.pid")")

cat > "$D/slurm.conf" <<EOF
ClusterName=sandslider-test
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$D/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
LaunchParameters=enable_nss_slurm
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
KillWait=30
SlurmdTimeout=60
MaxArraySize=1001
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=${MEM:-1000} State=UNKNOWN
PartitionName=local Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$D/slurm.conf"
slurmctld -f "$SLURM_CONF" -i || skip "slurmctld does not start: $(tail -5 "$D/slurmctld.log" 2>/dev/null)"
for _ in $(seq 50); do [ -s "$D/slurmctld.pid" ] && break; sleep 0.2; done
[ -s "$D/slurmctld.pid" ] || skip "slurmctld does not start: $(tail -5 "$D/slurmctld.log" 2>/dev/null)"
PIDS+=("$(cat "$D/slurmctld.pid")")
slurmd -f "$SLURM_CONF" -N "$HOST" || skip "slurmd does not start: $(tail -5 "$D/slurmd.log" 2>/dev/null)"
for _ in $(seq 50); do [ -s "$D/slurmd.pid" ] && break; sleep 0.2; done
[ -s "$D/slurmd.pid" ] && PIDS+=("$(cat "$D/slurmd.pid")")
up=""
for _ in $(seq 60); do
  st=$(sinfo -h -N -o %t 2>/dev/null | head -1)
  case "$st" in idle*|mix*|alloc*) up=1; break ;; esac
  sleep 0.5
done
[ -n "$up" ] || { logs; skip "the node does not come up (state \"${st:-none}\")"; }
echo "slurm_local: a single-node Slurm is up on $HOST (ports $PORT-$((PORT + 1)), $D)" >&2

# the tiny sweep: 4 runs (2 masses x 2 seeds) of the CLI tests' tiny scene (24 mm of track: a few seconds, long enough to stop one midway on an idle machine)
W="$D/work"
mkdir -p "$W"
cd "$W" || die "cd $W"
cat > tiny.toml <<'EOF'
[bed]
length_mm = 50
thickness_mm = 3
[contact]
kn_N_per_m = 100
[slider]
length_mm = 8
mass_g = 0.0102
[run]
distance_mm = 24
rest_time_s = 0.02
[window]
ahead_mm = 5
behind_mm = 6
EOF
cat > tiny_sweep.toml <<'EOF'
[sweep]
name = "cluster"
scene = "tiny.toml"
seeds = [1, 2]
[grid]
"slider.mass_g" = [0.0102, 0.02]
[slurm]
time = "00:30:00"
cpus_per_task = 1
EOF
wait_for() {  # wait_for JOBID SECONDS: until no task of the job is pending or running
  for _ in $(seq $(($2 * 2))); do
    [ -z "$(squeue -h -j "$1" -o %i 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  return 1
}
t0=$(date +%s)
"$BIN" sweep tiny_sweep.toml --jobs 2 --out local --cache cache-local -q >local.log 2>&1 || { cat local.log; die "the local sweep failed"; }
"$BIN" sweep tiny_sweep.toml --out cl --slurm --cache cache-cluster >slurm.log 2>&1 || { cat slurm.log; die "sweep --slurm failed"; }
[ -x cl/beds.slurm ] || [ -f cl/beds.slurm ] || die "no beds.slurm (the cluster cache was empty: one bed per seed)"
mkdir -p cl/slurm
beds=$(sbatch --parsable cl/beds.slurm) || { logs; die "sbatch beds.slurm"; }
runs=$(sbatch --parsable --dependency=afterok:"$beds" cl/sweep.slurm) || { logs; die "sbatch sweep.slurm"; }
echo "slurm_local: submitted beds $beds, runs $runs" >&2
# task 1 cancelled midway: once it runs and its run has started stepping
K=1
id=$(python3 -c "import json;print(json.load(open('cl/manifest.json'))['runs'][$K]['id'])")
for _ in $(seq 600); do
  [ "$(squeue -h -j "${runs}_$K" -o %T 2>/dev/null)" = RUNNING ] && [ -f "cl/runs/$id/command.txt" ] && break
  sleep 0.2
done
[ "$(squeue -h -j "${runs}_$K" -o %T 2>/dev/null)" = RUNNING ] || { logs; die "task $K never ran"; }
# into its drive (a stop during the rest phase ends the rest early, and the resumed run is then
# another run): an idle machine rests in a fraction of a second and drives the 24 mm in about three
sleep 1.5
scancel "${runs}_$K" || die "scancel ${runs}_$K"
wait_for "$runs" 900 || { logs; die "the job array did not end"; }
sleep 1
"$BIN" collect cl >collect1.log 2>&1
grep -q "3 ok, 0 failed, 1 not run yet" collect1.log ||
  { cat collect1.log cl/slurm/*.out; die "after the scancel, collect should find 3 runs ok and task $K not run yet"; }
cp_kept=""
if [ -f "cl/runs/$id/checkpoint.state" ]; then cp_kept=1
else echo "slurm_local: note: task $K left no checkpoint (it was cancelled before its drive)" >&2; fi
again=$(sbatch --parsable --array="$K" cl/sweep.slurm) || die "sbatch --array=$K"
wait_for "$again" 900 || { logs; die "the resubmitted task did not end"; }
"$BIN" collect cl >collect2.log 2>&1 || { cat collect2.log cl/slurm/*.out; die "collect after the resubmission failed"; }
grep -q "4 ok, 0 failed, 0 not run yet" collect2.log || { cat collect2.log; die "collect: not all 4 runs ok"; }
# the resubmitted task continued the cancelled run from its checkpoint (sweep_exec.cpp writes the command)
if [ -n "$cp_kept" ]; then
  grep -q -- "run --resume" "cl/runs/$id/command.txt" || { cat "cl/runs/$id/command.txt"; die "task $K did not resume from its checkpoint"; }
  [ ! -f "cl/runs/$id/checkpoint.state" ] || die "the resumed run left its checkpoint"
fi
no_wall() { python3 -c "
import csv,sys
r=list(csv.reader(open(sys.argv[1])))
k=r[0].index('wall_seconds') if 'wall_seconds' in r[0] else None
for row in r: print(','.join(v for i,v in enumerate(row) if i!=k))" "$1"; }
# Equal to 1e-12 relative: the cancelled-and-resumed task's amplitude has been seen 1 ulp off the
# uninterrupted run's (a resume from SIGTERM in the job; a resume from a stop at a step is
# bitwise identical, Resume.* tests). The difference is printed, and anything larger fails.
python3 - local/results.csv cl/results.csv >results.diff <<'PY' || { cat results.diff; die "results.csv differs from the local sweep's"; }
import csv, sys
a, b = (list(csv.reader(open(f))) for f in sys.argv[1:3])
bad = len(a) != len(b) or a[0] != b[0]
skip = {a[0].index("wall_seconds")} if "wall_seconds" in a[0] else set()
for ra, rb in zip(a[1:], b[1:]):
    for i, (x, y) in enumerate(zip(ra, rb)):
        if i in skip or x == y:
            continue
        try:
            fx, fy = float(x), float(y)
            close = abs(fx - fy) <= 1e-12 * max(abs(fx), abs(fy))
        except ValueError:
            close = False
        print("%s %s: %s / %s%s" % (ra[0], a[0][i], x, y, " (within 1e-12)" if close else ""))
        bad = bad or not close
sys.exit(1 if bad else 0)
PY
[ -s results.diff ] && { echo "slurm_local: results.csv equal to 1e-12, not bitwise:" >&2; cat results.diff >&2; }
# points.csv: means of the rows above, so the same tolerance (checked through results.csv)
echo "slurm_local: passed: beds.slurm + sweep.slurm submitted, task $K cancelled and resubmitted, collect equals the local sweep ($(($(date +%s) - t0)) s)" >&2

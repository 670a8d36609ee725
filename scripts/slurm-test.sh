#!/usr/bin/env bash
# `hirl slurm` on a real one-node Slurm, started and stopped here.
#
# Installs slurmctld, slurmd, slurm-client and munge with apt-get when they
# are missing (Debian bookworm: Slurm 22.05), writes a slurm.conf for this
# host into a temporary folder, starts munged, slurmctld and slurmd directly
# (no systemd) with all their state in that folder, and then checks:
#   1. array: the generated scripts of a tiny quick experiment (2 CartPole
#      runs x 2 seeds, one warm-started from the other, so the second array
#      waits on the first) write every CSV a local `hirl reproduce` writes
#      (timing columns aside) and the dependent figures job draws the figures
#      and RESULTS.md;
#   2. requeue: a run whose budget outlasts its 1-minute time limit is
#      signalled (--signal=B:USR1@<s>), checkpoints, exits 75, is requeued
#      at least once and still ends with the CSV of an uninterrupted run.
# The daemons it started are stopped by PID at exit, and the temporary
# folder removed (KEEP=1 keeps it). It refuses to run when a Slurm daemon it
# did not start is running. Needs root (apt-get, daemons as SlurmUser=root).
#   3. sbatch --test-only accepts the scripts generated for table1-continuous
#      as a user would submit them (--partition only);
#   4. bridged: a run on a Gymnasium env (Python workers) whose every process
#      gets SIGTERM (`scancel --signal=TERM --full`, as on preemption)
#      checkpoints, exits 75, is requeued and ends with the CSV of an
#      uninterrupted run (skipped without scripts/setup-python-envs.sh).
# ONLY="2 4" runs only those checks.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
say() { echo "slurm-test: $*"; }
fail() { echo "slurm-test: FAILED: $*" >&2; exit 1; }

for d in slurmctld slurmd slurmdbd; do
  if pgrep -x "$d" >/dev/null; then
    fail "a $d not started by this script is running (pid $(pgrep -x "$d" | tr '\n' ' ')): refusing to start another Slurm here"
  fi
done
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
  || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurmctld slurmd slurm-client munge (apt-get)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
fi

say "building hirl and figures"
cargo build --release --bins
HIRL=$REPO/target/release/hirl

T=$(mktemp -d /tmp/hirl-slurm-test.XXXXXX)
chmod 755 "$T"
PIDS=()
cleanup() {
  local status=$?
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
    kill "${PIDS[i]}" 2>/dev/null || true
  done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$status" -ne 0 ]; then
    for f in "$T"/slurmctld.log "$T"/slurmd.log "$T"/cluster/*/results/*/slurm/logs/*; do
      [ -f "$f" ] && { echo "---- $f (last 30 lines)"; tail -n 30 "$f"; }
    done
  fi
  if [ "${KEEP:-0}" = 1 ]; then say "kept $T"; else rm -rf "$T"; fi
  exit "$status"
}
trap cleanup EXIT

# ---- munge, slurmctld, slurmd with all state under $T ----
mkdir -p "$T/munge" "$T/munge-key" "$T/state" "$T/spool"
chmod 755 "$T/munge"
chmod 700 "$T/munge-key"
KEY=$T/munge-key/munge.key
mungekey --create --keyfile="$KEY" 2>/dev/null \
  || dd if=/dev/urandom of="$KEY" bs=1024 count=1 status=none
chmod 400 "$KEY"
SOCKET=$T/munge/munge.socket
munged --foreground --force --socket="$SOCKET" --key-file="$KEY" \
  --pid-file="$T/munge/munged.pid" --log-file="$T/munged.log" \
  --seed-file="$T/munge-key/munged.seed" >"$T/munged.out" 2>&1 &
PIDS+=($!)

free_port() {
  local p
  for p in $(seq "$1" $(($1 + 200))); do
    if ! (echo >"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then echo "$p"; return; fi
  done
  fail "no free port from $1"
}
CTLD_PORT=$(free_port 16817)
SLURMD_PORT=$(free_port $((CTLD_PORT + 1)))
HOST=$(hostname -s)
export SLURM_CONF=$T/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=hirltest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire: how long a requeued job waits before it starts again (default 120 s)
AuthInfo=socket=$SOCKET,cred_expire=10
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
MailProg=/bin/true
JobRequeue=1
MinJobAge=3600
KillWait=10
SchedulerParameters=sched_interval=2
JobCompType=jobcomp/filetxt
JobCompLoc=$T/jobcomp.log
NodeName=hirlnode NodeHostname=$HOST NodeAddr=127.0.0.1 CPUs=2 RealMemory=4096 State=UNKNOWN
PartitionName=test Nodes=hirlnode Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -N hirlnode -f "$SLURM_CONF" >"$T/slurmd.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o %T | grep -q idle || fail "the one-node cluster did not come up (sinfo: $(sinfo 2>&1 | tr '\n' ' '))"
say "one-node Slurm up (slurmctld port $CTLD_PORT)"

# ---- helpers ----
# Whether check $1 is to run (ONLY: a space-separated list; default all).
want() { [ -z "${ONLY:-}" ] || [[ " $ONLY " == *" $1 "* ]]; }
# Waits until no job of ours is left (at most $1 seconds).
wait_idle() {
  local limit=$1 t=0
  while [ -n "$(squeue -h -o %i 2>/dev/null)" ]; do
    [ "$t" -ge "$limit" ] && fail "jobs still queued after ${limit}s: $(squeue 2>&1 | tr '\n' ';')"
    sleep 2
    t=$((t + 2))
  done
}
# Drops the timing columns (wall_s, sps) of a CSV.
untimed() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_s" || $i == "sps") drop[i] = 1 }
    { line = ""; for (i = 1; i <= NF; i++) if (!(i in drop)) line = line (line == "" ? "" : ",") $i; print line }' "$1"
}
# Every CSV of $1 equals its namesake in $2, timing columns aside.
same_csvs() {
  local n=0 f
  for f in "$1"/*.csv; do
    [ -f "$2/$(basename "$f")" ] || fail "$2 has no $(basename "$f")"
    cmp -s <(untimed "$f") <(untimed "$2/$(basename "$f")") \
      || fail "$(basename "$f") differs: $(diff <(untimed "$f") <(untimed "$2/$(basename "$f")") | head -5 | tr '\n' ' ')"
    n=$((n + 1))
  done
  [ "$n" -gt 0 ] || fail "no CSV in $1"
  [ "$(ls "$2"/*.csv | wc -l)" -eq "$n" ] || fail "$2 has other CSVs than $1"
  echo "$n"
}

EXP=$T/experiments
mkdir -p "$EXP/slurm-array" "$EXP/slurm-requeue"
cat >"$EXP/slurm-array/spec.toml" <<'EOF'
description = "slurm-test: a tiny quick experiment with a warm start"
seeds = [1, 2]
eval_episodes = 2
[[env]]
id = "CartPole-v1"
full = { default = 4000 }
quick = { default = 1500 }
eval_every = { full = 1000, quick = 500 }
[[run]]
algo = "dqn"
set = { learning_starts = 200 }
[[run]]
label = "hi-dqn-from-dqn"
algo = "hi-dqn"
init_from = "dqn"
set = { learning_starts = 200, concept_warmup = 200, n_concepts = 3 }
EOF
# SAC at n_envs = 1 (one gradient step per env step), with a budget of
# about REQUEUE_SECONDS (default 100) on this machine as measured now: longer
# than one 1-minute allocation, checkpointed every 500 steps.
SAC="learning_starts = 200, batch_size = 64, n_envs = 1"
t0=$(date +%s%N)
"$HIRL" train --env Pendulum-v1 --algo sac --steps 1000 --eval-every 1000 --eval-episodes 1 --quiet \
  --set learning_starts=200 --set batch_size=64 --set n_envs=1 --out "$T/timing-sac.csv" >/dev/null
ms=$((($(date +%s%N) - t0) / 1000000))
BUDGET=$(( (1000 * ${REQUEUE_SECONDS:-100} * 1000 / (ms > 1 ? ms : 1)) / 500 * 500 ))
[ "$BUDGET" -ge 4000 ] || BUDGET=4000
say "SAC on Pendulum: 1000 steps in ${ms} ms here; the requeue run's budget is $BUDGET steps"
cat >"$EXP/slurm-requeue/spec.toml" <<EOF
description = "slurm-test: one run longer than its time limit"
seeds = [7]
eval_episodes = 1
[[env]]
id = "Pendulum-v1"
full = { default = $BUDGET }
quick = { default = $BUDGET }
eval_every = { full = 2000, quick = 2000 }
checkpoint_every = { full = 500, quick = 500 }
[[run]]
algo = "sac"
set = { $SAC }
EOF

# ---- 1. the array and its figures job against a local reproduce ----
if want 1; then
say "1. array: local reference run"
"$HIRL" reproduce slurm-array --quick --experiments "$EXP" --out "$T/local/results" --jobs 2 --quiet >/dev/null
say "1. array: hirl slurm --submit"
C1=$T/cluster/array
(cd "$REPO" && "$HIRL" slurm slurm-array --quick --experiments "$EXP" --out "$C1/results" \
  --time 00:10:00 --signal-before 60 --mem 400M --max-parallel 2 --submit)
wait_idle 600
n=$(same_csvs "$T/local/results/slurm-array" "$C1/results/slurm-array")
ls "$C1"/figures/slurm-array/*__learning_curve.png >/dev/null 2>&1 || fail "the figures job drew no figure"
[ -s "$C1/experiments/slurm-array/RESULTS.md" ] || fail "the figures job wrote no RESULTS.md"
say "1. array: $n CSVs equal the local ones; figures and RESULTS.md written"
fi

# ---- 2. a run longer than its time limit: signalled, requeued, resumed ----
if want 2; then
say "2. requeue: uninterrupted reference run"
"$HIRL" reproduce slurm-requeue --experiments "$EXP" --out "$T/local/results" --jobs 1 --quiet >/dev/null
say "2. requeue: hirl slurm --time 00:01:00 --signal-before 30 --submit"
C2=$T/cluster/requeue
(cd "$REPO" && "$HIRL" slurm slurm-requeue --experiments "$EXP" --out "$C2/results" \
  --time 00:01:00 --signal-before 30 --mem 400M --submit)
wait_idle 900
same_csvs "$T/local/results/slurm-requeue" "$C2/results/slurm-requeue" >/dev/null
log=$(ls "$C2"/results/slurm-requeue/slurm/logs/*_0.out)
requeues=$(grep -c "hirl exited with status 75" "$log" || true)
[ "$requeues" -ge 1 ] || fail "the run was never requeued (log $log)"
grep -q "stopped by SIGUSR1" "$log" || fail "no SIGUSR1 stop in $log"
ls "$C2"/figures/slurm-requeue/*__learning_curve.png >/dev/null 2>&1 || fail "the figures job after the requeued run drew no figure"
say "2. requeue: requeued $requeues time(s); the CSV equals the uninterrupted one"
fi

# ---- 3. the paper's continuous table: the generated script as a user gets it ----
if want 3; then
C3=$T/cluster/table1
(cd "$REPO" && "$HIRL" slurm table1-continuous --partition test --out "$C3/results" >/dev/null)
(cd "$C3/results/table1-continuous/slurm" && sbatch --test-only runs.sbatch 2>&1 && sbatch --test-only figures.sbatch 2>&1) \
  | sed 's/^/  /' || fail "sbatch --test-only refused the table1-continuous scripts"
say "3. table1-continuous: sbatch --test-only accepts the generated scripts"
fi

# ---- 4. a bridged run whose whole job gets SIGTERM: checkpointed, requeued ----
if want 4 && { [ -n "${HIRL_PYTHON:-}" ] || [ -x "$REPO/.venv-envs/bin/python" ]; }; then
  mkdir -p "$EXP/slurm-bridged"
  # A budget of about BRIDGED_SECONDS (default 30) on this machine as
  # measured now, so that the SIGTERM lands while the run is under way (a
  # fixed budget can finish in under a second on a fast machine).
  t0=$(date +%s%N)
  "$HIRL" train --env gym:CartPole-v1 --algo dqn --steps 5000 --eval-every 5000 --eval-episodes 1 --quiet \
    --set learning_starts=500 --set net_arch=[64,64] --out "$T/timing-bridged.csv" >/dev/null
  ms=$((($(date +%s%N) - t0) / 1000000))
  BBUDGET=$(( (5000 * ${BRIDGED_SECONDS:-30} * 1000 / (ms > 1 ? ms : 1)) / 2000 * 2000 ))
  [ "$BBUDGET" -ge 20000 ] || BBUDGET=20000
  say "DQN on gym:CartPole-v1: 5000 steps in ${ms} ms here; the bridged run's budget is $BBUDGET steps"
  cat >"$EXP/slurm-bridged/spec.toml" <<EOF
description = "slurm-test: a bridged run stopped by SIGTERM to every process of its job"
seeds = [3]
eval_episodes = 2
[[env]]
id = "gym:CartPole-v1"
full = { default = $BBUDGET }
quick = { default = $BBUDGET }
eval_every = { full = 2000, quick = 2000 }
checkpoint_every = { full = 1000, quick = 1000 }
[[run]]
algo = "dqn"
set = { learning_starts = 500, net_arch = [64, 64] }
EOF
  say "4. bridged: uninterrupted reference run"
  "$HIRL" reproduce slurm-bridged --experiments "$EXP" --out "$T/local/results" --jobs 1 --quiet >/dev/null
  C4=$T/cluster/bridged
  (cd "$REPO" && "$HIRL" slurm slurm-bridged --experiments "$EXP" --out "$C4/results" \
    --time 00:10:00 --signal-before 60 --mem 800M --submit)
  ckpt=$C4/results/slurm-bridged/gym:CartPole-v1__dqn__3.csv.ckpt
  for _ in $(seq 600); do [ -f "$ckpt" ] && break; sleep 0.5; done
  [ -f "$ckpt" ] || fail "the bridged run wrote no checkpoint in 300 s"
  task=$(squeue -h -o %i | grep _ | head -1)
  [ -n "$task" ] || fail "no running array task to signal"
  say "4. bridged: scancel --signal=TERM --full $task"
  scancel --signal=TERM --full "$task"
  wait_idle 900
  same_csvs "$T/local/results/slurm-bridged" "$C4/results/slurm-bridged" >/dev/null
  log=$(ls "$C4"/results/slurm-bridged/slurm/logs/*_0.out)
  grep -q "stopped by SIGTERM" "$log" || fail "no SIGTERM stop in $log"
  grep -q "hirl exited with status 75" "$log" || fail "the bridged run was not requeued (log $log)"
  say "4. bridged: stopped by SIGTERM with its workers alive, requeued; the CSV equals the uninterrupted one"
elif want 4; then
  say "4. bridged: skipped (no bridge Python: scripts/setup-python-envs.sh)"
fi
say "passed"


#!/usr/bin/env bash
# Env steps/s of the continuous tables' runs at their specs' settings, for
# planning `--jobs`: per task, the baseline alone on both cores (`--jobs 1`)
# and the baseline and its HI variant at once on one core each (`--jobs 2`),
# over the learning phase (two evaluations after the random warm-up, read
# from the CSV's `sps` column, which leaves evaluation time out). Run it on
# a quiet machine (stop the tables first: scripts/run-tables.sh stop).
#
#   scripts/table-speeds.sh [HIRL_BINARY]    # default: target/release/hirl
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
B="${1:-$repo/target/release/hirl}"
out="$(mktemp -d)"
# sps between the last two rows of a CSV.
rate() {
  python3 - "$1" <<'PY'
import csv, sys
rows = [(int(r["step"]), float(r["sps"])) for r in csv.DictReader(open(sys.argv[1])) if r["sps"] not in ("", "0")]
(s1, p1), (s2, p2) = rows[-2], rows[-1]
print(f"{(s2 - s1) / (s2 / p2 - s1 / p1):.0f}")
PY
}
# run ENV ALGO THREADS END EVAL_EVERY SETS...
run() {
  local env=$1 algo=$2 threads=$3 end=$4 every=$5; shift 5
  RAYON_NUM_THREADS=$threads "$B" train --env "$env" --algo "$algo" --steps "$end" --seed 1 \
    --eval-every "$every" --eval-episodes 1 "$@" --quiet --out "$out/$env-$algo-$threads.csv" \
    >/dev/null 2>"$out/$env-$algo-$threads.log" || { cat "$out/$env-$algo-$threads.log" >&2; return 1; }
}
# task ENV BASE HI END EVAL_EVERY "SETS" "HI SETS"
task() {
  local env=$1 base=$2 hi=$3 end=$4 every=$5 sets=$6 hisets=$7
  # shellcheck disable=SC2086
  run "$env" "$base" 2 "$end" "$every" $sets
  # shellcheck disable=SC2086
  { run "$env" "$base" 1 "$end" "$every" $sets & run "$env" "$hi" 1 "$end" "$every" $sets $hisets; wait; }
  printf '| %s | %s / %s | %s | %s / %s |\n' "$env" "$base" "$hi" \
    "$(rate "$out/$env-$base-2.csv")" "$(rate "$out/$env-$base-1.csv")" "$(rate "$out/$env-$hi-1.csv")"
}
TD3M="--set n_envs=4 --set learning_starts=25000 --set activation=leaky_relu --set buffer_size=200000"
TD3B="--set n_envs=10 --set learning_starts=2000 --set activation=leaky_relu --set buffer_size=200000 --set net_arch=[256,256] --set critic_arch=[256,256] --set learning_rate=5e-4 --set policy_delay=3"
SACM="--set n_envs=4 --set learning_starts=10000 --set activation=leaky_relu"
echo "| task | algorithms | --jobs 1 | --jobs 2 (baseline / HI) |"
echo "| --- | --- | --- | --- |"
for e in Swimmer-v5 Walker2d-v5 HalfCheetah-v5 Ant-v5; do
  task "$e" td3 hi-td3 35000 5000 "$TD3M" "--set concept_warmup=25000"
done
task BipedalWalker-v3 td3 hi-td3 22000 2000 "$TD3B" "--set concept_warmup=2000"
for e in Hopper-v5 Walker2d-v5 HalfCheetah-v5 Ant-v5 Humanoid-v5; do
  task "$e" sac hi-sac 18000 2000 "$SACM" "--set concept_warmup=10000"
done
rm -rf "$out"

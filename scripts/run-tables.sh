#!/usr/bin/env bash
# Runs long tables in the background, row by row, each row with a frozen
# hirl build, so that every row of a table comes from the same binary
# whatever the working tree does meanwhile.
#
#   scripts/run-tables.sh queue [--build COMMIT] [--runs LABELS] [--seeds SEEDS] [--allow-mixed] EXP ENV...
#                                          # append rows "<EXP> <ENV> <COMMIT> [runs=LABELS] [seeds=SEEDS]"
#                                          # (default COMMIT: HEAD; runs: all the spec's, else e.g.
#                                          # hi-sac,sac for `hirl reproduce --runs`; seeds: $SEEDS)
#   scripts/run-tables.sh start [COMMIT]   # work the queue (rows without a COMMIT use this one, default HEAD)
#   scripts/run-tables.sh stop             # SIGTERM: the runs checkpoint, the queue stops
#   scripts/run-tables.sh status           # the queue, what is done, the runs in progress
#   scripts/run-tables.sh collect          # copy finished CSVs and manifests into results/
#
# The state lives in $HIRL_TABLES (default: <repo>/../hirl-tables), outside
# the working tree: trees/<commit>/ (a git worktree at a build's commit, whose
# experiments/ that build's rows read; an older layout's tree/ is used for its
# own commit), bin/hirl-<commit> (built once, the first time a row needs it),
# results/<experiment>/ (the runs' --out), queue.txt (one "<experiment> <env>
# [<commit> [runs=<labels>] [seeds=<seeds>] [mixed]]" per line, worked top to bottom;
# edit it while the queue runs), done.txt (each finished row's line without
# its commit), driver.log (each start and each build records the CPU, since
# gemm picks its kernels by CPU feature), reproduce.log. Each row runs
# `hirl reproduce <experiment> --envs <env> --seeds <seeds> [--runs
# <labels>] --jobs $JOBS` under nice; `hirl reproduce` skips finished
# runs and resumes checkpointed ones, so `start` after `stop` (or after a
# reboot) continues. A table whose rows name two builds stops at the first
# row of the second: `hirl reproduce` refuses to add to results another build
# wrote (the results manifest), unless the row says `mixed` (queued with
# --allow-mixed, after a sample run showed the two builds' rows bit for bit
# equal): it then runs with --allow-mixed and the manifest lists both.
# Environment: SEEDS (default 123,321,666), JOBS (default 2), NICE (default 10).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
state="${HIRL_TABLES:-$repo/../hirl-tables}"
mkdir -p "$state/results"
touch "$state/done.txt" "$state/queue.txt"
SEEDS="${SEEDS:-123,321,666}"
JOBS="${JOBS:-2}"
NICE="${NICE:-10}"

usage() { sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }

# A queue line without its commit (field 3): the row's key in done.txt.
row_key() { awk '{ k = $1 " " $2; for (i = 4; i <= NF; i++) k = k " " $i; print k }'; }

# Queue lines whose key is not in done.txt.
pending() {
  awk -v done_file="$state/done.txt" \
    'BEGIN { while ((getline line < done_file) > 0) if (line != "") done[line] = 1 }
     NF { k = $1 " " $2; for (i = 4; i <= NF; i++) k = k " " $i; if (!(k in done)) print }' "$state/queue.txt"
}

# The worktree of build $1 (an older layout's tree/ when it is at $1).
tree_of() {
  if [ -e "$state/tree" ] && [ "$(git -C "$state/tree" rev-parse --short HEAD)" = "$1" ]; then
    echo "$state/tree"
  else
    echo "$state/trees/$1"
  fi
}

# Makes build $1 ready: its worktree, its binary, the simulators its set-up
# scripts install.
ensure_build() {
  local sha="$1" tree
  tree="$(tree_of "$sha")"
  [ -e "$tree" ] || { mkdir -p "$state/trees"; git -C "$repo" worktree add --detach "$tree" "$sha" >/dev/null; }
  if [ ! -x "$state/bin/hirl-$sha" ]; then
    echo "build $sha $(date -u +%FT%TZ)" >> "$state/driver.log"
    (cd "$tree" && nice -n "$NICE" cargo build --release --bin hirl -q)
    mkdir -p "$state/bin" && cp "$tree/target/release/hirl" "$state/bin/hirl-$sha"
  fi
  (cd "$tree" && scripts/setup-mujoco.sh >/dev/null && scripts/setup-python-envs.sh >/dev/null)
}

cmd_start() {
  local sha
  sha="$(git -C "$repo" rev-parse --short "${1:-HEAD}")"
  if [ -f "$state/driver.pid" ] && kill -0 "$(cat "$state/driver.pid")" 2>/dev/null; then
    echo "run-tables: already running (pid $(cat "$state/driver.pid"))" >&2; exit 1
  fi
  [ -n "$(pending)" ] || { echo "run-tables: $state/queue.txt has nothing left to run" >&2; exit 1; }
  # The first pending row's build now, so that a failing build or set-up
  # shows here rather than in the log.
  local first
  first="$(pending | head -n 1 | awk '{print $3}')"
  ensure_build "${first:-$sha}"
  SHA="$sha" setsid nohup "$0" _loop >/dev/null 2>&1 &
  echo $! > "$state/driver.pid"
  echo "run-tables: started (rows without a build: $sha; pid $!); log: $state/driver.log"
}

cmd_loop() {
  local child=""
  trap '[ -n "$child" ] && kill -TERM "$child" 2>/dev/null; wait "$child" 2>/dev/null || true; echo "stopped $(date -u +%FT%TZ)" >> "$state/driver.log"; rm -f "$state/driver.pid"; exit 75' TERM INT
  echo "start $(date -u +%FT%TZ) default build $SHA cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs) avx512f: $(grep -qw avx512f /proc/cpuinfo && echo yes || echo no)" >> "$state/driver.log"
  while next="$(pending | head -n 1)"; [ -n "$next" ]; do
    set -- $next
    local exp="$1" env="$2" sha="${3:-$SHA}" labels="" seeds="$SEEDS" mixed="" opt tree rc=0
    for opt in "${@:4}"; do
      case "$opt" in
        runs=*) labels="${opt#runs=}" ;;
        seeds=*) seeds="${opt#seeds=}" ;;
        mixed) mixed="--allow-mixed" ;;
        *) echo "row $next: unknown option $opt $(date -u +%FT%TZ)" >> "$state/driver.log"; rm -f "$state/driver.pid"; exit 2 ;;
      esac
    done
    ensure_build "$sha" || { echo "row $exp $env: build $sha failed $(date -u +%FT%TZ)" >> "$state/driver.log"; rm -f "$state/driver.pid"; exit 1; }
    tree="$(tree_of "$sha")"
    local row
    row="$(echo "$next" | row_key)"
    echo "row $row: start build $sha $(date -u +%FT%TZ)" >> "$state/driver.log"
    # The simulators the tree's set-up scripts installed, whichever folder
    # the binary was built in.
    (cd "$tree" && HIRL_MUJOCO_DIR="$tree/.mujoco" HIRL_PYTHON="$tree/.venv-envs/bin/python" \
      exec nice -n "$NICE" "$state/bin/hirl-$sha" reproduce "$exp" --envs "$env" --seeds "$seeds" \
      --jobs "$JOBS" --out "$state/results" ${labels:+--runs "$labels"} $mixed) >> "$state/reproduce.log" 2>&1 &
    child=$!
    wait "$child" || rc=$?
    echo "row $row: exit $rc $(date -u +%FT%TZ)" >> "$state/driver.log"
    [ "$rc" -eq 0 ] || { rm -f "$state/driver.pid"; exit "$rc"; }
    echo "$row" >> "$state/done.txt"
  done
  echo "queue empty $(date -u +%FT%TZ)" >> "$state/driver.log"
  rm -f "$state/driver.pid"
}

cmd_stop() {
  [ -f "$state/driver.pid" ] || { echo "run-tables: not running"; return 0; }
  kill -TERM "$(cat "$state/driver.pid")" 2>/dev/null || true
  while [ -f "$state/driver.pid" ] && kill -0 "$(cat "$state/driver.pid")" 2>/dev/null; do sleep 1; done
  echo "run-tables: stopped (the runs in progress checkpointed)"
}

cmd_status() {
  echo "state: $state"
  [ -f "$state/driver.pid" ] && echo "running: pid $(cat "$state/driver.pid")" || echo "not running"
  echo "done:"; sed 's/^/  /' "$state/done.txt"
  echo "pending:"; pending | sed 's/^/  /'
  echo "in progress:"; find "$state/results" -name '*.csv.partial' -printf '  %P\n' | sort
}

cmd_collect() {
  for dir in "$state/results"/*/; do
    local exp n=0
    exp="$(basename "$dir")"
    mkdir -p "$repo/results/$exp"
    for f in "$dir"*.csv; do
      [ -e "$f" ] || continue
      cp "$f" "$repo/results/$exp/"; n=$((n + 1))
    done
    [ -f "$dir/manifest.toml" ] && cp "$dir/manifest.toml" "$repo/results/$exp/"
    echo "run-tables: $exp: $n finished CSVs -> results/$exp/"
  done
}

cmd_queue() {
  local rev=HEAD opts=""
  while [ $# -gt 0 ]; do
    case "$1" in
      --build) rev="${2:?--build needs a commit}"; shift 2 ;;
      --runs) opts="$opts runs=${2:?--runs needs labels, e.g. hi-sac,sac}"; shift 2 ;;
      --seeds) opts="$opts seeds=${2:?--seeds needs seeds, e.g. 1000,2000}"; shift 2 ;;
      --allow-mixed) opts="$opts mixed"; shift ;;
      *) break ;;
    esac
  done
  [ $# -ge 2 ] || usage
  local exp="$1" sha; shift
  sha="$(git -C "$repo" rev-parse --short "$rev")"
  [ -f "$repo/experiments/$exp/spec.toml" ] || { echo "run-tables: no experiments/$exp/spec.toml" >&2; exit 2; }
  for env in "$@"; do
    row_key < "$state/queue.txt" | grep -qxF "$exp $env$opts" \
      || echo "$exp $env $sha$opts" >> "$state/queue.txt"
  done
  pending | sed 's/^/pending: /'
}

case "${1:-}" in
  queue) shift; cmd_queue "$@" ;;
  start) shift; cmd_start "$@" ;;
  _loop) cmd_loop ;;
  stop) cmd_stop ;;
  status) cmd_status ;;
  collect) cmd_collect ;;
  *) usage ;;
esac

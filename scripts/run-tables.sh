#!/usr/bin/env bash
# Runs long tables in the background, row by row, with one frozen hirl build,
# so that every row of a table comes from the same binary whatever the
# working tree does meanwhile.
#
#   scripts/run-tables.sh queue EXP ENV... # append rows "<EXP> <ENV>" to the queue
#   scripts/run-tables.sh start [COMMIT]   # build COMMIT (default HEAD) once, then work the queue
#   scripts/run-tables.sh stop             # SIGTERM: the runs checkpoint, the queue stops
#   scripts/run-tables.sh status           # the queue, what is done, the runs in progress
#   scripts/run-tables.sh collect          # copy finished CSVs and manifests into results/
#
# The state lives in $HIRL_TABLES (default: <repo>/../hirl-tables), outside
# the working tree: tree/ (a git worktree at the build's commit, whose
# experiments/ the runs read), bin/hirl-<commit>, results/<experiment>/ (the
# runs' --out), queue.txt (one "<experiment> <env>" per line, worked top to
# bottom; edit it while the queue runs), done.txt, driver.log (each start
# records the CPU, since gemm picks its kernels by CPU feature), reproduce.log.
# Each row runs `hirl reproduce <experiment> --envs <env> --seeds $SEEDS
# --jobs $JOBS` under nice; `hirl reproduce` skips finished runs and resumes
# checkpointed ones, so `start` after `stop` (or after a reboot) continues.
# Environment: SEEDS (default 123,321,666), JOBS (default 2), NICE (default 10).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
state="${HIRL_TABLES:-$repo/../hirl-tables}"
mkdir -p "$state/results"
touch "$state/done.txt" "$state/queue.txt"
SEEDS="${SEEDS:-123,321,666}"
JOBS="${JOBS:-2}"
NICE="${NICE:-10}"

usage() { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }

pending() { grep -v '^[[:space:]]*$' "$state/queue.txt" | grep -vxF -f "$state/done.txt" || true; }

cmd_start() {
  local rev="${1:-HEAD}" sha
  sha="$(git -C "$repo" rev-parse --short "$rev")"
  if [ -f "$state/driver.pid" ] && kill -0 "$(cat "$state/driver.pid")" 2>/dev/null; then
    echo "run-tables: already running (pid $(cat "$state/driver.pid"))" >&2; exit 1
  fi
  if [ -e "$state/tree" ] && [ "$(git -C "$state/tree" rev-parse --short HEAD)" != "$sha" ]; then
    echo "run-tables: $state/tree is at $(git -C "$state/tree" rev-parse --short HEAD), not $sha: a table must come from one build (stop, collect, then remove $state/tree to change builds)" >&2
    exit 1
  fi
  [ -e "$state/tree" ] || git -C "$repo" worktree add --detach "$state/tree" "$sha" >/dev/null
  if [ ! -x "$state/bin/hirl-$sha" ]; then
    (cd "$state/tree" && cargo build --release --bin hirl -q)
    mkdir -p "$state/bin" && cp "$state/tree/target/release/hirl" "$state/bin/hirl-$sha"
  fi
  (cd "$state/tree" && scripts/setup-mujoco.sh >/dev/null && scripts/setup-python-envs.sh >/dev/null)
  [ -n "$(pending)" ] || { echo "run-tables: $state/queue.txt has nothing left to run" >&2; exit 1; }
  SHA="$sha" setsid nohup "$0" _loop >/dev/null 2>&1 &
  echo $! > "$state/driver.pid"
  echo "run-tables: started (build $sha, pid $!); log: $state/driver.log"
}

cmd_loop() {
  local child=""
  trap '[ -n "$child" ] && kill -TERM "$child" 2>/dev/null; wait "$child" 2>/dev/null || true; echo "stopped $(date -u +%FT%TZ)" >> "$state/driver.log"; rm -f "$state/driver.pid"; exit 75' TERM INT
  echo "start build $SHA $(date -u +%FT%TZ) cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs) avx512f: $(grep -qw avx512f /proc/cpuinfo && echo yes || echo no)" >> "$state/driver.log"
  cd "$state/tree"
  # The simulators the tree's set-up scripts installed, whichever folder the
  # binary was built in.
  export HIRL_MUJOCO_DIR="$state/tree/.mujoco" HIRL_PYTHON="$state/tree/.venv-envs/bin/python"
  while next="$(pending | head -n 1)"; [ -n "$next" ]; do
    set -- $next
    echo "row $next: start $(date -u +%FT%TZ)" >> "$state/driver.log"
    nice -n "$NICE" "$state/bin/hirl-$SHA" reproduce "$1" --envs "$2" --seeds "$SEEDS" --jobs "$JOBS" \
      --out "$state/results" >> "$state/reproduce.log" 2>&1 &
    child=$!
    local rc=0
    wait "$child" || rc=$?
    echo "row $next: exit $rc $(date -u +%FT%TZ)" >> "$state/driver.log"
    [ "$rc" -eq 0 ] || { rm -f "$state/driver.pid"; exit "$rc"; }
    echo "$next" >> "$state/done.txt"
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
  [ $# -ge 2 ] || usage
  local exp="$1"; shift
  [ -f "$repo/experiments/$exp/spec.toml" ] || { echo "run-tables: no experiments/$exp/spec.toml" >&2; exit 2; }
  for env in "$@"; do
    grep -qxF "$exp $env" "$state/queue.txt" || echo "$exp $env" >> "$state/queue.txt"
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

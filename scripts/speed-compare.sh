#!/usr/bin/env bash
# One speed comparison: hirl's throughput bench and Stable-Baselines3 on the same
# configurations, on this machine, one after the other (nothing else should
# run meanwhile), medians of RUNS runs each. Prints both outputs and a
# markdown table with the ratios (the README's speed table comes from it).
#
#   scripts/speed-compare.sh            # RUNS=3, all four cases
#   RUNS=5 CASES="sac td3" scripts/speed-compare.sh
#
# SB3 runs from .venv-sb3 (made on first use by scripts/setup-sb3.sh:
# stable-baselines3 2.9.2 and its torch from PyPI, about 5 GB) with
# torch's default threads, as a user runs it. hirl runs with its defaults
# for one job (HIRL_THREADS unset: all cores; set HIRL_THREADS=1 for one).
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-3}
CASES=${CASES:-"dqn ppo sac td3"}
VENV=${HIRL_SB3_VENV:-.venv-sb3}
HIRL_SB3_VENV="$VENV" scripts/setup-sb3.sh
out=$(mktemp -d)
date -u +"measured: %Y-%m-%d %H:%M UTC" | tee "$out/date"
nproc | sed 's/^/cores: /'
cargo build --release --bench throughput -q 2>/dev/null || true
for c in $CASES; do
    HIRL_BENCH_RUNS=$RUNS HIRL_BENCH_ONLY=$c cargo bench -q --bench throughput 2>/dev/null \
        | tee -a "$out/hirl"
    "$VENV/bin/python" benches/sb3_throughput.py "$c" --runs "$RUNS" | tee -a "$out/sb3"
done
python3 - "$out" <<'EOF'
import re, statistics, sys
out = sys.argv[1]
hirl = {}
for line in open(f"{out}/hirl"):
    f = line.split()
    if len(f) >= 4 and f[1] in ("dqn", "hi-dqn", "ppo", "hi-ppo", "sac", "hi-sac", "td3", "hi-td3"):
        hirl[f[1]] = float(f[3])
sb3 = {}
for line in open(f"{out}/sb3"):
    m = re.match(r"sb3 (\w+) \d+ [\d.]+ s (\d+) sps", line)
    if m:
        sb3.setdefault(m.group(1), []).append(float(m.group(2)))
print("\n| run | hirl (steps/s) | HI variant | SB3 (median) | hirl / SB3 | HI / baseline |")
print("| --- | --- | --- | --- | --- | --- |")
for c in ("dqn", "ppo", "sac", "td3"):
    if c in hirl and c in sb3:
        s = statistics.median(sb3[c])
        hi = hirl.get("hi-" + c)
        print(f"| {c} | {hirl[c]:,.0f} | {hi:,.0f} | {s:,.0f} | {hirl[c] / s:.1f}x | {hi / hirl[c]:.2f} |")
EOF

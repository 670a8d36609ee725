#!/usr/bin/env bash
# Creates the Stable-Baselines3 venv that the side-by-side comparisons run:
# benches/sb3_throughput.py (scripts/speed-compare.sh) and
# experiments/sb3-check/sb3_runs.py. Python 3.11 with stable-baselines3 2.9.2,
# gymnasium 1.4.0, mujoco 3.17.0 and imageio 2.39.0 (gymnasium's MuJoCo
# envs import it: Hopper-v5), ale-py 0.12.1 and opencv (the Atari case of
# benches/sb3_throughput.py), torch from PyPI (about 5 GB
# with its CUDA libraries; it runs on the CPU here).
#
# Environment: HIRL_SB3_VENV (venv path, default <repo>/.venv-sb3),
# PYTHON3_11 (interpreter, default python3.11). Idempotent.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv="${HIRL_SB3_VENV:-$repo/.venv-sb3}"
py311="${PYTHON3_11:-python3.11}"
pins=("stable-baselines3==2.9.2" "gymnasium==1.4.0" "mujoco==3.17.0" "imageio==2.39.0" "ale-py==0.12.1" "opencv-python-headless==5.1.0.95")
stamp="$venv/.hirl-sb3-pins"
if [ -x "$venv/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "${pins[*]}" ]; then
  echo "setup-sb3: $venv ready"
  exit 0
fi
command -v "$py311" >/dev/null 2>&1 || { echo "setup-sb3: $py311 not found (set PYTHON3_11)" >&2; exit 1; }
"$py311" -m venv "$venv"
"$venv/bin/pip" install -q "${pins[@]}"
"$venv/bin/python" -c 'import gymnasium as gym, stable_baselines3; gym.make("Hopper-v5").reset(seed=0)'
echo "${pins[*]}" > "$stamp"
echo "setup-sb3: $venv ready (${pins[*]})"

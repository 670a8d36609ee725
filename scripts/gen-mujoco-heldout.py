"""Held-out MuJoCo v5 golden trajectories: runs the team's generator
(`shared/golden/scripts/gen_mujoco_golden.py`) with other seeds and actions.

Usage (in a venv with gymnasium==1.4.0 mujoco==3.17.0 numpy==2.4.6):
    python scripts/gen-mujoco-heldout.py PATH/TO/gen_mujoco_golden.py OUTDIR [SEEDS ACTION_BASE]
SEEDS is comma-separated (default 11,42,2026,31337), ACTION_BASE the first
action-RNG seed (default 9001). Writes OUTDIR/<slug>.heldout.jsonl; replay with HIRL_GOLDEN_DIR=OUTDIR
cargo test --release --test golden.
"""
import sys

script, out = sys.argv[1], sys.argv[2]
seeds = [int(x) for x in (sys.argv[3] if len(sys.argv) > 3 else "11,42,2026,31337").split(",")]
base = int(sys.argv[4]) if len(sys.argv) > 4 else 9001
src = open(script).read()
public = '"public": {"seeds": [0, 1, 2], "action_base": 7001},'
assert public in src, "generator changed: SETS line not found"
src = src.replace(public, '"heldout": {"seeds": %r, "action_base": %d},' % (seeds, base))
sys.argv = [script, out]
exec(compile(src, script, "exec"), {"__name__": "__main__"})

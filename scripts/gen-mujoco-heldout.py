"""Held-out MuJoCo v5 golden trajectories: runs the team's generator
(`shared/golden/scripts/gen_mujoco_golden.py`) with other seeds and actions.

Usage (in a venv with gymnasium==1.4.0 mujoco==3.17.0 numpy==2.4.6):
    python scripts/gen-mujoco-heldout.py PATH/TO/gen_mujoco_golden.py OUTDIR
Writes OUTDIR/<slug>.heldout.jsonl; replay with HIRL_GOLDEN_DIR=OUTDIR
cargo test --release --test golden.
"""
import sys

script, out = sys.argv[1], sys.argv[2]
src = open(script).read()
public = '"public": {"seeds": [0, 1, 2], "action_base": 7001},'
assert public in src, "generator changed: SETS line not found"
src = src.replace(public, '"heldout": {"seeds": [11, 42, 2026, 31337], "action_base": 9001},')
sys.argv = [script, out]
exec(compile(src, script, "exec"), {"__name__": "__main__"})

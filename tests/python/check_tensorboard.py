"""Checks a hirl run's TensorBoard event files against its CSV.

Usage: python check_tensorboard.py RUN.csv RUN_DIR

Reads RUN_DIR with TensorBoard's own event reader (EventAccumulator) and
demands, for every CSV column after `step` (wall_s, the evaluation return,
episodes and every training metric), one scalar per row whose field is not
empty, at step = the row's `step`, equal to the CSV value as float32
(`wall_s`, rounded to 3 decimals in the CSV, within 1e-3), and no other
scalars. Tags as hirl::run::tensorboard::tag maps them. Prints one line.
"""

import csv
import sys

import numpy as np
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

GROUPS = {
    "eval_return_mean": "eval/return_mean",
    "eval_return_std": "eval/return_std",
    "episodes": "rollout/episodes",
    "train_return": "rollout/train_return",
    "sps": "time/sps",
    "wall_s": "time/wall_s",
}


def tag(column):
    return GROUPS.get(column, "train/" + column)


def main(csv_path, run_dir):
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    acc = EventAccumulator(run_dir, size_guidance={"scalars": 0})
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    step_col = header.index("step")
    expected_tags = set()
    checked = 0
    for col in range(step_col + 1, len(header)):
        name = tag(header[col])
        want = [(int(r[step_col]), float(r[col])) for r in rows if r[col] != ""]
        if not want:
            assert name not in tags, f"{name}: no CSV values but TensorBoard has some"
            continue
        expected_tags.add(name)
        assert name in tags, f"{name} missing; TensorBoard has {sorted(tags)}"
        got = [(e.step, e.value, e.wall_time) for e in acc.Scalars(name)]
        assert [s for s, _, _ in got] == [s for s, _ in want], (
            f"{name}: steps {[s for s, _, _ in got]} != CSV {[s for s, _ in want]}"
        )
        for (step, v), (_, g, wall) in zip(want, got):
            assert wall > 1.6e9, f"{name} step {step}: wall_time {wall} is not Unix time"
            if header[col] == "wall_s":
                ok = abs(g - v) <= 1e-3 * max(1.0, abs(v))
            else:
                ok = np.float32(v) == np.float32(g) or (np.isinf(v) and g == v)
            assert ok, f"{name} step {step}: TensorBoard {g!r}, CSV {v!r}"
            checked += 1
    extra = tags - expected_tags
    assert not extra, f"TensorBoard has tags the CSV has not: {sorted(extra)}"
    print(f"ok: {checked} scalars in {len(expected_tags)} tags match {csv_path}")


if __name__ == "__main__":
    main(*sys.argv[1:3])

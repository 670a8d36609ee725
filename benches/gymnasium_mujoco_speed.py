"""Gymnasium's `env.step` throughput on the eleven MuJoCo v5 tasks, to set
beside `cargo bench --bench mujoco` (same protocol: `gym.make(id)` with its
time limit, uniform random actions drawn in advance, reset when an episode
ends). Run by hand in a venv with gymnasium==1.4.0 mujoco==3.17.0
numpy==2.4.6 (e.g. the golden venv):

    .venv-golden/bin/python benches/gymnasium_mujoco_speed.py [SECONDS_PER_TASK]
"""
import sys
import time

import gymnasium as gym
import numpy as np

IDS = ["InvertedPendulum-v5", "InvertedDoublePendulum-v5", "Reacher-v5", "Swimmer-v5", "Hopper-v5",
       "HalfCheetah-v5", "Walker2d-v5", "Ant-v5", "Pusher-v5", "Humanoid-v5", "HumanoidStandup-v5"]
seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 3.0

for env_id in IDS:
    env = gym.make(env_id)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(4096)]
    env.reset(seed=0)
    for a in actions[:200]:  # warm-up
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(256):
            _, _, term, trunc, _ = env.step(actions[n % len(actions)])
            n += 1
            if term or trunc:
                env.reset()
    elapsed = time.perf_counter() - start
    print(f"{env_id:28s} {n / elapsed:10.0f} steps/s")
    env.close()

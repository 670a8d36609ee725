"""Stable-Baselines3 side of the sb3-check experiment: SAC and TD3 on
Hopper-v5 with SB3 2.9.2's defaults, evaluated as hirl evaluates, written as
hirl's CSVs (`<env>__sb3-<algo>__<seed>.csv`) beside hirl's runs so that
`cargo run --release --bin figures` draws both.

Evaluation (docs/evaluation.md): at step 0, every --eval-every env steps and
at the end, --episodes episodes of the deterministic policy on a separate
Hopper-v5 instance whose first reset is seeded with seed + 10000 and whose
later resets continue its generator; the mean and the population std of the
returns. The run writes `<csv>.partial` and renames it when complete; a
complete CSV is skipped.

    python experiments/sb3-check/sb3_runs.py sac td3 --seeds 123,321,666 \
        --out results/sb3-check

Needs stable-baselines3==2.9.2, gymnasium==1.4.0 and mujoco==3.17.0 (the
venv `scripts/setup-sb3.sh` makes).
"""

import argparse
import csv
import os
import sys
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC, TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import NormalActionNoise

ENV = "Hopper-v5"


def num(x):
    """A float as hirl's CSV writer prints it (Rust's `Display`: the
    shortest round-trip digits, an integral value without `.0`)."""
    x = float(x)
    return str(int(x)) if x.is_integer() else repr(x)


EXPERIMENT = "sb3-check"
EVAL_SEED_OFFSET = 10_000
COLUMNS = ["experiment", "env", "algo", "seed", "step", "wall_s",
           "eval_return_mean", "eval_return_std", "episodes", "sps"]


def build(algo, env, seed):
    """SB3's defaults; TD3 gets Gaussian exploration noise 0.1 (SB3's
    default is none), as hirl's td3 run in spec.toml."""
    if algo == "sac":
        return SAC("MlpPolicy", env, device="cpu", seed=seed)
    if algo == "td3":
        d = env.action_space.shape[0]
        noise = NormalActionNoise(mean=np.zeros(d), sigma=0.1 * np.ones(d))
        return TD3("MlpPolicy", env, action_noise=noise, device="cpu", seed=seed)
    raise SystemExit(f"sb3_runs: unknown algo {algo!r} (sac or td3)")


class Evaluator:
    """hirl's evaluator: one env, first reset seeded, then continuing."""

    def __init__(self, seed):
        self.env = gym.make(ENV)
        self.seed = seed + EVAL_SEED_OFFSET

    def __call__(self, model, episodes):
        returns = []
        for _ in range(episodes):
            obs, _ = self.env.reset(seed=self.seed)
            self.seed = None
            ret, done = 0.0, False
            while not done:
                action, _ = model.predict(obs, deterministic=True)
                obs, r, term, trunc, _ = self.env.step(action)
                ret += float(r)
                done = term or trunc
            returns.append(ret)
        return float(np.mean(returns)), float(np.std(returns))


class EvalCallback(BaseCallback):
    def __init__(self, run):
        super().__init__()
        self.run = run

    def _on_step(self):
        if self.num_timesteps % self.run.eval_every == 0:
            self.run.evaluate(self.model, self.num_timesteps)
        return True


class Run:
    def __init__(self, algo, seed, args):
        self.algo, self.seed = algo, seed
        self.eval_every, self.episodes, self.steps = args.eval_every, args.episodes, args.steps
        self.path = os.path.join(args.out, f"{ENV}__sb3-{algo}__{seed}.csv")
        self.rows = []
        self.evaluator = Evaluator(seed)
        self.t0 = time.perf_counter()
        self.eval_s = 0.0

    def evaluate(self, model, step):
        t = time.perf_counter()
        mean, std = self.evaluator(model, self.episodes)
        self.eval_s += time.perf_counter() - t
        wall = time.perf_counter() - self.t0
        train_s = max(wall - self.eval_s, 1e-9)
        self.rows.append([EXPERIMENT, ENV, f"sb3-{self.algo}", self.seed, step, f"{wall:.3f}",
                          num(mean), num(std), self.episodes if step else 0,
                          num(step / train_s)])
        print(f"sb3-{self.algo} seed {self.seed} step {step}: {mean:.2f} +- {std:.2f} "
              f"({wall:.0f} s)", flush=True)
        with open(self.path + ".partial", "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(COLUMNS)
            w.writerows(self.rows)

    def go(self):
        if os.path.exists(self.path):
            print(f"{self.path}: complete, skipped")
            return
        env = gym.make(ENV)
        model = build(self.algo, env, self.seed)
        self.t0 = time.perf_counter()
        self.evaluate(model, 0)
        model.learn(total_timesteps=self.steps, callback=EvalCallback(self))
        if self.rows[-1][4] != self.steps:
            self.evaluate(model, self.steps)
        os.replace(self.path + ".partial", self.path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("algos", nargs="+", choices=["sac", "td3"])
    ap.add_argument("--seeds", default="123,321,666")
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--eval-every", type=int, default=5_000)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--out", default="results/sb3-check")
    ap.add_argument("--threads", type=int, default=0,
                    help="torch threads (default: torch's own; 1 beside other work, "
                         "where torch's spinning threads slow it many times)")
    args = ap.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    if args.steps <= 0 or args.eval_every <= 0 or args.episodes <= 0:
        sys.exit("sb3_runs: --steps, --eval-every and --episodes must be positive")
    os.makedirs(args.out, exist_ok=True)
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}", flush=True)
    for algo in args.algos:
        for seed in (int(s) for s in args.seeds.split(",")):
            Run(algo, seed, args).go()


if __name__ == "__main__":
    main()

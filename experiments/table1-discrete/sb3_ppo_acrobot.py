"""Is PPO's failure on Acrobot-v1 the configuration's or hirl's? Stable-Baselines3's
PPO with the same hyperparameters (XuanCe 1.4.4's classic-control PPO, as
`hirl list --algo ppo` prints them) on Gymnasium's Acrobot-v1, for the
table1-discrete notebook. Prints, per seed, the mean return of 10
deterministic evaluation episodes every 20k env steps and at the end.

Differences from hirl's PPO that SB3 cannot express: SB3's MlpPolicy has
no shared representation layer, so the actor and critic each get [128,
128] (XuanCe: a shared [128] then [128] heads); SB3 normalises rewards by a
running std of the discounted return (as XuanCe does) and clips at 5.

    python experiments/table1-discrete/sb3_ppo_acrobot.py [--seeds 123 321 666] [--steps 300000]
"""

import argparse

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize


class Evaluate(BaseCallback):
    """Greedy evaluation every `every` env steps on a separate env."""

    def __init__(self, every, seed):
        super().__init__()
        self.every, self.seed, self.next = every, seed, every
        self.log = []

    def evaluate(self):
        env = gym.make("Acrobot-v1")
        norm = self.model.get_env()
        returns = []
        for ep in range(10):
            obs, _ = env.reset(seed=self.seed + 10000 + ep)
            done, total = False, 0.0
            while not done:
                o = norm.normalize_obs(obs[None, :])
                action, _ = self.model.predict(o, deterministic=True)
                obs, r, term, trunc, _ = env.step(int(action[0]))
                total += r
                done = term or trunc
            returns.append(total)
        self.log.append((self.num_timesteps, float(np.mean(returns))))

    def _on_step(self):
        if self.num_timesteps >= self.next:
            self.evaluate()
            self.next += self.every
        return True


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[123, 321, 666])
    p.add_argument("--steps", type=int, default=300_000)
    a = p.parse_args()
    for seed in a.seeds:
        env = VecNormalize(
            make_vec_env("Acrobot-v1", n_envs=10, seed=seed),
            norm_obs=True, norm_reward=True, clip_obs=5.0, clip_reward=5.0, gamma=0.98,
        )
        model = PPO(
            "MlpPolicy", env, learning_rate=4e-4, n_steps=256, batch_size=320, n_epochs=8,
            gamma=0.98, gae_lambda=0.95, clip_range=0.2, ent_coef=0.01, vf_coef=0.25,
            max_grad_norm=0.5, normalize_advantage=True, device="cpu", seed=seed,
            policy_kwargs=dict(net_arch=[128, 128], activation_fn=torch.nn.LeakyReLU),
        )
        cb = Evaluate(20_000, seed)
        model.learn(a.steps, callback=cb)
        env.training = False
        cb.evaluate()
        curve = " ".join(f"{s // 1000}k:{r:.0f}" for s, r in cb.log)
        print(f"sb3 ppo Acrobot-v1 seed {seed} final {cb.log[-1][1]:.1f} | {curve}", flush=True)


if __name__ == "__main__":
    main()

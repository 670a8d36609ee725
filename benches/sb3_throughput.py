"""Stable-Baselines3 on the configurations of benches/throughput.rs, for a
side-by-side speed comparison on one machine, one after the other
(`scripts/speed-compare.sh` runs both). Prints one line per run: case,
steps, seconds, env steps/s.

SB3 runs as a user runs it: default torch threads (all cores), CPU device,
no evaluation during `learn` (hirl's figure excludes its evaluations too).

    python benches/sb3_throughput.py [dqn ppo sac td3 atari-ppo] [--runs 3]

(atari-ppo needs ale-py and opencv: scripts/setup-sb3.sh installs them.)
"""

import argparse
import time

import gymnasium as gym
import torch
from stable_baselines3 import DQN, PPO, SAC, TD3
from stable_baselines3.common.env_util import make_vec_env


def linear(start):
    return lambda progress: progress * start


def case_dqn():
    # CleanRL's dqn.py on CartPole-v1 (SB3 counts the target sync in env
    # steps: 500 = hirl's 50 updates x train_freq 10).
    env = gym.make("CartPole-v1")
    model = DQN(
        "MlpPolicy", env, learning_rate=2.5e-4, buffer_size=10_000, learning_starts=10_000,
        batch_size=128, tau=1.0, gamma=0.99, train_freq=10, gradient_steps=1,
        target_update_interval=500, exploration_fraction=0.5, exploration_initial_eps=1.0,
        exploration_final_eps=0.05, policy_kwargs=dict(net_arch=[120, 84]), device="cpu", seed=123,
    )
    return model, 60_000


def case_ppo():
    # rl-baselines3-zoo's hyperparams/ppo.yml CartPole-v1.
    env = make_vec_env("CartPole-v1", n_envs=8, seed=123)
    model = PPO(
        "MlpPolicy", env, n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20,
        ent_coef=0.0, learning_rate=linear(1e-3), clip_range=linear(0.2), device="cpu", seed=123,
    )
    return model, 60_000


def case_sac():
    # SB3's SAC defaults (net [256, 256], batch 256, learning_starts 100).
    return SAC("MlpPolicy", gym.make("Pendulum-v1"), device="cpu", seed=123), 2_000


def case_td3():
    # SB3's TD3 defaults (net [400, 300], batch 256, policy delay 2).
    return TD3("MlpPolicy", gym.make("Pendulum-v1"), device="cpu", seed=123), 2_000


def case_atari_ppo():
    # XuanCe's ppo/atari.yaml settings (benches/throughput.rs atari-ppo-nature)
    # with SB3's CnnPolicy (NatureCNN): ALE v5's own frameskip 4 and sticky
    # actions, so AtariWrapper skips no further frames (frame_skip=1); 84x84
    # grey, 4 frames stacked, life loss ends a training episode, rewards
    # clipped, FIRE on reset, up to 30 no-ops.
    import ale_py
    from stable_baselines3.common.env_util import make_atari_env
    from stable_baselines3.common.vec_env import VecFrameStack

    gym.register_envs(ale_py)
    env = make_atari_env("ALE/Amidar-v5", n_envs=8, seed=123, wrapper_kwargs=dict(frame_skip=1))
    env = VecFrameStack(env, n_stack=4)
    model = PPO(
        "CnnPolicy", env, n_steps=128, batch_size=256, n_epochs=4, learning_rate=2.5e-4,
        clip_range=0.2, ent_coef=0.01, vf_coef=0.25, gae_lambda=0.95, gamma=0.99,
        max_grad_norm=0.5, device="cpu", seed=123,
    )
    return model, 16_384


CASES = {"dqn": case_dqn, "ppo": case_ppo, "sac": case_sac, "td3": case_td3,
         "atari-ppo": case_atari_ppo}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=["dqn", "ppo", "sac", "td3"])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")
    for name in args.cases:
        for _ in range(args.runs):
            model, steps = CASES[name]()
            t0 = time.perf_counter()
            model.learn(total_timesteps=steps)
            dt = time.perf_counter() - t0
            print(f"sb3 {name} {steps} {dt:.2f} s {steps / dt:.0f} sps", flush=True)


if __name__ == "__main__":
    main()

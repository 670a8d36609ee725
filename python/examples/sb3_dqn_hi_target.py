"""HI-DQN's target inside Stable-Baselines3's DQN training step, with hirl_core.

The only change to SB3's DQN is the bootstrap value of the TD target (paper
eq. 4-7 as docs/method.md §3.5 states them): instead of max_a Q_target(s', a),

    q = top_k_softmax(Q_target(s', .), k=2, tau_t)         # eq. 6
    B = (1 - beta_t) q + beta_t b(.|c(s'))                 # eq. 2, belief of eq. 3
    y = r + gamma (1 - done) sum_a B(a) Q_target(s', a)

where c(s') is the K-means concept of the next state (fitted once on the
agent's own first `learning_starts` states) and b counts the actions taken in
each concept at every env step. Schedules are the authors' HI-DQN ones, in
learner updates t: beta_t = min(t / 199000, 0.25) and inverse temperature
min(0.1 + 1e-4 t, 10). Everything else (network, Huber loss, exploration,
target updates) is SB3's.

    pip install ./python stable-baselines3
    python python/examples/sb3_dqn_hi_target.py --steps 50000   # CartPole-v1
    python python/examples/sb3_dqn_hi_target.py --smoke         # seconds, with checks

SB3 collects `train_freq` = 256 env steps between training phases and stops at
the first multiple of 256 at or past the budget. The 50,000-step run takes
50,176 steps and 193 training phases of 128 updates (24,704 updates, tens of
minutes on a CPU), printing a progress line every 5,000 env steps
(`--log-every`). The smoke run takes 1,024 steps for its budget of 1,000 and,
past `learning_starts` = 500, three phases of 8 updates: 24 updates.
"""

import argparse
import tempfile
import time

import numpy as np
import torch as th
import torch.nn.functional as F
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy

import hirl_core as hc


class HIDQN(DQN):
    """SB3 DQN whose TD target bootstraps from the HI fused distribution."""

    def __init__(self, *args, n_concepts: int = 10, top_k: int = 2, **kwargs):
        super().__init__(*args, **kwargs)
        self.n_concepts, self.top_k = n_concepts, top_k
        self.beta = hc.BetaSchedule.linear(0.0, 0.25, 49_750)  # min(t / 199000, 0.25)
        # Both made at the first training step (they pickle, so model.save keeps them).
        self.concepts: hc.KMeansConcepts | None = None
        self.belief: hc.DiscreteBelief | None = None

    def temperature(self) -> float:
        """Temperature 1 / min(0.1 + 1e-4 t, 10) of the top-k softmax (t: learner updates)."""
        return 1.0 / min(0.1 + 1e-4 * self._n_updates, 10.0)

    def _stored(self, rows: slice):
        """(observations, actions) of replay-buffer rows, flattened over the envs."""
        buf = self.replay_buffer
        obs = buf.observations[rows].reshape(-1, *buf.obs_shape)
        return obs.reshape(len(obs), -1), buf.actions[rows].reshape(-1).astype(np.int64)

    def _store_transition(self, replay_buffer, buffer_action, *args, **kwargs):
        super()._store_transition(replay_buffer, buffer_action, *args, **kwargs)
        if self.concepts is not None and self.belief is not None:  # eq. 3: count a_t in c(s_t)
            row = (replay_buffer.pos - 1) % replay_buffer.buffer_size
            obs, actions = self._stored(slice(row, row + 1))
            self.belief.update_batch(self.concepts.assign_batch(obs), actions)

    def _fit_concepts(self) -> None:
        """K-means on the warm-up states; the pairs seen so far are counted now."""
        obs, actions = self._stored(slice(0, self.replay_buffer.pos))
        self.concepts = hc.KMeansConcepts.fit(obs, self.n_concepts, seed=self.seed or 0)
        self.belief = hc.DiscreteBelief(self.n_concepts, int(self.action_space.n))
        self.belief.update_batch(self.concepts.assign_batch(obs), actions)

    def hi_backup(self, next_obs: th.Tensor) -> th.Tensor:
        """sum_a B(a|s') Q_target(s', a), shape (batch, 1)."""
        assert self.concepts is not None and self.belief is not None, "made by _fit_concepts"
        q_next = self.q_net_target(next_obs).cpu().numpy()  # float32 (batch, A)
        q = hc.top_k_softmax(q_next, self.top_k, self.temperature())  # eq. 6
        states = next_obs.cpu().numpy().reshape(len(next_obs), -1)
        b = self.belief.probs_batch(self.concepts.assign_batch(states))  # b(.|c(s'))
        fused = hc.fuse(q, b.astype(np.float32), self.beta.value(self._n_updates))  # eq. 2
        return th.as_tensor(hc.expectation(fused, q_next), device=self.device).reshape(-1, 1)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        if self.concepts is None:
            self._fit_concepts()
        losses = []
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            # n-step buffers (SB3 >= 2.6) carry per-sample discounts; else gamma.
            discounts = getattr(data, "discounts", None)
            gamma = self.gamma if discounts is None else discounts
            with th.no_grad():
                backup = self.hi_backup(data.next_observations)
                target = data.rewards + (1 - data.dones) * gamma * backup
            q = th.gather(self.q_net(data.observations), dim=1, index=data.actions.long())
            loss = F.smooth_l1_loss(q, target)
            losses.append(loss.item())
            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
            self._n_updates += 1
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", float(np.mean(losses)))
        self.logger.record("train/beta", self.beta.value(self._n_updates))
        self.logger.record("train/tau", self.temperature())


class Progress(BaseCallback):
    """A line every `every` env steps: updates so far, the mean return of the
    last training episodes, beta_t and the seconds since the start."""

    def __init__(self, every: int):
        super().__init__()
        self.every, self.next, self.start = every, every, time.monotonic()

    def _on_step(self) -> bool:
        if self.every > 0 and self.num_timesteps >= self.next:
            self.next += self.every
            m = self.model
            returns = [e["r"] for e in m.ep_info_buffer]
            ret = f"{np.mean(returns):.1f} (last {len(returns)} episodes)" if returns else "-"
            print(f"{self.num_timesteps:,} steps, {m._n_updates:,} updates, return {ret}, "
                  f"beta_t = {m.beta.value(m._n_updates):.4f}, "
                  f"{time.monotonic() - self.start:.0f} s", flush=True)
        return True


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--env", default="CartPole-v1")
    p.add_argument("--steps", type=int, default=50_000)
    p.add_argument("--seed", type=int, default=123)
    p.add_argument("--log-every", type=int, default=5_000,
                   help="env steps between progress lines (0: none)")
    p.add_argument("--smoke", action="store_true",
                   help="a budget of 1,000 steps (1,024 taken), 24 updates, checks, no evaluation")
    args = p.parse_args()
    steps = 1_000 if args.smoke else args.steps
    # SB3 zoo's CartPole-v1 DQN hyperparameters (the smoke run trains little).
    model = HIDQN(
        "MlpPolicy", args.env, seed=args.seed, learning_rate=2.3e-3, batch_size=64,
        buffer_size=100_000, learning_starts=500 if args.smoke else 1_000, gamma=0.99,
        target_update_interval=10, train_freq=256, gradient_steps=8 if args.smoke else 128,
        exploration_fraction=0.16, exploration_final_eps=0.04,
        policy_kwargs=dict(net_arch=[256, 256]), verbose=0,
    )
    model.learn(total_timesteps=steps, callback=Progress(args.log_every))
    assert model.belief is not None
    counted = sum(model.belief.counts(k).sum() for k in range(model.n_concepts))
    print(f"{args.env}: {model.num_timesteps:,} steps, {model._n_updates} updates, "
          f"{counted:.0f} actions counted, "
          f"beta_t = {model.beta.value(model._n_updates):.4f}, tau_t = {model.temperature():.3f}")
    if args.smoke:
        assert counted == model.num_timesteps, (counted, model.num_timesteps)
        assert model._n_updates > 0
        with tempfile.TemporaryDirectory() as tmp:  # concepts and belief survive save/load
            model.save(f"{tmp}/hi_dqn.zip")
            loaded = HIDQN.load(f"{tmp}/hi_dqn.zip")
        ks = np.arange(model.n_concepts)
        assert loaded.belief is not None and loaded.concepts is not None
        assert np.array_equal(loaded.belief.probs_batch(ks), model.belief.probs_batch(ks))
        return
    mean, std = evaluate_policy(model, model.get_env(), n_eval_episodes=10, deterministic=True)
    print(f"greedy evaluation over 10 episodes: {mean:.1f} +- {std:.1f}")


if __name__ == "__main__":
    main()

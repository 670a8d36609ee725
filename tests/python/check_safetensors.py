"""Loads a hirl .safetensors file with NumPy and checks its outputs.

Usage: python check_safetensors.py NETWORKS.safetensors CASES.json

The network is rebuilt from the file alone, as a PyTorch user would: the
architecture from the `networks` metadata entry, weights `[out, in]` and
biases `[out]` as `torch.nn.Linear` stores them (so `y = x @ W.T + b`, the
forward pass `nn.Linear` computes), the observation normalisation from
`obs_normalization`. (NumPy stands in for PyTorch: PyPI's torch wheel for
Linux pulls GBs of CUDA packages, too heavy for CI; the arithmetic is the
same.) CASES.json: {"obs": raw observations, "actions": actions for the
critics, "expected": {network: hirl's outputs}}. Prints one line.
"""

import json
import sys

import numpy as np
from safetensors import safe_open

ACT = {
    "identity": lambda x, s: x,
    "relu": lambda x, s: np.maximum(x, 0.0),
    "tanh": lambda x, s: np.tanh(x),
    "sigmoid": lambda x, s: 1.0 / (1.0 + np.exp(-x)),
    "leaky_relu": lambda x, s: np.where(x >= 0, x, s * x),
}


def linear(t, prefix, name, x):
    w, b = t[f"{prefix}.{name}.weight"], t[f"{prefix}.{name}.bias"]
    assert w.dtype == np.float32 and w.ndim == 2 and b.shape == (w.shape[0],)
    return x @ w.T + b


def mlp(t, prefix, arch, x):
    slope = arch.get("negative_slope", 0.0)
    layers = arch["linear"]
    for i, name in enumerate(layers):
        x = linear(t, prefix, name, x)
        act = arch["output_activation"] if i == len(layers) - 1 else arch["activation"]
        x = ACT[act](x, slope)
    return x


def forward(t, prefix, arch, x):
    """The network's output as hirl's Exportable::infer defines it."""
    kind = arch["kind"]
    if kind == "mlp":
        return mlp(t, prefix, arch, x)
    if kind == "dueling_q":
        f = mlp(t, prefix, arch["trunk"], x)
        v = linear(t, prefix, "value", f)
        a = linear(t, prefix, "advantage", f)
        return v + a - a.mean(axis=1, keepdims=True)
    if kind == "squashed_gaussian_actor":
        f = mlp(t, prefix, arch["trunk"], x)
        return np.tanh(linear(t, prefix, "mean", f))
    if kind == "twin_q":
        q1 = mlp(t, prefix, arch["q1"], x)
        q2 = mlp(t, prefix, arch["q2"], x)
        return np.concatenate([q1, q2], axis=1)
    if kind == "shared_actor_critic":
        f = x if arch["trunk"] is None else mlp(t, prefix, arch["trunk"], x)
        out = mlp(t, prefix, arch["actor"], f)
        # A Gaussian mean through tanh is in [-1, 1] units (the env gets it
        # mapped onto the action bounds).
        if arch.get("mean") == "tanh":
            out = np.tanh(out)
        return np.concatenate([out, mlp(t, prefix, arch["critic"], f)], axis=1)
    raise ValueError(f"unknown network kind {kind}")


def normalise(meta, obs):
    stats = json.loads(meta["obs_normalization"])
    cfg = stats["config"]
    if not cfg["norm_obs"]:
        return obs
    mean = np.array([float(m) for m in stats["obs_rms"]["mean"]])
    var = np.array([float(v) for v in stats["obs_rms"]["var"]])
    z = (obs.astype(np.float64) - mean) / np.sqrt(var + float(cfg["epsilon"]))
    clip = float(cfg["clip_obs"])
    return np.clip(z, -clip, clip).astype(np.float32)


def main(path, cases_path):
    with safe_open(path, framework="np") as f:
        meta = f.metadata()
        t = {k: f.get_tensor(k) for k in f.keys()}
    assert meta["format"] == "hirl-networks/1", meta.get("format")
    nets = json.loads(meta["networks"])
    with open(cases_path) as f:
        cases = json.load(f)
    obs = normalise(meta, np.array(cases["obs"], dtype=np.float32))
    worst = 0.0
    for name, expected in cases["expected"].items():
        x = obs
        if nets[name]["kind"] == "twin_q":
            x = np.concatenate([obs, np.array(cases["actions"], dtype=np.float32)], axis=1)
        got = forward(t, name, nets[name], x)
        want = np.array(expected, dtype=np.float32).reshape(got.shape)
        err = np.abs(got - want).max()
        assert np.allclose(got, want, rtol=1e-5, atol=1e-5), (
            f"{name}: NumPy {got[:2]} vs hirl {want[:2]} (max error {err})"
        )
        worst = max(worst, float(err))
    print(
        f"ok: {len(cases['expected'])} networks of {path} ({', '.join(cases['expected'])}) "
        f"match hirl on {len(obs)} observations (max abs error {worst:.2e})"
    )


if __name__ == "__main__":
    main(*sys.argv[1:3])

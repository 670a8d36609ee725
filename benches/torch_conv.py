"""torch's nn.Conv2d + ReLU on the shapes of `cargo bench --bench nn -- conv`
(SB3's NatureCNN, XuanCe's AC_CNN_Atari and its CarRacing encoder), for a side-by-side figure measured
on the same machine one after the other. Default torch threads (all cores,
as a user runs it), CPU, fp32, NCHW. Prints one line per case: name,
forward ms, forward+backward ms (medians over --runs timings of --iters
calls each), and GFLOP/s counted as the Rust bench counts them (the first
layer computes no input gradient);
then the whole Atari encoder and head (`cargo bench --bench nn -- encoder`).

    python benches/torch_conv.py [--runs 5] [--iters 20]
"""

import argparse
import statistics
import time

import torch

# (name, batch, (C, H, W), [(filters, kernel, stride, padding), ...])
NETS = [
    ("atari", 256, (4, 84, 84), [(32, 8, 4, 0), (64, 4, 2, 0), (64, 3, 1, 0)]),
    ("atari_xuance", 256, (4, 84, 84), [(32, 8, 4, 2), (64, 4, 2, 1), (64, 3, 1, 1)]),
    ("carracing", 32, (3, 96, 96), [(16, 8, 4, 2), (16, 4, 2, 1), (32, 3, 1, 1)]),
]


def timed(fn, iters, runs):
    fn()  # warm-up
    out = []
    for _ in range(runs):
        t = time.perf_counter()
        for _ in range(iters):
            fn()
        out.append((time.perf_counter() - t) / iters)
    return statistics.median(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--iters", type=int, default=20)
    a = p.parse_args()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads")
    for net, batch, (c, h, w), layers in NETS:
        for i, (f, k, s, pad) in enumerate(layers):
            conv = torch.nn.Conv2d(c, f, k, s, pad)
            first = i == 0
            x = torch.full((batch, c, h, w), 0.5, requires_grad=not first)
            with torch.no_grad():
                ho, wo = conv(x).shape[2:]
            macs = batch * ho * wo * f * k * k * c

            def fwd():
                with torch.no_grad():
                    torch.relu(conv(x))

            def fwd_bwd():
                conv.zero_grad(set_to_none=True)
                torch.relu(conv(x)).sum().backward()

            tf, tb = timed(fwd, a.iters, a.runs), timed(fwd_bwd, a.iters, a.runs)
            passes = 4 if first else 6
            print(
                f"torch conv {net}_l{i + 1}_b{batch} forward {tf * 1e3:.3f} ms "
                f"({2 * macs / tf / 1e9:.1f} GFLOP/s) forward_backward {tb * 1e3:.3f} ms "
                f"({passes * macs / tb / 1e9:.1f} GFLOP/s)"
            )
            c, h, w = f, ho, wo
    # The whole Atari encoder and head at batch 256, as `cargo bench --bench
    # nn -- encoder` runs it: input / 255, the three convs, fc 512, a 10-wide
    # output, loss = sum.
    torch.manual_seed(0)
    x = torch.randint(0, 255, (256, 4, 84, 84)).float()
    for name, pads in (("nature", (0, 0, 0)), ("xuance", (2, 1, 1))):
        convs = []
        c = 4
        for (f, k, s), p in zip(((32, 8, 4), (64, 4, 2), (64, 3, 1)), pads):
            convs += [torch.nn.Conv2d(c, f, k, s, p), torch.nn.ReLU()]
            c = f
        enc = torch.nn.Sequential(*convs, torch.nn.Flatten())
        with torch.no_grad():
            feats = enc(x[:1]).shape[1]
        net = torch.nn.Sequential(enc, torch.nn.Linear(feats, 512), torch.nn.ReLU(),
                                  torch.nn.Linear(512, 10))

        def fwd_bwd():
            net.zero_grad(set_to_none=True)
            net(x / 255.0).sum().backward()

        tb = timed(fwd_bwd, max(1, a.iters // 4), a.runs)
        print(f"torch encoder atari_{name}_b256 forward_backward {tb * 1e3:.1f} ms")


if __name__ == "__main__":
    main()

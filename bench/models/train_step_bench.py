"""Times one training step (forward, the training losses, backward, Adam) per network configuration.

  PYTHONPATH=models /usr/bin/python3 bench/models/train_step_bench.py [--batch-size 8] [--steps 5]
      [--configs compact,paper] [--threads 0]

The step is train.py's: `train.losses` on a batch of the real shapes (Level-1 and Level-2 240 x 240, the
instruction encoding, G2 points; random contents, which do not change the cost of a dense network), then
backward and an Adam update. fp32 always; bf16 autocast too where the CPU has AVX-512 BF16 or AMX (the
same check train.py uses). Prints one row per configuration and precision: the median step time over
--steps steps after one warm-up step, samples per second, and the hours one epoch of 51 200 samples (the
shipped dataset's training split) takes at that rate.
"""
import argparse
import contextlib
import statistics
import sys
import time
import types

import numpy as np
import torch

from pace_models import encoding, networks, train

EPOCH_SAMPLES = 51_200


def synthetic_batch(batch_size, rng):
    grid = networks.GRID
    return {
        "level1": rng.integers(-1, 2, size=(batch_size, grid, grid), dtype=np.int8),
        "level2": rng.integers(-1, 2, size=(batch_size, grid, grid), dtype=np.int8),
        "instructions": np.stack([np.array([[1, 3, 2], [0, 0, 0], [0, 0, 0]])] * batch_size),
        "subgoal_l2": rng.uniform(-10.0, 10.0, size=(batch_size, 2)).astype(np.float32),
    }


def time_steps(cfg, batch, steps, autocast):
    model = networks.Forecaster(cfg)
    opt = torch.optim.Adam(model.parameters(), lr=3e-4)
    args = types.SimpleNamespace(cond_dropout=0.1, subgoal_loss="mse", subgoal_weight=1000.0,
                                 class_weights=train.CLASS_WEIGHTS, known_cell_weight=1.0)
    gen = torch.Generator().manual_seed(0)
    device = torch.device("cpu")
    times = []
    for i in range(steps + 1):
        t = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        total, _, _ = train.losses(model, batch, device, cfg, args, gen, autocast)
        total.backward()
        opt.step()
        if i > 0:  # the first step allocates and warms up
            times.append(time.perf_counter() - t)
    return statistics.median(times)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--steps", type=int, default=5)
    p.add_argument("--configs", default="compact,paper")
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: all cores)")
    a = p.parse_args(argv)
    if a.threads > 0:
        torch.set_num_threads(a.threads)
    rng = np.random.default_rng(0)
    batch = synthetic_batch(a.batch_size, rng)
    precisions = [("fp32", contextlib.nullcontext)]
    if train.bf16_supported(torch.device("cpu")):
        precisions.append(("bf16 autocast", lambda: torch.autocast("cpu", dtype=torch.bfloat16)))
    else:
        print("(this CPU has neither AVX-512 BF16 nor AMX: bf16 autocast is not timed)")
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch {a.batch_size}, "
          f"median of {a.steps} steps after one warm-up step")
    print("\n| config | GMAC forward, both networks | precision | step s | samples/s | one epoch (51 200 samples) h |")
    print("|---|---|---|---|---|---|")
    for name in a.configs.split(","):
        cfg = networks.CONFIGS[name]
        macs = networks.count_macs(networks.Forecaster(cfg)) / 1e9
        for label, autocast in precisions:
            step = time_steps(cfg, batch, a.steps, autocast)
            rate = a.batch_size / step
            print(f"| {name} | {macs:.2f} | {label} | {step:.2f} | {rate:.2f} | {EPOCH_SAMPLES / rate / 3600:.1f} |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()

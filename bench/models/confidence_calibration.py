"""How far the forecaster's per-cell confidence can be trusted: a calibration table of the predicted-free
cells of the forecast region (cells Level-1 leaves unknown), from the exported TorchScript the service runs.

  PYTHONPATH=models /usr/bin/python3 bench/models/confidence_calibration.py --model models/weights/compact \
      --data DATA [--split test] [--samples 200] [--threads 2]

For each confidence bin: the predicted-free cells in it, the share that is free in the ground-truth
Level-2, the share that is occupied, and the share within --near-m (0.3 m, the robot's radius) of a
ground-truth occupied cell (free cells a robot's body would still hit). Then, for each threshold, what a
planner keeps if it trusts only predicted-free cells at or above it: the share of the predicted-free area,
of the truly free forecast region and of the wall-adjacent mistakes. Samples are evenly spaced over the
split, as pace-eval-forecast takes them.
"""
import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "models"))

from pace_models import dataset, encoding, eval_forecast  # noqa: E402

BINS = (0.0, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99, 1.0001)
THRESHOLDS = (0.0, 0.6, 0.8, 0.9, 0.95, 0.99)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True, help="an export directory (forecaster.ts)")
    ap.add_argument("--data", required=True)
    ap.add_argument("--split", default="test")
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--near-m", type=float, default=0.3)
    ap.add_argument("--threads", type=int, default=0)
    args = ap.parse_args(argv)
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    graph = torch.jit.load(os.path.join(args.model, "forecaster.ts"))
    split = dataset.Split(args.data, args.split)
    idx = split.evenly_spaced(args.samples)
    nb = len(BINS) - 1
    counts = np.zeros((nb, 3))  # per bin: predicted free, truly free, truly occupied
    near = np.zeros(nb)
    free_region = 0  # truly free cells of the forecast region
    radius_cells = args.near_m / dataset.RESOLUTION_M
    with torch.no_grad():
        for s in range(0, len(idx), args.batch_size):
            b = split.batch(idx[s:s + args.batch_size])
            enc = torch.from_numpy(encoding.encode_batch(b["instructions"]))
            level2, confidence, _ = graph(torch.from_numpy(b["level1"].astype(np.int8)), enc)
            level2, confidence = level2.numpy(), confidence.numpy()
            for j in range(len(level2)):
                region = b["level1"][j] == -1
                truth = b["level2"][j]
                pred_free = region & (level2[j] == 0)
                close = eval_forecast.near_mask(truth == 1, radius_cells)
                free_region += int(np.sum(region & (truth == 0)))
                which = np.digitize(confidence[j][pred_free], BINS) - 1
                t = truth[pred_free]
                c = close[pred_free]
                for k in range(nb):
                    m = which == k
                    counts[k] += (m.sum(), np.sum(m & (t == 0)), np.sum(m & (t == 1)))
                    near[k] += np.sum(m & c)
    print(f"{args.model} on {len(idx)} {args.split} samples of {args.data}: predicted-free cells of the "
          f"forecast region\n")
    print("| confidence | cells | share | truly free | truly occupied | within %.1f m of a wall |" % args.near_m)
    print("|---|---|---|---|---|---|")
    total = counts[:, 0].sum()
    for k in range(nb):
        n = counts[k, 0]
        if n == 0:
            continue
        hi = min(BINS[k + 1], 1.0)
        print(f"| {BINS[k]:.2f}-{hi:.2f} | {int(n)} | {n / total:.3f} | {counts[k, 1] / n:.3f} | "
              f"{counts[k, 2] / n:.3f} | {near[k] / n:.3f} |")
    print("\n| trust predicted free at confidence >= | predicted-free area kept | truly free region covered | "
          "wall-adjacent mistakes kept | truly occupied kept |")
    print("|---|---|---|---|---|")
    for th in THRESHOLDS:
        ks = [k for k in range(nb) if BINS[k] >= th - 1e-9]
        kept = counts[ks, 0].sum()
        print(f"| {th:.2f} | {kept / total:.3f} | {counts[ks, 1].sum() / max(free_region, 1):.3f} | "
              f"{near[ks].sum() / max(near.sum(), 1):.3f} | {counts[ks, 2].sum() / max(counts[:, 2].sum(), 1):.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

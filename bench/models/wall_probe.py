#!/usr/bin/env python3
"""Where the map network's walls stand: forecast-region IoU under an occupied-logit bias, with and without a
one-cell tolerance, and the mean occupied probability on true walls against true free cells.

  PYTHONPATH=models /usr/bin/python3 bench/models/wall_probe.py --checkpoint WEIGHTS --data DATA \
      [--split val] [--samples 256] [--threads 2]

The records are --samples evenly spaced over the split (for val, the fixed subset of train.py's learning
curves). The forecast region is the cells Level-1 leaves unknown; IoU is summed over the records, with
pace-eval-forecast's per-class counts (eval_forecast.class_inter_union). For each bias b the occupied logit is raised by b before the argmax: b > 0 asks
whether walls are in the network's probabilities but lose the argmax. "Occupied IoU within 1 cell": a
predicted wall cell counts as a hit when a true wall is within one cell (4-neighbourhood, eval_forecast.near_mask), and a true wall
as found when a predicted one is; intersection = the smaller of the two hit counts, union = predicted +
true - intersection. It says whether the walls are there but one cell off.
"""
import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "models"))
from pace_models import dataset, eval_forecast, export, networks, train  # noqa: E402

BIASES = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)


class Probe:
    def __init__(self, biases=BIASES):
        self.biases = biases
        self.inter = np.zeros((len(biases), 3))
        self.union = np.zeros((len(biases), 3))
        self.tol_inter = np.zeros(len(biases))
        self.tol_union = np.zeros(len(biases))
        self.p_wall, self.p_free = [], []

    def add(self, logits, truth, level1):
        """logits (3, H, W) float, truth and level1 (H, W) with values -1/0/1."""
        region = level1 == -1
        for i, bias in enumerate(self.biases):
            lg = logits.copy()
            lg[2] += bias
            pred = lg.argmax(0) - 1
            inter, union = eval_forecast.class_inter_union(pred, truth, region)
            self.inter[i] += inter
            self.union[i] += union
            p, t = (pred == 1) & region, (truth == 1) & region
            hit = min(np.sum(p & eval_forecast.near_mask(t, 1)), np.sum(t & eval_forecast.near_mask(p, 1)))
            self.tol_inter[i] += hit
            self.tol_union[i] += np.sum(p) + np.sum(t) - hit
        prob = torch.softmax(torch.from_numpy(logits), 0).numpy()[2]
        wall, free = (truth == 1) & region, (truth == 0) & region
        if wall.any():
            self.p_wall.append(float(prob[wall].mean()))
        if free.any():
            self.p_free.append(float(prob[free].mean()))

    def table(self):
        iou = self.inter / np.maximum(self.union, 1)
        tol = self.tol_inter / np.maximum(self.tol_union, 1)
        rows = ["| occupied-logit bias | unknown IoU | free IoU | occupied IoU | occupied IoU within 1 cell |",
                "|---|---|---|---|---|"]
        for i, b in enumerate(self.biases):
            rows.append(f"| {b:+.1f} | {iou[i, 0]:.3f} | {iou[i, 1]:.3f} | {iou[i, 2]:.4f} | {tol[i]:.4f} |")
        rows.append("")
        rows.append(f"mean occupied probability: {np.mean(self.p_wall):.3f} on true wall cells, "
                    f"{np.mean(self.p_free):.3f} on true free cells (forecast region, mean over records)")
        return "\n".join(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True, help="weights.pt, last.pt or recalibrated.pt")
    ap.add_argument("--data", required=True, help="pace-datagen output directory")
    ap.add_argument("--split", default="val", choices=["train", "val", "test"])
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--threads", type=int, default=0)
    args = ap.parse_args(argv)
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    model, _, _ = export.load_model(args.checkpoint)
    split = dataset.Split(args.data, args.split)
    idx = split.evenly_spaced(args.samples)
    probe = Probe()
    with torch.no_grad():
        for s in range(0, len(idx), args.batch_size):
            b = split.batch(idx[s:s + args.batch_size])
            level1, _, enc = train.to_tensors(b, "cpu")
            logits, _ = model(networks.one_hot_grid(level1), enc)
            logits = logits.float().numpy()
            for j in range(len(logits)):
                probe.add(logits[j], b["level2"][j], b["level1"][j])
    print(f"{os.path.basename(args.checkpoint)} on {len(idx)} {args.split} records\n")
    print(probe.table())
    return 0


if __name__ == "__main__":
    sys.exit(main())

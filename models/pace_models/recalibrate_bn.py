"""Re-estimates a trained forecaster's BatchNorm statistics on training data ("precise BatchNorm").

  /usr/bin/python3 -m pace_models.recalibrate_bn --checkpoint models/weights/compact/weights.pt \
      --data DATA --out RUN/recalibrated.pt [--samples 2048] [--batch-size 16] [--val-samples 256]

Training keeps each BatchNorm layer's running mean and variance as an exponential average with momentum 0.1
over batches of 8: the statistics the exported network uses are those of the last few dozen training
samples, not of the data. This tool replaces them with the average over --samples training records:
each BatchNorm layer's momentum is set to None (PyTorch then keeps the cumulative mean of the batch
statistics), its statistics are reset, and the model runs forward without gradients. The weights do not
change; only the 38 pairs of running statistics (compact) do.

The two networks are done in order. The map network first, with the subgoal network in eval mode; then the
subgoal network, whose input is the map network's class probabilities, with the map network in eval mode
and its new statistics, so the subgoal network's statistics are those of the inputs it gets when serving.
Records are drawn without replacement from the training split by --seed; --cond-dropout of them (10%, as in
training) get the null instruction, so the statistics cover the mix the network was trained on.

With --val-samples the validation metrics (train.evaluate, the fixed subset of learning curves) are printed
before and after and stored in the output. The output is a checkpoint the export takes
(`export.py --checkpoint OUT`): weights, config, the source's training arguments and this tool's settings.
"""
import argparse
import contextlib
import json
import os
import sys
import time

import numpy as np
import torch
import torch.nn as nn

from . import dataset, export, networks, subgoal, train


def batchnorm_layers(module):
    return [m for m in module.modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)]


@torch.no_grad()
def recalibrate(model, stages, batches):
    """Recomputes BatchNorm statistics stage by stage.

    stages: sub-modules of model, in order; batches: a callable returning an iterable of (inputs...) tuples
    for model(*inputs), called once per stage. For each stage only its BatchNorm layers are in train mode
    (momentum None: running statistics = the mean over the batches of each batch's mean and unbiased
    variance); everything else runs in eval mode, earlier stages with their new statistics. Returns the
    number of batches per stage. The model is left in eval mode with its original momenta.
    """
    model.eval()
    counts = []
    for stage in stages:
        layers = batchnorm_layers(stage)
        momenta = [m.momentum for m in layers]
        for m in layers:
            m.reset_running_stats()
            m.momentum = None
            m.train()
        n = 0
        for inputs in batches():
            model(*inputs)
            n += 1
        for m, mom in zip(layers, momenta):
            m.momentum = mom
            m.eval()
        counts.append(n)
    return counts


def training_batches(split, indices, batch_size, cond_dropout, seed, device):
    """(one-hot Level-1, encoding) batches of the given records; the null instruction for cond_dropout of
    them, drawn from a generator seeded by seed (the same records get it in every stage)."""
    def gen():
        g = torch.Generator().manual_seed(seed)
        for s in range(0, len(indices), batch_size):
            b = split.batch(indices[s:s + batch_size])
            level1, _, enc = train.to_tensors(b, device)
            yield networks.one_hot_grid(level1), train.drop_instructions(enc, cond_dropout, g)
    return gen


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True, help="weights.pt, best.pt, last.pt or checkpoint.pt")
    ap.add_argument("--data", required=True, help="pace-datagen output directory (its train split is used)")
    ap.add_argument("--out", required=True, help="the recalibrated checkpoint to write")
    ap.add_argument("--samples", type=int, default=2048, help="training records to average over")
    ap.add_argument("--batch-size", type=int, default=16)
    ap.add_argument("--cond-dropout", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--val-samples", type=int, default=256, help="validation subset for before/after (0: none)")
    ap.add_argument("--threads", type=int, default=0)
    args = ap.parse_args(argv)
    if args.samples < args.batch_size or args.batch_size < 2:
        ap.error("--samples must be at least --batch-size, and --batch-size at least 2")
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    device = torch.device("cpu")

    model, cfg, ck = export.load_model(args.checkpoint)
    run_args = export._run_args(args.checkpoint, ck)
    loss = run_args.get("subgoal_loss") or "mse"
    split = dataset.Split(args.data, "train")
    if args.samples > len(split):
        ap.error(f"--samples {args.samples}: the training split has {len(split)} records")
    idx = np.sort(np.random.default_rng(args.seed).choice(len(split), args.samples, replace=False))

    eval_args = argparse.Namespace(batch_size=8, subgoal_loss=loss, cond_dropout=0.0, soft_argmax_radius=1.0,
                                   subgoal_weight=run_args.get("subgoal_weight") or subgoal.DEFAULT_WEIGHTS[loss],
                                   class_weights=run_args.get("class_weights") or train.CLASS_WEIGHTS,
                                   known_cell_weight=run_args.get("known_cell_weight") or 1.0)
    before = after = None
    if args.val_samples > 0:
        val = dataset.Split(args.data, "val")
        before = train.evaluate(model, val, device, cfg, eval_args, contextlib.nullcontext, args.val_samples)
        model.eval()
        print("before", json.dumps({k: round(v, 4) for k, v in before.items()}), flush=True)
    t0 = time.time()
    counts = recalibrate(model, [model.map_net, model.subgoal_net],
                         training_batches(split, idx, args.batch_size, args.cond_dropout, args.seed, device))
    print(f"recalibrated {len(batchnorm_layers(model))} BatchNorm layers on {args.samples} records "
          f"({counts} batches) in {time.time() - t0:.0f} s", flush=True)
    if args.val_samples > 0:
        after = train.evaluate(model, val, device, cfg, eval_args, contextlib.nullcontext, args.val_samples)
        model.eval()
        print("after", json.dumps({k: round(v, 4) for k, v in after.items()}), flush=True)

    out = {"model": model.state_dict(), "config": cfg.to_json(), "args": run_args, "state": ck.get("state", {}),
           "metrics": after or ck.get("metrics", {}),
           "bn_recalibration": {"source": os.path.basename(args.checkpoint), "samples": args.samples,
                                "batch_size": args.batch_size, "cond_dropout": args.cond_dropout,
                                "seed": args.seed, "data_manifest_sha256": dataset.manifest_hash(args.data),
                                "validation_before": before, "validation_after": after}}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = args.out + ".tmp"
    torch.save(out, tmp)
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

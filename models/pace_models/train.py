"""Trains the forecaster (map + subgoal U-Nets, jointly) on pace-datagen shards.

  /usr/bin/python3 -m pace_models.train --data DATA --out RUN [--config compact] [--epochs 6]

Losses (paper section IV): map = class-weighted cross-entropy (unknown 1, free 2, occupied 5) + multiclass
soft Dice; subgoal = MSE between sigmoid(heatmap logits) and a Gaussian at G2, scaled by
--subgoal-weight (the Gaussian covers ~0.3% of the grid, so the raw MSE is ~1e-3 of the map loss).
Instruction dropout: the encoding is zeroed for --cond-dropout (10%) of samples, classifier-free guidance
style, so the null embedding is a trained "no instruction" input.
Adam at 1e-4; bf16 autocast on CPU where supported (--bf16 auto); CUDA when present, no code change.

Resume is exact: the epoch's sample order is a function of (seed, epoch), the dropout mask and any other
per-step randomness a function of (seed, step), and checkpoints hold model, optimiser, step and position.
Run again with the same --out to resume. Metrics go to RUN/metrics.csv, one row per epoch.
"""
import argparse
import contextlib
import csv
import json
import math
import os
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

from . import dataset, encoding, networks

CLASS_WEIGHTS = (1.0, 2.0, 5.0)  # unknown, free, occupied (paper: weights 5 occupied, 2 free)


def pick_device(name):
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def bf16_supported(device):
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported()
    # AMX / AVX-512 BF16 make CPU autocast fast; without them it is slower than fp32.
    try:
        flags = open("/proc/cpuinfo").read()
    except OSError:
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


def to_tensors(batch, device):
    level1 = torch.from_numpy(batch["level1"].astype(np.int64)).to(device)
    level2 = torch.from_numpy(batch["level2"].astype(np.int64)).to(device)
    enc = torch.from_numpy(encoding.encode_batch(batch["instructions"])).to(device)
    return level1, level2, enc


def dice_loss(logits, target_idx, eps=1.0):
    probs = torch.softmax(logits.float(), dim=1)
    onehot = F.one_hot(target_idx, networks.NUM_CLASSES).permute(0, 3, 1, 2).float()
    inter = (probs * onehot).sum(dim=(0, 2, 3))
    denom = probs.sum(dim=(0, 2, 3)) + onehot.sum(dim=(0, 2, 3))
    return 1.0 - ((2 * inter + eps) / (denom + eps)).mean()


def losses(model, batch, device, cfg, args, generator, autocast):
    level1, level2, enc = to_tensors(batch, device)
    if args.cond_dropout > 0:
        keep = (torch.rand(enc.shape[0], generator=generator) >= args.cond_dropout).float().to(device)
        enc = enc * keep[:, None]
    target_idx = level2 + 1
    heat_target = torch.from_numpy(
        dataset.gaussian_heatmaps(batch["subgoal_l2"], cfg.heatmap_sigma_cells)).to(device)
    with autocast():
        map_logits, heat_logits = model(networks.one_hot_grid(level1), enc)
    weights = torch.tensor(CLASS_WEIGHTS, device=device)
    ce = F.cross_entropy(map_logits.float(), target_idx, weight=weights)
    dice = dice_loss(map_logits, target_idx)
    mse = F.mse_loss(torch.sigmoid(heat_logits.float()), heat_target)
    total = ce + dice + args.subgoal_weight * mse
    return total, {"ce": ce.item(), "dice": dice.item(), "mse": mse.item(), "loss": total.item()}, \
        (map_logits, heat_logits, level1, level2)


@torch.no_grad()
def evaluate(model, split, device, cfg, args, autocast, max_samples):
    """Validation loss, forecast-region free IoU and subgoal error (median metres) on up to max_samples."""
    model.eval()
    n = min(len(split), max_samples)
    idx = np.linspace(0, len(split) - 1, n).astype(np.int64)
    totals, inter, union, errors = [], 0, 0, []
    gen = torch.Generator().manual_seed(0)
    eval_args = argparse.Namespace(**{**vars(args), "cond_dropout": 0.0})
    for s in range(0, n, args.batch_size):
        batch = split.batch(idx[s:s + args.batch_size])
        loss, parts, (map_logits, heat_logits, level1, level2) = losses(
            model, batch, device, cfg, eval_args, gen, autocast)
        totals.append(parts["loss"])
        pred = map_logits.argmax(dim=1) - 1
        region = level1 == -1
        p_free = (pred == 0) & region
        t_free = (level2 == 0) & region
        inter += (p_free & t_free).sum().item()
        union += (p_free | t_free).sum().item()
        heat = torch.sigmoid(heat_logits.float()).cpu().numpy()
        for h, g in zip(heat, batch["subgoal_l2"]):
            p, _ = dataset.heatmap_peak_m(h)
            errors.append(float(np.linalg.norm(p - g)))
    model.train()
    return {"val_loss": float(np.mean(totals)), "val_free_iou_forecast": inter / max(union, 1),
            "val_subgoal_err_median_m": float(np.median(errors)),
            "val_subgoal_within_1m": float(np.mean(np.array(errors) < 1.0))}


def save_checkpoint(path, model, opt, state, cfg, args):
    tmp = path + ".tmp"
    torch.save({"model": model.state_dict(), "optimizer": opt.state_dict(), "state": state,
                "config": cfg.to_json(), "args": vars(args)}, tmp)
    os.replace(tmp, path)  # atomic: an interrupted save never corrupts the last good checkpoint


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="pace-datagen output directory")
    ap.add_argument("--out", required=True, help="run directory (checkpoints, metrics.csv); resumed if present")
    ap.add_argument("--config", default="compact", choices=sorted(networks.CONFIGS))
    ap.add_argument("--epochs", type=int, default=6)
    ap.add_argument("--max-steps", type=int, default=0, help="stop after this many steps in total (0 = no limit)")
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--cond-dropout", type=float, default=0.1)
    ap.add_argument("--subgoal-weight", type=float, default=1000.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0, help="torch intra-op threads (0 = all cores)")
    ap.add_argument("--device", default="auto")
    ap.add_argument("--bf16", default="auto", choices=["auto", "on", "off"])
    ap.add_argument("--checkpoint-every", type=int, default=200, help="steps between checkpoints")
    ap.add_argument("--val-samples", type=int, default=256)
    ap.add_argument("--log-every", type=int, default=20)
    ap.add_argument("--step-log", default=None, help="append 'step,loss' per step to this CSV (tests, plots)")
    args = ap.parse_args(argv)

    if args.threads > 0:
        torch.set_num_threads(args.threads)
    device = pick_device(args.device)
    use_bf16 = args.bf16 == "on" or (args.bf16 == "auto" and bf16_supported(device))
    if use_bf16:
        def autocast():
            return torch.autocast(device_type=device.type, dtype=torch.bfloat16)
    else:
        autocast = contextlib.nullcontext

    os.makedirs(args.out, exist_ok=True)
    cfg = networks.CONFIGS[args.config]
    train = dataset.Split(args.data, "train")
    val = dataset.Split(args.data, "val")
    torch.manual_seed(args.seed)
    model = networks.Forecaster(cfg).to(device)
    with torch.no_grad():  # start the heatmap near 0 (sigmoid(-4) = 0.018), not 0.5 everywhere
        model.subgoal_net.output_conv().bias.fill_(-4.0)
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)

    ckpt_path = os.path.join(args.out, "checkpoint.pt")
    state = {"step": 0, "epoch": 0, "pos": 0, "best_val": math.inf}
    if os.path.exists(ckpt_path):
        ck = torch.load(ckpt_path, map_location=device)
        if ck["config"] != cfg.to_json():
            sys.exit(f"{ckpt_path} was trained with config {ck['config']}, not {cfg.to_json()}")
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["optimizer"])
        state = ck["state"]
        print(f"resumed at step {state['step']} (epoch {state['epoch']}, position {state['pos']})", flush=True)
    with open(os.path.join(args.out, "run.json"), "w") as f:
        json.dump({"args": vars(args), "config": cfg.to_json(), "data_manifest_sha256": dataset.manifest_hash(args.data),
                   "train_samples": len(train), "val_samples": len(val), "bf16": use_bf16, "device": str(device),
                   "torch": torch.__version__, "threads": torch.get_num_threads()}, f, indent=2)

    metrics_path = os.path.join(args.out, "metrics.csv")
    steps_per_epoch = len(train) // args.batch_size
    total_steps = steps_per_epoch * args.epochs
    if args.max_steps:
        total_steps = min(total_steps, args.max_steps)
    model.train()
    t0, done_since = time.time(), 0
    running = {}
    while state["step"] < total_steps and state["epoch"] < args.epochs:
        perm = np.random.default_rng([args.seed, state["epoch"]]).permutation(len(train))
        while state["pos"] + args.batch_size <= len(perm) and state["step"] < total_steps:
            idx = np.sort(perm[state["pos"]:state["pos"] + args.batch_size])
            gen = torch.Generator().manual_seed(args.seed * 1_000_003 + state["step"])
            loss, parts, _ = losses(model, train.batch(idx), device, cfg, args, gen, autocast)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            state["step"] += 1
            state["pos"] += args.batch_size
            if args.step_log:
                with open(args.step_log, "a") as f:
                    f.write(f"{state['step']},{parts['loss']:.6f}\n")
            done_since += 1
            for k, v in parts.items():
                running[k] = 0.9 * running.get(k, v) + 0.1 * v
            if state["step"] % args.log_every == 0:
                rate = done_since * args.batch_size / (time.time() - t0)
                eta = (total_steps - state["step"]) * args.batch_size / max(rate, 1e-9)
                print(f"step {state['step']}/{total_steps} epoch {state['epoch']} loss {running['loss']:.4f} "
                      f"(ce {running['ce']:.3f} dice {running['dice']:.3f} mse {running['mse']:.5f}) "
                      f"{rate:.1f} samples/s ETA {eta / 60:.1f} min", flush=True)
            if state["step"] % args.checkpoint_every == 0:
                save_checkpoint(ckpt_path, model, opt, state, cfg, args)
        if state["pos"] + args.batch_size > len(perm):
            m = evaluate(model, val, device, cfg, args, autocast, args.val_samples)
            row = {"epoch": state["epoch"], "step": state["step"], **{k: round(v, 6) for k, v in running.items()}, **m}
            new = not os.path.exists(metrics_path)
            with open(metrics_path, "a", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(row))
                if new:
                    w.writeheader()
                w.writerow(row)
            print("epoch", json.dumps(row), flush=True)
            if m["val_loss"] < state["best_val"]:
                state["best_val"] = m["val_loss"]
                torch.save({"model": model.state_dict(), "config": cfg.to_json(), "metrics": m, "state": state,
                            "args": vars(args)}, os.path.join(args.out, "best.pt"))
            state["epoch"] += 1
            state["pos"] = 0
        save_checkpoint(ckpt_path, model, opt, state, cfg, args)
    # The final weights, whatever the validation said, for short runs and the tests.
    torch.save({"model": model.state_dict(), "config": cfg.to_json(), "state": state, "args": vars(args)},
               os.path.join(args.out, "last.pt"))
    print(f"done: {state['step']} steps", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

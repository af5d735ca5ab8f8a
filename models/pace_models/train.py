"""Trains the forecaster (map + subgoal U-Nets, jointly) on pace-datagen shards.

  /usr/bin/python3 -m pace_models.train --data DATA --out RUN [--config compact] [--epochs 6]

Losses (paper section IV): map = class-weighted cross-entropy (unknown 1, free 2, occupied 5; --class-weights)
+ multiclass soft Dice, every cell weighted 1, or, with --known-cell-weight w < 1, the cells Level-1 already
knows weighted w and the forecast region 1 (map_losses); subgoal = --subgoal-loss against a Gaussian at G2 (subgoal.py): mse (the paper's: MSE between
sigmoid(heatmap logits) and the Gaussian), spatial-ce (spatial softmax cross-entropy against the normalised
Gaussian) or focal (CenterNet's penalty-reduced focal loss, alpha 2, beta 4), scaled by --subgoal-weight
(default per loss: 1000 for mse, whose raw value is ~1e-3 of the map loss since the Gaussian covers ~0.3% of
the grid; 1 for the others).
Mirror augmentation (augment.py): each training sample is mirrored across the robot's x axis (y -> -y: grid
rows flip, G1/G2 negate y, left and right swap in the instructions) with probability --mirror (0.5; 0 off).
Instruction dropout: the encoding is zeroed for --cond-dropout (10%) of samples, classifier-free guidance
style, so the null embedding is a trained "no instruction" input.
Adam at 1e-4; bf16 autocast on CPU where supported (--bf16 auto); CUDA when present, no code change.

Resume is exact: the epoch's sample order is a function of (seed, epoch), the dropout mask and any other
per-step randomness a function of (seed, step), and checkpoints hold model, optimiser, step and position.
Run again with the same --out to resume. Metrics go to RUN/metrics.csv, one row per epoch, and learning
curves to RUN/curves.csv: every --eval-every steps (and at step 0 and the last step) the validation metrics
on a fixed subset of --val-samples validation records (forecast-region free and occupied IoU, G2 error
median and share within 1 m for the argmax and the soft-argmax-in-mode decodings); a resumed run drops rows
past its checkpoint and continues without repeating a step. `python3 -m pace_models.plot_curves RUN` draws
them.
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

from . import augment, dataset, encoding, eval_forecast, networks, subgoal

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


def dice_loss(logits, target_idx, eps=1.0, cell_weight=None):
    """Multiclass soft Dice over the batch, 1 - mean over classes of (2 I + eps) / (P + T + eps), I, P, T the
    sums of p * t, p and t; with cell_weight (B, H, W), each cell counts that much in all three sums."""
    probs = torch.softmax(logits.float(), dim=1)
    onehot = F.one_hot(target_idx, networks.NUM_CLASSES).permute(0, 3, 1, 2).float()
    w = 1.0 if cell_weight is None else cell_weight[:, None]
    inter = (w * probs * onehot).sum(dim=(0, 2, 3))
    denom = (w * probs).sum(dim=(0, 2, 3)) + (w * onehot).sum(dim=(0, 2, 3))
    return 1.0 - ((2 * inter + eps) / (denom + eps)).mean()


def map_losses(map_logits, target_idx, level1, class_weights=CLASS_WEIGHTS, known_cell_weight=1.0):
    """The map's (cross-entropy, Dice). Cross-entropy: per cell the class weight of its target times
    -log p(target), summed and divided by the sum of those class weights (torch's weighted mean). With
    known_cell_weight w < 1, a cell Level-1 already knows (level1 != -1) also counts w in that sum and in
    the Dice, and a forecast-region cell 1: the loss then spends itself on what the network must forecast,
    not on copying Level-1. w = 1 is exactly the unweighted loss."""
    weights = torch.tensor(class_weights, dtype=torch.float32, device=map_logits.device)
    logits = map_logits.float()
    if known_cell_weight == 1.0:
        return F.cross_entropy(logits, target_idx, weight=weights), dice_loss(map_logits, target_idx)
    cell = torch.where(level1 == -1, torch.ones((), device=logits.device),
                       torch.full((), float(known_cell_weight), device=logits.device))
    nll = F.cross_entropy(logits, target_idx, reduction="none")
    w = weights[target_idx] * cell
    return (w * nll).sum() / w.sum(), dice_loss(map_logits, target_idx, cell_weight=cell)


def subgoal_part_name(kind):
    """The subgoal loss's column in logs and metrics.csv ("mse" as before the option existed)."""
    return kind.replace("-", "_")


def drop_instructions(enc, p, generator):
    """Conditioning dropout: the null (all-zero) encoding for each sample with probability p, drawn from
    generator (one uniform per sample; nothing drawn when p is 0)."""
    if p <= 0:
        return enc
    keep = (torch.rand(enc.shape[0], generator=generator) >= p).float().to(enc.device)
    return enc * keep[:, None]


def losses(model, batch, device, cfg, args, generator, autocast):
    level1, level2, enc = to_tensors(batch, device)
    enc = drop_instructions(enc, args.cond_dropout, generator)
    target_idx = level2 + 1
    with autocast():
        map_logits, heat_logits = model(networks.one_hot_grid(level1), enc)
    ce, dice = map_losses(map_logits, target_idx, level1, args.class_weights, args.known_cell_weight)
    sub = subgoal.loss(args.subgoal_loss, heat_logits.float(), batch["subgoal_l2"], cfg.heatmap_sigma_cells)
    total = ce + dice + args.subgoal_weight * sub
    return total, {"ce": ce.item(), "dice": dice.item(), subgoal_part_name(args.subgoal_loss): sub.item(),
                   "loss": total.item()}, (map_logits, heat_logits, level1, level2)


def validation_indices(split, max_samples):
    """The fixed validation subset: max_samples records evenly spaced over the split, the same every time."""
    return split.evenly_spaced(max_samples)


@torch.no_grad()
def evaluate(model, split, device, cfg, args, autocast, max_samples):
    """Validation metrics on the fixed subset of up to max_samples records (validation_indices).

    IoU and subgoal error are eval_forecast.Accumulator's (the definitions pace-eval-forecast reports):
    forecast region = cells unknown in Level-1, IoU summed over the subset; G2 error in metres, decoded by
    argmax (as the runtime) and by soft-argmax inside the mode (subgoal.decode).
    """
    model.eval()
    idx = validation_indices(split, max_samples)
    totals, parts_sum = [], {}
    acc = {m: eval_forecast.Accumulator(m) for m in subgoal.DECODINGS}
    gen = torch.Generator().manual_seed(0)
    eval_args = argparse.Namespace(**{**vars(args), "cond_dropout": 0.0})
    activation = subgoal.HEATMAP_ACTIVATION[args.subgoal_loss]
    for s in range(0, len(idx), args.batch_size):
        batch = split.batch(idx[s:s + args.batch_size])
        loss, parts, (map_logits, heat_logits, level1, level2) = losses(
            model, batch, device, cfg, eval_args, gen, autocast)
        totals.append(parts["loss"])
        for k, v in parts.items():
            parts_sum[k] = parts_sum.get(k, 0.0) + v
        pred = (map_logits.argmax(dim=1) - 1).cpu().numpy()
        logits = heat_logits.float().cpu().numpy()
        for j in range(len(pred)):
            for method, a in acc.items():
                p = subgoal.decode(logits[j], method, activation, args.soft_argmax_radius)
                a.add(pred[j], batch["level2"][j], batch["level1"][j], p, batch["subgoal_l2"][j])
    model.train()
    arg, soft = acc["argmax"].result(), acc["soft-argmax"].result()
    batches = max(len(totals), 1)
    m = {"val_loss": float(np.mean(totals)),
         "val_free_iou_forecast": arg["forecast_iou_free"],
         "val_subgoal_err_median_m": arg["subgoal_err_median_m"],
         "val_subgoal_within_1m": arg["subgoal_within_1m"],
         "val_occupied_iou_forecast": arg["forecast_iou_occupied"],
         "val_subgoal_err_median_m_soft": soft["subgoal_err_median_m"],
         "val_subgoal_within_1m_soft": soft["subgoal_within_1m"]}
    m.update({f"val_{k}": v / batches for k, v in parts_sum.items() if k != "loss"})
    return m


def append_csv(path, row):
    """Appends a row to a CSV; if the file has other columns (an older run), rewrites it with their union."""
    rows, fields = [], list(row)
    if os.path.exists(path):
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            old = list(reader.fieldnames or [])
            rows = list(reader)
        if old == fields:
            with open(path, "a", newline="") as f:
                csv.DictWriter(f, fieldnames=fields).writerow(row)
            return
        fields = old + [k for k in fields if k not in old]
    _write_csv(path, fields, rows + [row])


def _write_csv(path, fields, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, restval="")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def trim_curves(path, last_step):
    """Drops curves.csv rows after last_step (written after the checkpoint a run resumes from; the resumed
    run recomputes them) and returns the steps that remain."""
    if not os.path.exists(path):
        return set()
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        fields = list(reader.fieldnames or [])
        rows = list(reader)
    keep, seen = [], set()
    for r in rows:
        step = int(r["step"])
        if step <= last_step and step not in seen:
            keep.append(r)
            seen.add(step)
    if len(keep) != len(rows):
        _write_csv(path, fields, keep)
    return seen


CURVE_FIELDS = ("val_loss", "val_free_iou_forecast", "val_occupied_iou_forecast", "val_subgoal_err_median_m",
                "val_subgoal_within_1m", "val_subgoal_err_median_m_soft", "val_subgoal_within_1m_soft")


def lr_at(step, total_steps, base_lr, decay_steps):
    """The learning rate of the update from `step` to step + 1: constant, then over the last `decay_steps`
    steps of the run linearly down to base_lr / decay_steps for the last update (0: constant throughout)."""
    if decay_steps <= 0:
        return base_lr
    return base_lr * min(1.0, (total_steps - step) / decay_steps)


def decay_conflict(step, old, new):
    """Why a run at `step` cannot resume with schedule `new` = (total_steps, decay_steps) after `old`, or None.

    The schedules agree on every step done so far when both were still constant up to `step`, or when they are
    the same schedule: only then does the resumed run equal an uninterrupted one.
    """
    if old == new:
        return None
    (old_total, old_decay), (new_total, new_decay) = old, new
    if any(d > 0 and step > t - d for t, d in (old, new)):
        return (f"its learning-rate decay (--lr-decay-steps {old_decay} of {old_total} steps) and the new one "
                f"(--lr-decay-steps {new_decay} of {new_total}) differ on steps already done (it is at step {step})")
    return None


def resolve_decay_steps(spec, total_steps):
    """--lr-decay-steps: a number of steps, or a share of the run's steps written "P%" (rounded down)."""
    text = str(spec).strip()
    share = text.endswith("%")
    try:
        value = float(text[:-1]) if share else int(text)
    except ValueError:
        value = math.nan
    if not (0.0 <= value <= (100.0 if share else math.inf)):  # also refuses nan
        raise ValueError(f"--lr-decay-steps {spec}: 0 or more steps or a percentage of the run up to 100%, "
                         "e.g. 1200 or 20%")
    return int(total_steps * value / 100.0) if share else int(value)


def run_total_steps(args, train_samples):
    total = (train_samples // args.batch_size) * args.epochs
    return min(total, args.max_steps) if args.max_steps else total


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
    ap.add_argument("--lr-decay-steps", default="0",
                    help="decay the learning rate linearly towards 0 over the run's last N steps (of --max-steps, "
                         "else of --epochs), or the last P%% of them ('20%%'); 0: constant. A run may resume with "
                         "another N or --max-steps as long as neither decay had begun")
    ap.add_argument("--cond-dropout", type=float, default=0.1)
    ap.add_argument("--subgoal-loss", default="mse", choices=subgoal.LOSSES,
                    help="G2 heatmap loss (subgoal.py): mse (the paper's), spatial-ce or focal")
    ap.add_argument("--subgoal-weight", type=float, default=None,
                    help="weight of the subgoal loss (default: 1000 for mse, 1 for spatial-ce and focal)")
    ap.add_argument("--class-weights", default=",".join(f"{w:g}" for w in CLASS_WEIGHTS),
                    help="map cross-entropy weights of unknown, free, occupied (default 1,2,5: the paper's)")
    ap.add_argument("--known-cell-weight", type=float, default=1.0,
                    help="weight in the map losses of the cells Level-1 already knows, against 1 for the forecast "
                         "region (1: every cell alike, as the paper)")
    ap.add_argument("--mirror", type=float, default=0.5,
                    help="probability of mirroring a training sample across the robot's x axis (augment.py); 0 off")
    ap.add_argument("--eval-every", type=int, default=500,
                    help="steps between validation rows of RUN/curves.csv (0 = none)")
    ap.add_argument("--soft-argmax-radius", type=float, default=1.0,
                    help="radius (m) of the soft-argmax-in-mode G2 decoding in the validation metrics")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0, help="torch intra-op threads (0 = all cores)")
    ap.add_argument("--device", default="auto")
    ap.add_argument("--bf16", default="auto", choices=["auto", "on", "off"])
    ap.add_argument("--init-from", default=None,
                    help="start a new run from these weights (an exported weights.pt, best.pt, last.pt or "
                         "checkpoint.pt of the same --config, or of compact for compact-skip: widened to the same "
                         "outputs) instead of a random initialisation; the optimiser starts fresh. Ignored when "
                         "the run resumes from its own checkpoint")
    ap.add_argument("--checkpoint-every", type=int, default=200, help="steps between checkpoints")
    ap.add_argument("--val-samples", type=int, default=256)
    ap.add_argument("--log-every", type=int, default=20)
    ap.add_argument("--step-log", default=None, help="append 'step,loss' per step to this CSV (tests, plots)")
    args = ap.parse_args(argv)
    if args.subgoal_weight is None:
        args.subgoal_weight = subgoal.DEFAULT_WEIGHTS[args.subgoal_loss]
    if not 0.0 <= args.mirror <= 1.0:
        ap.error(f"--mirror {args.mirror}: a probability, 0..1")
    try:
        args.class_weights = [float(w) for w in args.class_weights.split(",")]
    except ValueError:
        ap.error(f"--class-weights {args.class_weights}: three numbers, e.g. 1,2,5")
    if len(args.class_weights) != 3 or min(args.class_weights) <= 0:
        ap.error(f"--class-weights {args.class_weights}: three positive weights (unknown, free, occupied)")
    if not 0.0 < args.known_cell_weight <= 1.0:
        ap.error(f"--known-cell-weight {args.known_cell_weight}: in (0, 1]")
    try:
        resolve_decay_steps(args.lr_decay_steps, 0)
    except ValueError as e:
        ap.error(str(e))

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

    total_steps = run_total_steps(args, len(train))
    decay_steps = resolve_decay_steps(args.lr_decay_steps, total_steps)
    ckpt_path = os.path.join(args.out, "checkpoint.pt")
    state = {"step": 0, "epoch": 0, "pos": 0, "best_val": math.inf}
    if os.path.exists(ckpt_path):
        ck = torch.load(ckpt_path, map_location=device)
        if ck["config"] != cfg.to_json():
            sys.exit(f"{ckpt_path} was trained with config {ck['config']}, not {cfg.to_json()}")
        # Checkpoints from before these options trained with mse and no mirroring.
        ck_args = ck.get("args") or {}
        was = {"subgoal_loss": ck_args.get("subgoal_loss", "mse"), "mirror": ck_args.get("mirror", 0.0),
               "class_weights": ck_args.get("class_weights", list(CLASS_WEIGHTS)),
               "known_cell_weight": ck_args.get("known_cell_weight", 1.0)}
        for k, v in was.items():
            if getattr(args, k) != v:
                sys.exit(f"{ckpt_path} was trained with --{k.replace('_', '-')} {v}, not {getattr(args, k)}: "
                         "resume with the same value")
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["optimizer"])
        state = ck["state"]
        why = decay_conflict(state["step"], tuple(state.get("lr_schedule", (0, 0))), (total_steps, decay_steps))
        if why:
            sys.exit(f"{ckpt_path}: {why}")
        print(f"resumed at step {state['step']} (epoch {state['epoch']}, position {state['pos']})", flush=True)
    elif args.init_from:
        init = torch.load(args.init_from, map_location=device)
        init_state = init.get("model") if isinstance(init, dict) else None
        if init_state is not None and networks.widens_to(init.get("config"), cfg):
            # compact weights into compact-skip: the same outputs to start from
            init_state = networks.widen_state_dict(init_state, model.state_dict())
        elif init_state is None or init.get("config") != cfg.to_json():
            sys.exit(f"--init-from {args.init_from}: not weights of config {args.config} "
                     f"(its config: {init.get('config') if isinstance(init, dict) else None})")
        model.load_state_dict(init_state)
        print(f"initialised from {args.init_from}", flush=True)
    with open(os.path.join(args.out, "run.json"), "w") as f:
        json.dump({"args": vars(args), "config": cfg.to_json(), "data_manifest_sha256": dataset.manifest_hash(args.data),
                   "train_samples": len(train), "val_samples": len(val), "bf16": use_bf16, "device": str(device),
                   "torch": torch.__version__, "threads": torch.get_num_threads()}, f, indent=2)

    metrics_path = os.path.join(args.out, "metrics.csv")
    curves_path = os.path.join(args.out, "curves.csv")
    curve_steps = trim_curves(curves_path, state["step"])
    state["lr_schedule"] = (total_steps, decay_steps)
    model.train()
    t0, done_since = time.time(), 0
    running = {}

    def curve_point():
        """Validation on the fixed subset, appended to curves.csv once per step."""
        if args.eval_every <= 0 or state["step"] in curve_steps:
            return
        m = evaluate(model, val, device, cfg, args, autocast, args.val_samples)
        row = {"step": state["step"], "epoch": state["epoch"], "samples": state["step"] * args.batch_size,
               "train_loss": round(running["loss"], 6) if running else "",
               **{k: round(m[k], 6) for k in CURVE_FIELDS}}
        append_csv(curves_path, row)
        curve_steps.add(state["step"])
        print("curve", json.dumps(row), flush=True)

    if state["step"] == 0:
        curve_point()
    while state["step"] < total_steps and state["epoch"] < args.epochs:
        perm = np.random.default_rng([args.seed, state["epoch"]]).permutation(len(train))
        while state["pos"] + args.batch_size <= len(perm) and state["step"] < total_steps:
            idx = np.sort(perm[state["pos"]:state["pos"] + args.batch_size])
            gen = torch.Generator().manual_seed(args.seed * 1_000_003 + state["step"])
            batch = augment.random_mirror(train.batch(idx), args.mirror, gen)
            loss, parts, _ = losses(model, batch, device, cfg, args, gen, autocast)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            for group in opt.param_groups:
                group["lr"] = lr_at(state["step"], total_steps, args.lr, decay_steps)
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
                sub = subgoal_part_name(args.subgoal_loss)
                print(f"step {state['step']}/{total_steps} epoch {state['epoch']} loss {running['loss']:.4f} "
                      f"(ce {running['ce']:.3f} dice {running['dice']:.3f} {sub} {running[sub]:.5f}) "
                      f"{rate:.1f} samples/s ETA {eta / 60:.1f} min", flush=True)
            if args.eval_every > 0 and state["step"] % args.eval_every == 0:
                curve_point()
            if state["step"] % args.checkpoint_every == 0:
                save_checkpoint(ckpt_path, model, opt, state, cfg, args)
        if state["pos"] + args.batch_size > len(perm):
            m = evaluate(model, val, device, cfg, args, autocast, args.val_samples)
            row = {"epoch": state["epoch"], "step": state["step"], **{k: round(v, 6) for k, v in running.items()}, **m}
            append_csv(metrics_path, row)
            print("epoch", json.dumps(row), flush=True)
            if m["val_loss"] < state["best_val"]:
                state["best_val"] = m["val_loss"]
                torch.save({"model": model.state_dict(), "config": cfg.to_json(), "metrics": m, "state": state,
                            "args": vars(args)}, os.path.join(args.out, "best.pt"))
            state["epoch"] += 1
            state["pos"] = 0
        save_checkpoint(ckpt_path, model, opt, state, cfg, args)
    curve_point()  # the last step, when it is not a multiple of --eval-every
    # The final weights, whatever the validation said, for short runs and the tests.
    torch.save({"model": model.state_dict(), "config": cfg.to_json(), "state": state, "args": vars(args)},
               os.path.join(args.out, "last.pt"))
    print(f"done: {state['step']} steps", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

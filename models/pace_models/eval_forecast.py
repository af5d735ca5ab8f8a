"""pace-eval-forecast: the forecaster on the held-out test split (worlds never seen in training).

  pace-eval-forecast --model models/weights/compact --data DATA --out DIR [--max-samples 2000]

Evaluates the exported TorchScript (the artifact the service serves) and prints a markdown table; writes
DIR/metrics.json (one object per row), DIR/metrics.md and a PNG gallery DIR/gallery/*.png.
Rows:
  level1-copy        Level-2 := Level-1; subgoal := G1 (what a robot without forecasts has)
  heuristic-subgoal  Level-2 := Level-1; subgoal := the Level-1 frontier point best matching the first
                     instruction's direction (bearing closest to the turn's expected heading, farthest on ties)
  model-null         the model with instructions withheld (the null, all-zero encoding)
  model              the model with the instructions
Metrics: IoU per class over the whole grid, and over the forecast region (cells unknown in Level-1);
subgoal error in metres against G2 (median, p90) and the fraction within 1 m. Every metric has a 95%
bootstrap interval (--bootstrap resamples of the evaluated samples with replacement, percentiles 2.5 and
97.5; IoU is recomputed as a ratio of summed intersections and unions in each resample).
--decode picks how the model rows turn the heatmap into G2 (subgoal.py): argmax (the peak refined by a
parabola, what the C++ runtime does; default) or soft-argmax (soft-argmax inside the mode: the
softmax-weighted mean of the cells within --soft-argmax-radius of the peak), reading from model.json which
activation the exported heatmap has.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch

from . import dataset, encoding, png, subgoal

CLASSES = ("unknown", "free", "occupied")
# Expected heading change for each severity: the middle of its bin (README, "Conventions": 6 below 30
# degrees ... 1 at 150 and more), degrees.
SEVERITY_MID_DEG = {1: 165.0, 2: 135.0, 3: 105.0, 4: 75.0, 5: 45.0, 6: 15.0}


def frontier_cells(level1):
    """Free cells with an unknown 4-neighbour (the Level-1 frontier in the raster, as in sim/level2.h)."""
    free = level1 == 0
    unk = level1 == -1
    nb = np.zeros_like(unk)
    nb[1:, :] |= unk[:-1, :]
    nb[:-1, :] |= unk[1:, :]
    nb[:, 1:] |= unk[:, :-1]
    nb[:, :-1] |= unk[:, 1:]
    return np.argwhere(free & nb)


def heuristic_subgoal(level1, triples, g1):
    cells = frontier_cells(level1)
    if len(cells) == 0 or triples[0][0] == 0:
        return np.asarray(g1, dtype=np.float64)
    direction, severity = int(triples[0][0]), int(triples[0][1])
    turn = np.deg2rad(SEVERITY_MID_DEG.get(severity, 90.0))
    want = 0.0 if direction == 1 else (turn if direction == 2 else -turn)
    xy = np.stack([(cells[:, 1] + 0.5 - 120) * 0.1, (cells[:, 0] + 0.5 - 120) * 0.1], axis=1)
    bearing = np.arctan2(xy[:, 1], xy[:, 0])
    diff = np.abs(np.angle(np.exp(1j * (bearing - want))))
    dist = np.linalg.norm(xy, axis=1)
    best = np.lexsort((-dist, np.round(diff, 2)))[0]
    return xy[best]


def near_mask(occupied, radius_cells):
    """Cells within radius_cells (Euclidean, cell centres) of an occupied cell: a dilation by a disc (radius 1:
    the cell and its 4 neighbours). No wrap-around."""
    out = occupied.copy()
    r = int(np.floor(radius_cells))
    h, w = occupied.shape
    for dr in range(-r, r + 1):
        for dc in range(-r, r + 1):
            if dr * dr + dc * dc > radius_cells * radius_cells or (dr == 0 and dc == 0):
                continue
            src = occupied[max(0, -dr):h - max(0, dr), max(0, -dc):w - max(0, dc)]
            out[max(0, dr):h - max(0, -dr), max(0, dc):w - max(0, -dc)] |= src
    return out


def class_inter_union(pred, truth, mask=None):
    """Per class (unknown, free, occupied = -1, 0, 1): cells both grids give it, and cells either does,
    within mask (every cell when None). Two arrays of 3."""
    inter, union = np.zeros(3), np.zeros(3)
    for k, cls in enumerate((-1, 0, 1)):
        p, t = pred == cls, truth == cls
        both, either = p & t, p | t
        if mask is not None:
            both, either = both & mask, either & mask
        inter[k], union[k] = np.sum(both), np.sum(either)
    return inter, union


class Accumulator:
    """Per-sample intersections / unions (whole grid and forecast region, per class) and subgoal errors."""

    def __init__(self, name):
        self.name = name
        self.inter = []  # per sample: (2, 3) = (whole, region) x class
        self.union = []
        self.errors = []

    def add(self, pred, truth, level1, subgoal, g2):
        whole, region = class_inter_union(pred, truth), class_inter_union(pred, truth, level1 == -1)
        self.inter.append(np.stack([whole[0], region[0]]))
        self.union.append(np.stack([whole[1], region[1]]))
        self.errors.append(float(np.linalg.norm(np.asarray(subgoal) - g2)))

    @staticmethod
    def metrics(inter, union, errors):
        """The row's metrics from stacked per-sample arrays: inter, union (n, 2, 3), errors (n,)."""
        iou = inter.sum(axis=0) / np.maximum(union.sum(axis=0), 1)
        out = {}
        for k, c in enumerate(CLASSES):
            out[f"iou_{c}"] = float(iou[0, k])
        for k, c in enumerate(CLASSES):
            out[f"forecast_iou_{c}"] = float(iou[1, k])
        out["subgoal_err_median_m"] = float(np.median(errors))
        out["subgoal_err_p90_m"] = float(np.percentile(errors, 90))
        out["subgoal_within_1m"] = float(np.mean(errors < 1.0))
        return out

    def result(self, bootstrap=1000, seed=0):
        inter, union, e = np.array(self.inter), np.array(self.union), np.array(self.errors)
        point = self.metrics(inter, union, e)
        row = {"row": self.name, "samples": len(e)}
        digits = {k: (3 if k.endswith("_m") else 4) for k in point}
        row.update({k: round(v, digits[k]) for k, v in point.items()})
        if bootstrap > 0 and len(e) > 1:
            rng = np.random.default_rng(seed)
            draws = {k: [] for k in point}
            for _ in range(bootstrap):
                i = rng.integers(0, len(e), len(e))
                for k, v in self.metrics(inter[i], union[i], e[i]).items():
                    draws[k].append(v)
            for k, v in draws.items():
                lo, hi = np.percentile(v, [2.5, 97.5])
                row[f"{k}_ci95"] = [round(float(lo), digits[k]), round(float(hi), digits[k])]
        return row


def cell(row, key):
    """'value [lo, hi]' when the row has a bootstrap interval for key."""
    ci = row.get(f"{key}_ci95")
    return f"{row[key]} [{ci[0]}, {ci[1]}]" if ci else str(row[key])


def markdown(rows, meta):
    head = ["row", "IoU unk", "IoU free", "IoU occ", "fc IoU unk", "fc IoU free", "fc IoU occ",
            "G2 err median (m)", "G2 err p90 (m)", "G2 within 1 m"]
    keys = ["row", "iou_unknown", "iou_free", "iou_occupied", "forecast_iou_unknown", "forecast_iou_free",
            "forecast_iou_occupied", "subgoal_err_median_m", "subgoal_err_p90_m", "subgoal_within_1m"]
    lines = [f"Model {meta.get('model_version', '?')} on {rows[0]['samples']} held-out test samples "
             "(fc = forecast region: cells unknown in Level-1); brackets: 95% bootstrap intervals", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join(r[k] if k == "row" else cell(r, k) for k in keys) + " |")
    return "\n".join(lines)


GALLERY_LABELS = ("LEVEL-1", "GROUND TRUTH", "NULL INSTRUCTION", "MODEL")
GALLERY_LEGEND = (("X TRUE G2", (255, 40, 40)), ("X PREDICTED G2", (40, 200, 40)), ("X G1", (40, 90, 255)))


def gallery_row(panels, g1, g2, pred_null, pred):
    """One gallery image: the four labelled panels (Level-1, ground truth, null instruction, model) with G1
    on Level-1, the true G2 on every panel, the predicted G2 on the two model panels, and a legend."""
    from .plot_curves import draw_text  # the project's 5 x 7 font
    for k, panel in enumerate(panels):
        png.mark(panel, g2, GALLERY_LEGEND[0][1])
        if k == 0:
            png.mark(panel, g1, GALLERY_LEGEND[2][1])
        if k == 2:
            png.mark(panel, pred_null, GALLERY_LEGEND[1][1])
        if k == 3:
            png.mark(panel, pred, GALLERY_LEGEND[1][1])
    sep = np.full((240, 4, 3), 255, np.uint8)
    body = np.concatenate(sum(([pnl, sep] for pnl in panels), [])[:-1], axis=1)
    header = np.full((12, body.shape[1], 3), 255, np.uint8)
    for k, label in enumerate(GALLERY_LABELS):
        draw_text(header, k * 244 + 3, 3, label)
    legend = np.full((12, body.shape[1], 3), 255, np.uint8)
    x = 3
    for text, colour in GALLERY_LEGEND:
        draw_text(legend, x, 3, text, colour)
        x += 6 * len(text) + 18
    return np.concatenate([header, body, legend], axis=0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True, help="exported model directory")
    ap.add_argument("--data", required=True, help="pace-datagen output (its test split is used)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--split", default="test")
    ap.add_argument("--max-samples", type=int, default=2000)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--gallery", type=int, default=12, help="samples drawn into the gallery")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--precision", default="fp32", choices=["fp32", "bf16"])
    ap.add_argument("--decode", default="argmax", choices=subgoal.DECODINGS, help="G2 decoding of the model rows")
    ap.add_argument("--soft-argmax-radius", type=float, default=1.0, help="metres, for --decode soft-argmax")
    ap.add_argument("--bootstrap", type=int, default=1000, help="bootstrap resamples for the 95%% intervals (0: none)")
    args = ap.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    os.makedirs(os.path.join(args.out, "gallery"), exist_ok=True)
    with open(os.path.join(args.model, "model.json")) as f:
        meta = json.load(f)
    ts = "forecaster_bf16.ts" if args.precision == "bf16" else "forecaster.ts"
    module = torch.jit.load(os.path.join(args.model, ts))
    activation = meta.get("subgoal", {}).get("heatmap", "sigmoid")  # exports before the option: sigmoid

    def decode(heatmap):
        if args.decode == "argmax":
            return dataset.heatmap_peak_m(heatmap)[0]
        return subgoal.soft_argmax_in_mode(subgoal.logits_from_heatmap(heatmap, activation),
                                           args.soft_argmax_radius)[0]
    split = dataset.Split(args.data, args.split)
    idx = split.evenly_spaced(args.max_samples)
    n = len(idx)
    gallery_idx = set(idx[np.linspace(0, n - 1, min(args.gallery, n)).astype(np.int64)].tolist())
    acc = {k: Accumulator(k) for k in ("level1-copy", "heuristic-subgoal", "model-null", "model")}
    t0 = time.time()
    for s in range(0, n, args.batch_size):
        ids = idx[s:s + args.batch_size]
        b = split.batch(ids)
        enc = torch.from_numpy(encoding.encode_batch(b["instructions"]))
        l1 = torch.from_numpy(b["level1"].astype(np.int8))
        with torch.no_grad():
            cls, _, heat = module(l1, enc)
            cls0, _, heat0 = module(l1, torch.zeros_like(enc))
        for j, i in enumerate(ids):
            level1, level2, g2 = b["level1"][j], b["level2"][j], b["subgoal_l2"][j]
            acc["level1-copy"].add(level1, level2, level1, b["subgoal_l1"][j], g2)
            hs = heuristic_subgoal(level1, b["instructions"][j], b["subgoal_l1"][j])
            acc["heuristic-subgoal"].add(level1, level2, level1, hs, g2)
            p0 = decode(heat0[j].numpy())
            acc["model-null"].add(cls0[j].numpy(), level2, level1, p0, g2)
            p = decode(heat[j].numpy())
            acc["model"].add(cls[j].numpy(), level2, level1, p, g2)
            if int(i) in gallery_idx:
                panels = [png.grid_to_rgb(level1), png.grid_to_rgb(level2), png.grid_to_rgb(cls0[j].numpy()),
                          png.grid_to_rgb(cls[j].numpy())]
                row = gallery_row(panels, b["subgoal_l1"][j], g2, p0, p)
                png.write_png(os.path.join(args.out, "gallery", f"sample-{int(i):06d}.png"), row)
        done = s + len(ids)
        if done % (args.batch_size * 25) == 0 or done == n:
            rate = done / (time.time() - t0)
            print(f"{done}/{n} samples, {rate:.1f}/s, ETA {(n - done) / rate / 60:.1f} min", file=sys.stderr, flush=True)
    rows = [a.result(args.bootstrap) for a in acc.values()]
    result = {"model_version": meta.get("model_version"), "split": args.split, "data": args.data,
              "data_manifest_sha256": dataset.manifest_hash(args.data), "precision": args.precision,
              "decode": args.decode, "rows": rows}
    if args.decode == "soft-argmax":
        result["soft_argmax_radius_m"] = args.soft_argmax_radius
    with open(os.path.join(args.out, "metrics.json"), "w") as f:
        json.dump(result, f, indent=2)
    table = markdown(rows, meta)
    if args.decode != "argmax":
        table += f"\n\nModel rows decode G2 by soft-argmax inside the mode ({args.soft_argmax_radius} m)."
    with open(os.path.join(args.out, "metrics.md"), "w") as f:
        f.write(table + "\n\nGallery panels: Level-1 | ground-truth Level-2 | predicted with the null "
                "instruction | predicted with the instructions. Red cross: true G2; green: predicted G2; blue (on "
                "Level-1): G1.\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())

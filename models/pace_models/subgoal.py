"""Subgoal (G2) heatmap losses and decodings.

Losses on the subgoal network's logits (B, H, W) against the Gaussian target of dataset.gaussian_heatmaps
(peak 1 at G2, sigma NetConfig.heatmap_sigma_cells):

  mse         the paper's: mean over cells of (sigmoid(logits) - target)^2.
  spatial-ce  spatial softmax cross-entropy: -sum over cells of target_norm * log_softmax(logits over H*W),
              target_norm = target / sum(target); mean over the batch. Its minimum, at softmax = target_norm,
              is the target's entropy (about 6.1 nats for sigma 5 cells), not 0. Invariant to adding a
              constant to the logits, so the logits' absolute level is never trained.
  focal       CenterNet's penalty-reduced focal loss (Zhou et al. 2019, "Objects as Points") on
              p = sigmoid(logits), alpha 2, beta 4: at the positive cell (the cell containing G2)
              -(1 - p)^alpha log p, elsewhere -(1 - target)^beta p^alpha log(1 - p); summed and divided by
              the number of positives (one per sample). p is clamped to [1e-4, 1 - 1e-4] as in CenterNet;
              the clamp gives no gradient past |logit| = 9.2, so the loss does not push logits beyond it.

What the exported heatmap is (HEATMAP_ACTIVATION): sigmoid(logits) for mse and focal, which are trained as
per-cell probabilities; the spatial softmax over the 240 x 240 cells for spatial-ce, whose logits only mean
something relative to each other (sigmoid of an unanchored level could saturate to a plateau of 1.0 or sit
near 0). Both are in 0..1 and monotonic in the logits, so the runtime's decoding (argmax, refined by a
parabola through the neighbours: dataset.heatmap_peak_m, models/src/runtime.cpp FindHeatmapPeak) finds the
same cell either way; the peak value (Forecast::subgoal_confidence) is a per-cell probability under sigmoid
and the probability mass of the peak cell under the spatial softmax.

Decodings (DECODINGS), from logits:
  argmax       the peak cell refined by a parabola: what the C++ runtime does.
  soft-argmax  soft-argmax inside the mode: the softmax-weighted mean of the cell centres within
               radius_m (1 m) of the argmax cell's centre. Unlike a global soft-argmax it is not pulled
               towards a second mode.
"""
import numpy as np
import torch
import torch.nn.functional as F

from . import dataset

LOSSES = ("mse", "spatial-ce", "focal")
# --subgoal-weight's default per loss: 1000 x MSE is of the order of the map loss at the start (the
# Gaussian covers ~0.3% of the grid); the other two already are (spatial-ce ~11 nats falling towards ~6,
# focal ~4 per sample at the initial sigmoid(-4)).
DEFAULT_WEIGHTS = {"mse": 1000.0, "spatial-ce": 1.0, "focal": 1.0}
HEATMAP_ACTIVATION = {"mse": "sigmoid", "spatial-ce": "spatial-softmax", "focal": "sigmoid"}
DECODINGS = ("argmax", "soft-argmax")
FOCAL_ALPHA = 2.0
FOCAL_BETA = 4.0
FOCAL_CLAMP = 1e-4


def positive_cells(points_m, grid=dataset.GRID, resolution=dataset.RESOLUTION_M):
    """(N, 2) robot-frame points -> (N, 2) int64 (row, col) of the cells containing them (core/grid.h),
    clamped to the grid."""
    p = np.asarray(points_m, dtype=np.float64)
    col = np.floor(p[:, 0] / resolution + grid / 2 + 1e-4)  # edge points belong to the upper cell
    row = np.floor(p[:, 1] / resolution + grid / 2 + 1e-4)
    rc = np.stack([row, col], axis=1)
    return np.clip(rc, 0, grid - 1).astype(np.int64)


def mse_loss(logits, target):
    return F.mse_loss(torch.sigmoid(logits.float()), target)


def spatial_ce_loss(logits, target):
    b = logits.shape[0]
    logp = F.log_softmax(logits.float().reshape(b, -1), dim=1)
    t = target.reshape(b, -1)
    t = t / t.sum(dim=1, keepdim=True).clamp_min(1e-12)
    return -(t * logp).sum(dim=1).mean()


def focal_loss(logits, target, positive):
    """positive: bool (B, H, W), true at each sample's G2 cell."""
    p = torch.sigmoid(logits.float()).clamp(FOCAL_CLAMP, 1.0 - FOCAL_CLAMP)
    pos = positive.float()
    neg = 1.0 - pos
    pos_loss = -(torch.log(p) * (1.0 - p) ** FOCAL_ALPHA * pos).sum()
    neg_loss = -(torch.log(1.0 - p) * p ** FOCAL_ALPHA * (1.0 - target) ** FOCAL_BETA * neg).sum()
    return (pos_loss + neg_loss) / pos.sum().clamp_min(1.0)


def loss(kind, logits, points_m, sigma_cells):
    """The subgoal loss `kind` of logits (B, H, W) for G2 points (B, 2) in metres (unweighted)."""
    h, w = logits.shape[-2:]
    target = torch.from_numpy(dataset.gaussian_heatmaps(points_m, sigma_cells, grid=h)).to(logits.device)
    if kind == "mse":
        return mse_loss(logits, target)
    if kind == "spatial-ce":
        return spatial_ce_loss(logits, target)
    if kind == "focal":
        rc = positive_cells(points_m, grid=h)
        positive = torch.zeros(logits.shape, dtype=torch.bool)
        positive[torch.arange(len(rc)), torch.from_numpy(rc[:, 0]), torch.from_numpy(rc[:, 1])] = True
        return focal_loss(logits, target, positive.to(logits.device))
    raise ValueError(f"unknown subgoal loss '{kind}' (expected one of {', '.join(LOSSES)})")


def heatmap_from_logits(logits, activation):
    """The exported heatmap (..., H, W) in 0..1 from logits: 'sigmoid' or 'spatial-softmax'."""
    x = logits.float()
    if activation == "sigmoid":
        return torch.sigmoid(x)
    if activation == "spatial-softmax":
        return torch.softmax(x.flatten(-2), dim=-1).reshape_as(x)
    raise ValueError(f"unknown heatmap activation '{activation}'")


def logits_from_heatmap(heatmap, activation, eps=1e-30):
    """Logits (up to an additive constant, which no decoding depends on) back from an exported heatmap."""
    h = np.asarray(heatmap, dtype=np.float64)
    if activation == "sigmoid":
        h = np.clip(h, eps, 1.0 - 1e-7)
        return np.log(h) - np.log1p(-h)
    if activation == "spatial-softmax":
        return np.log(np.maximum(h, eps))
    raise ValueError(f"unknown heatmap activation '{activation}'")


def soft_argmax_in_mode(logits, radius_m=1.0, resolution=dataset.RESOLUTION_M):
    """Robot-frame point (metres): softmax(logits)-weighted mean of cell centres within radius_m of the
    argmax cell's centre. Returns (point, weight share of the disc in the whole softmax)."""
    lg = np.asarray(logits, dtype=np.float64)
    grid_h, grid_w = lg.shape
    r0, c0 = np.unravel_index(np.argmax(lg), lg.shape)
    k = int(np.floor(radius_m / resolution))
    rs = np.arange(max(r0 - k, 0), min(r0 + k, grid_h - 1) + 1)
    cs = np.arange(max(c0 - k, 0), min(c0 + k, grid_w - 1) + 1)
    rr, cc = np.meshgrid(rs, cs, indexing="ij")
    inside = (rr - r0) ** 2 + (cc - c0) ** 2 <= (radius_m / resolution) ** 2 + 1e-9
    top = lg[r0, c0]
    wgt = np.where(inside, np.exp(lg[rr, cc] - top), 0.0)
    total = wgt.sum()
    row = float((wgt * rr).sum() / total)
    col = float((wgt * cc).sum() / total)
    share = float(total / np.exp(lg - top).sum())
    return np.array([(col + 0.5 - grid_w / 2) * resolution, (row + 0.5 - grid_h / 2) * resolution]), share


def _heatmap_np(logits, activation):
    lg = np.asarray(logits, dtype=np.float64)
    if activation == "sigmoid":
        return 0.5 * (1.0 + np.tanh(0.5 * lg))  # sigmoid without overflow
    if activation == "spatial-softmax":
        e = np.exp(lg - lg.max())
        return e / e.sum()
    raise ValueError(f"unknown heatmap activation '{activation}'")


def decode(logits, method="argmax", activation="sigmoid", radius_m=1.0):
    """G2 (metres, robot frame) from one sample's logits (H, W) by `method` (DECODINGS).

    argmax decodes the heatmap the export would serve (`activation`, HEATMAP_ACTIVATION of the loss) with
    dataset.heatmap_peak_m, exactly as the runtime does; soft-argmax works on the logits.
    """
    if method == "argmax":
        return dataset.heatmap_peak_m(_heatmap_np(logits, activation))[0]
    if method == "soft-argmax":
        return soft_argmax_in_mode(logits, radius_m)[0]
    raise ValueError(f"unknown decoding '{method}' (expected one of {', '.join(DECODINGS)})")

"""Reads the shards that pace-datagen writes (format: sim/README.md), with numpy alone.

DIR/manifest.json and DIR/<split>/shard-NNNNN/{level1,level2,subgoal_l1,subgoal_l2,instructions,distance_m,
pose,world}.npy. Shards are memory-mapped, so a dataset larger than memory trains without loading it all.
"""
import glob
import hashlib
import json
import os

import numpy as np

FIELDS = ("level1", "level2", "subgoal_l1", "subgoal_l2", "instructions")
RESOLUTION_M = 0.1
GRID = 240


def manifest_hash(data_dir):
    """sha256 of manifest.json: identifies the training data in exported model metadata."""
    with open(os.path.join(data_dir, "manifest.json"), "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


class Split:
    """All samples of one split (train / val / test), addressable by a flat index."""

    def __init__(self, data_dir, split):
        self.data_dir = data_dir
        self.split = split
        dirs = sorted(glob.glob(os.path.join(data_dir, split, "shard-*")))
        self.shards = []
        for d in dirs:
            if not all(os.path.exists(os.path.join(d, f + ".npy")) for f in FIELDS):
                continue  # an unfinished shard (generation interrupted): skipped, never half-read
            arrays = {f: np.load(os.path.join(d, f + ".npy"), mmap_mode="r") for f in FIELDS}
            n = arrays["level1"].shape[0]
            if arrays["level1"].shape[1:] != (GRID, GRID):
                raise ValueError(f"{d}: level1 has shape {arrays['level1'].shape}, expected (N, {GRID}, {GRID})")
            for f in FIELDS:
                if arrays[f].shape[0] != n:
                    raise ValueError(f"{d}: {f} has {arrays[f].shape[0]} rows, level1 has {n}")
            self.shards.append(arrays)
        if not self.shards:
            raise FileNotFoundError(f"no complete shards under {os.path.join(data_dir, split)}")
        self.sizes = np.array([s["level1"].shape[0] for s in self.shards], dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)])

    def __len__(self):
        return int(self.offsets[-1])

    def evenly_spaced(self, max_samples):
        """Up to max_samples flat indices evenly spaced over the split, the first and the last included: the
        fixed subset pace-eval-forecast, the validation curves and the bench tools take."""
        n = min(len(self), max_samples)
        return np.linspace(0, len(self) - 1, n).astype(np.int64)

    def batch(self, indices):
        """Gathers samples by flat index into contiguous arrays (dict of name -> ndarray)."""
        indices = np.asarray(indices, dtype=np.int64)
        shard_of = np.searchsorted(self.offsets, indices, side="right") - 1
        out = {f: [] for f in FIELDS}
        for i, s in zip(indices, shard_of):
            row = i - self.offsets[s]
            for f in FIELDS:
                out[f].append(np.asarray(self.shards[s][f][row]))
        return {f: np.stack(v) for f, v in out.items()}


def gaussian_heatmaps(points_m, sigma_cells, grid=GRID, resolution=RESOLUTION_M):
    """Gaussian targets (N, grid, grid) peaking at 1 at each robot-frame point (N, 2), metres.

    Continuous cell coordinates follow core/grid.h: the centre of column c is x = (c + 0.5 - grid/2) * res,
    so a point's column coordinate is x / res + grid/2 - 0.5 (rows likewise along y).
    """
    p = np.asarray(points_m, dtype=np.float32)
    col = p[:, 0] / resolution + grid / 2 - 0.5
    row = p[:, 1] / resolution + grid / 2 - 0.5
    r = np.arange(grid, dtype=np.float32)
    gr = np.exp(-((r[None, :] - row[:, None]) ** 2) / (2 * sigma_cells ** 2))
    gc = np.exp(-((r[None, :] - col[:, None]) ** 2) / (2 * sigma_cells ** 2))
    return gr[:, :, None] * gc[:, None, :]


def heatmap_peak_m(heatmap, resolution=RESOLUTION_M):
    """Robot-frame point (metres) of a heatmap's peak, refined to sub-cell precision.

    The peak cell is refined by a separable parabola through it and its two neighbours along each axis
    (the vertex of the parabola through (-1, a), (0, b), (1, c) is at (a - c) / (2 (a - 2b + c))).
    Mirrors the C++ runtime.
    """
    h = np.asarray(heatmap, dtype=np.float64)
    grid_h, grid_w = h.shape
    r, c = np.unravel_index(np.argmax(h), h.shape)

    def refine(a, b, cc):
        d = a - 2 * b + cc
        return 0.0 if d >= 0 else float(np.clip((a - cc) / (2 * d), -0.5, 0.5))

    dr = refine(h[r - 1, c], h[r, c], h[r + 1, c]) if 0 < r < grid_h - 1 else 0.0
    dc = refine(h[r, c - 1], h[r, c], h[r, c + 1]) if 0 < c < grid_w - 1 else 0.0
    x = (c + dc + 0.5 - grid_w / 2) * resolution
    y = (r + dr + 0.5 - grid_h / 2) * resolution
    return np.array([x, y]), float(h[r, c])


def manifest(data_dir):
    with open(os.path.join(data_dir, "manifest.json")) as f:
        return json.load(f)

"""The mirror symmetry of the forecasting problem, as a training augmentation.

Mirroring a sample across the robot's x axis (y -> -y, the robot still at (0, 0) facing +x) gives another
valid sample: the mirrored world seen by the mirrored robot. Under it

  - Level-1 and Level-2 grids flip their rows: row r <-> H - 1 - r (columns unchanged). In the core/grid.h
    raster the centre of row r is y = (r + 0.5 - H/2) * res, and -y is the centre of row H - 1 - r, for any
    even H (240 here: row 0 <-> row 239, row 119 <-> row 120; the grid spans [-12 m, 12 m) and y = 0 is
    the edge between rows 119 and 120). So at the level of cells the flip is exact: every cell maps onto
    exactly one cell. The one thing that does not carry over is the tie rule for points lying exactly on
    a cell edge (they belong to the upper cell, which mirrors to the lower one), so rasterising the
    mirrored world could differ from the flipped raster on such ties only.
  - G1 and G2 (robot-frame points, metres) negate their y; the Gaussian heatmap of a mirrored point is the
    row-flipped heatmap of the point (dataset.gaussian_heatmaps: row coordinate y / res + H/2 - 0.5 maps to
    H - 1 minus itself).
  - Instructions swap LEFT and RIGHT; STRAIGHT, severity (the turn's magnitude) and distance are unchanged,
    absent slots and unspecified groups stay zero. On the 36-float encoding (encoding.py) that swaps the
    left and right direction slots of each instruction slot.

mirror_record works on the record form the training reads (dataset.Split.batch: a dict of numpy arrays,
one record or a batch of them) and on the tensor forms derived from it (an "encoding" or a "heatmap"
entry, numpy or torch). Mirroring twice is the identity.
"""
import numpy as np

from . import encoding

# Enum numbers of proto/pace/v1/common.proto (core/instruction.h): 1 straight, 2 left, 3 right.
DIRECTION_LEFT = 2
DIRECTION_RIGHT = 3

GRID_KEYS = ("level1", "level2", "heatmap")       # (..., H, W) rasters: rows flip
POINT_KEYS = ("subgoal_l1", "subgoal_l2")         # (..., 2) robot-frame points: y negates
INVARIANT_KEYS = ("distance_m", "world", "augmented")  # unchanged by the mirror


def _flip_rows(a):
    if isinstance(a, np.ndarray):
        return np.ascontiguousarray(np.flip(a, axis=-2))
    return a.flip(-2)  # torch.Tensor


def mirror_points(points):
    """(..., 2) robot-frame points (x, y) -> (x, -y)."""
    out = points.copy() if isinstance(points, np.ndarray) else points.clone()
    out[..., 1] = -out[..., 1]
    return out


def mirror_instructions(triples):
    """(..., 3) rows of (direction, severity, distance_bin): LEFT <-> RIGHT, everything else unchanged."""
    t = np.asarray(triples)
    out = t.copy()
    d = t[..., 0]
    out[..., 0] = np.where(d == DIRECTION_LEFT, DIRECTION_RIGHT, np.where(d == DIRECTION_RIGHT, DIRECTION_LEFT, d))
    return out


def mirror_encoding(enc):
    """(..., ENCODING_SIZE) encodings (numpy or torch): the left and right one-hot entries of every slot swap."""
    perm = np.arange(encoding.ENCODING_SIZE)
    for s in range(encoding.SLOTS):
        left = s * encoding.SLOT_SIZE + encoding.DIRECTION_OFFSET + DIRECTION_LEFT - 1
        right = s * encoding.SLOT_SIZE + encoding.DIRECTION_OFFSET + DIRECTION_RIGHT - 1
        perm[left], perm[right] = right, left
    if isinstance(enc, np.ndarray):
        return np.ascontiguousarray(enc[..., perm])
    import torch
    return enc.index_select(-1, torch.as_tensor(perm, device=enc.device))


def mirror_record(record):
    """The mirrored copy of a record (or a batch of records): dict of name -> array, as dataset.Split.batch.

    Known entries: level1, level2, heatmap (rows flip), subgoal_l1, subgoal_l2 (y negates), instructions
    (left <-> right), encoding (the same on the 36-float form), distance_m, world, augmented (unchanged).
    Any other entry (e.g. a world pose, which lives in the world frame) raises ValueError rather than being
    passed through unmirrored.
    """
    out = {}
    for k, v in record.items():
        if k in GRID_KEYS:
            out[k] = _flip_rows(v)
        elif k in POINT_KEYS:
            out[k] = mirror_points(v)
        elif k == "instructions":
            out[k] = mirror_instructions(v)
        elif k == "encoding":
            out[k] = mirror_encoding(v)
        elif k in INVARIANT_KEYS:
            out[k] = v
        else:
            raise ValueError(f"mirror_record: no mirror rule for entry '{k}'")
    return out


def mirror_some(batch, mask):
    """A batch (dict of arrays with the sample axis first) with the samples where mask is true mirrored."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return batch
    mirrored = mirror_record({k: v[mask] for k, v in batch.items()})
    out = {}
    for k, v in batch.items():
        w = np.array(v, copy=True)
        w[mask] = mirrored[k]
        out[k] = w
    return out


def random_mirror(batch, probability, generator):
    """Mirrors each sample of a batch with the given probability, drawing from a torch.Generator.

    probability 0 draws nothing (the generator's stream, and so every other per-step draw, is then exactly
    what it is without augmentation).
    """
    if probability <= 0:
        return batch
    import torch
    n = len(next(iter(batch.values())))
    mask = (torch.rand(n, generator=generator) < probability).numpy()
    return mirror_some(batch, mask)

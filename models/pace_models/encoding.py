"""The instruction encoding the forecaster is conditioned on.

Mirror of models/include/pace/models/encoding.h; both sides are pinned by models/encoding_vectors.json.
Per slot (3 slots, the next turn first), 12 floats: direction one-hot (straight, left, right), severity
one-hot (1..6), distance one-hot (short, medium, long). Absent slots and unspecified groups are zeros.

Instructions are given as (direction, severity, distance_bin) integer triples with the enum numbers of
proto/pace/v1/common.proto (direction 1..3, severity 1..6, distance bin 1..3; 0 = unspecified) — exactly
the rows of a dataset shard's instructions.npy.
"""
import numpy as np

DIRECTION_SIZE = 3
SEVERITY_SIZE = 6
DISTANCE_SIZE = 3
DIRECTION_OFFSET = 0
SEVERITY_OFFSET = DIRECTION_OFFSET + DIRECTION_SIZE
DISTANCE_OFFSET = SEVERITY_OFFSET + SEVERITY_SIZE
SLOT_SIZE = DISTANCE_OFFSET + DISTANCE_SIZE
SLOTS = 3
ENCODING_SIZE = SLOTS * SLOT_SIZE


def encode_batch(triples):
    """Encodes an int array (..., SLOTS, 3) of (direction, severity, distance_bin) rows.

    Returns float32 (..., ENCODING_SIZE). Values outside the enum ranges leave their group zero, exactly as
    the C++ encoder does.
    """
    t = np.asarray(triples, dtype=np.int64)
    if t.shape[-2:] != (SLOTS, 3):
        raise ValueError(f"instructions must have shape (..., {SLOTS}, 3), got {t.shape}")
    out = np.zeros(t.shape[:-2] + (SLOTS, SLOT_SIZE), dtype=np.float32)
    groups = ((0, DIRECTION_OFFSET, DIRECTION_SIZE), (1, SEVERITY_OFFSET, SEVERITY_SIZE),
              (2, DISTANCE_OFFSET, DISTANCE_SIZE))
    for column, offset, size in groups:
        v = t[..., column, None]
        out[..., offset:offset + size] = (v == np.arange(1, size + 1)).astype(np.float32)
    return out.reshape(t.shape[:-2] + (ENCODING_SIZE,))


def encode(instructions):
    """Encodes a list of up to SLOTS (direction, severity, distance_bin) triples into a float32 vector."""
    rows = np.zeros((SLOTS, 3), dtype=np.int64)
    for i, triple in enumerate(list(instructions)[:SLOTS]):
        rows[i] = triple
    return encode_batch(rows)

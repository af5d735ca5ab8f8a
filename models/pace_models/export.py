"""Exports a trained forecaster for serving.

  /usr/bin/python3 -m pace_models.export --checkpoint RUN/best.pt --data DATA --out models/weights/compact \
      [--version 1] [--metrics RUN/eval/metrics.json]

Writes OUT/weights.pt (the canonical artifact: state dict + config + encoding layout + data manifest hash),
OUT/forecaster.ts (TorchScript of the serving graph, traced and frozen with the local torch so that
Debian's libtorch 1.13 loads it) and OUT/model.json (metadata the C++ runtime reads: name, version, config,
encoding layout, input/output contract, training data, metrics).
A checkpoint trained elsewhere (e.g. with a newer torch on a GPU machine) is exported here from its state
dict, so the TorchScript always matches the runtime's libtorch.
"""
import argparse
import datetime
import json
import math
import os
import sys
import warnings

import numpy as np
import torch

from . import dataset, encoding, networks, subgoal


def encoding_layout():
    return {"slots": encoding.SLOTS, "slot_size": encoding.SLOT_SIZE, "size": encoding.ENCODING_SIZE,
            "groups": [{"name": "direction", "offset": encoding.DIRECTION_OFFSET, "size": encoding.DIRECTION_SIZE,
                        "values": ["straight", "left", "right"]},
                       {"name": "severity", "offset": encoding.SEVERITY_OFFSET, "size": encoding.SEVERITY_SIZE,
                        "values": [1, 2, 3, 4, 5, 6]},
                       {"name": "distance", "offset": encoding.DISTANCE_OFFSET, "size": encoding.DISTANCE_SIZE,
                        "values": ["short", "medium", "long"]}]}


def _finite(x):
    """Replaces non-finite floats (not representable in JSON) with None, recursively."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def _portable_args(args):
    """Training arguments without the training machine's directories (only their last component)."""
    return {k: (os.path.basename(os.path.normpath(v)) if k in ("data", "out") and isinstance(v, str) else v)
            for k, v in args.items()}


def load_model(checkpoint):
    ck = torch.load(checkpoint, map_location="cpu")
    cfg = networks.NetConfig.from_json(ck["config"])
    model = networks.Forecaster(cfg)
    state = {k: v.float() if v.is_floating_point() else v for k, v in ck["model"].items()}
    model.load_state_dict(state)
    model.eval()
    return model, cfg, ck


def _run_args(checkpoint, ck):
    """The training arguments: from the checkpoint, else from the run's run.json beside it (older best.pt)."""
    if ck.get("args"):
        return ck["args"]
    run_json = os.path.join(os.path.dirname(os.path.abspath(checkpoint)), "run.json")
    if os.path.exists(run_json):
        with open(run_json) as f:
            return json.load(f).get("args", {})
    return {}


def trace_frozen(module, example):
    """torch.jit.trace + freeze of an eval-mode module, without the tracer's shape-branch warnings.

    film_channels_last branches on layer shapes, which are fixed for every layer of the 240 x 240 network
    (only the batch dimension varies, and it stays symbolic): those warnings do not apply.
    """
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        return torch.jit.freeze(torch.jit.trace(module, example, check_trace=False))


# The bf16 graph's classes are checked where the reference's top two class probabilities differ by at least
# this much (export()).
NEAR_TIE = 0.05


def export(checkpoint, out, version, data_dir=None, metrics=None, name=None):
    model, cfg, ck = load_model(checkpoint)
    os.makedirs(out, exist_ok=True)
    name = name or cfg.name
    data_hash = dataset.manifest_hash(data_dir) if data_dir else ck.get("data_manifest_sha256", "")
    # The canonical artifact in fp16 (half the bytes; load_model widens it back to fp32).
    half = {k: v.half() if v.is_floating_point() else v for k, v in model.state_dict().items()}
    torch.save({"model": half, "config": cfg.to_json(), "encoding": encoding_layout(),
                "data_manifest_sha256": data_hash}, os.path.join(out, "weights.pt"))

    # The serving graphs (networks.ServingForecaster): channels-last weights let oneDNN pick its fast
    # convolution kernels (measured 1.4x on fp32); the bf16 variant, for CPUs with AVX-512 BF16 / AMX, holds
    # bf16 weights and activations with fp32 outputs and no autocast casts in the graph.
    # The heatmap the graphs output follows the subgoal loss the model was trained with (subgoal.py):
    # sigmoid for mse and focal, the spatial softmax for spatial-ce; runs from before the option used mse.
    run_args = _run_args(checkpoint, ck)
    subgoal_loss = run_args.get("subgoal_loss") or "mse"
    if subgoal_loss not in subgoal.HEATMAP_ACTIVATION:
        raise ValueError(f"{checkpoint}: unknown subgoal loss '{subgoal_loss}'")
    activation = subgoal.HEATMAP_ACTIVATION[subgoal_loss]
    reference = networks.ExportedForecaster(model, activation).eval()
    example = (torch.zeros(1, networks.GRID, networks.GRID, dtype=torch.int8), torch.zeros(1, encoding.ENCODING_SIZE))
    graphs = {"forecaster.ts": torch.float32, "forecaster_bf16.ts": torch.bfloat16}
    for file, dtype in graphs.items():
        trace_frozen(networks.ServingForecaster(model, dtype, activation).eval(), example).save(
            os.path.join(out, file))

    # Check the saved graphs against the eager reference on a batch of 2 (also proves the batch dimension is
    # free): fp32 to float precision; bf16 (8 bits of mantissa) within a bound on the heatmap and the classes.
    rng = np.random.default_rng(0)
    l1 = torch.from_numpy(rng.integers(-1, 2, size=(2, networks.GRID, networks.GRID)).astype(np.int8))
    enc = torch.from_numpy(encoding.encode_batch(np.array([[[3, 2, 1], [0, 0, 0], [0, 0, 0]],
                                                           [[2, 4, 3], [1, 6, 2], [0, 0, 0]]])))
    with torch.no_grad():
        want = reference(l1, enc)
        # Cells where the reference's two likeliest classes are within NEAR_TIE of each other may flip in bf16
        # (8 bits of mantissa): on a CPU that computes in bf16 (AVX-512 BF16, AMX) an under-trained model flips
        # about 1% of all cells that way. The bound is on the other cells; all cells keep a looser one.
        top2 = torch.softmax(model(networks.one_hot_grid(l1), enc)[0].float(), dim=1).topk(2, dim=1).values
        decisive = (top2[:, 0] - top2[:, 1]) >= NEAR_TIE
        for file, dtype in graphs.items():
            got = torch.jit.load(os.path.join(out, file))(l1, enc)
            # A spatial-softmax heatmap sums to 1 over the grid: its bound is relative to the peak value.
            heat_scale = float(want[2].max()) if activation == "spatial-softmax" else 1.0
            heat_diff = float((got[2] - want[2]).abs().max()) / max(heat_scale, 1e-30)
            same = got[0] == want[0]
            class_agree = float(same.float().mean())
            decisive_agree = float(same[decisive].float().mean()) if bool(decisive.any()) else 1.0
            if dtype == torch.float32:
                max_diff = max(float((got[1] - want[1]).abs().max()), heat_diff)
                if max_diff > 1e-4:
                    raise RuntimeError(f"{file} differs from eager by {max_diff}")
            elif heat_diff > 0.02 or decisive_agree < 0.99 or class_agree < 0.95:
                raise RuntimeError(f"{file}: heatmap differs from eager by {heat_diff} (relative to {heat_scale:g}), "
                                   f"classes agree on {decisive_agree:.4f} of the cells whose two likeliest "
                                   f"classes differ by at least {NEAR_TIE} and on {class_agree:.4f} of all cells")

    meta = {
        "name": name, "version": str(version), "model_version": f"{name}/{version}",
        "created_utc": datetime.datetime.utcnow().replace(microsecond=0).isoformat() + "Z",
        "torch": torch.__version__, "config": cfg.to_json(), "parameters": networks.count_parameters(model),
        "macs_per_sample": networks.count_macs(model),
        "encoding": encoding_layout(),
        "input": {"level1": "int8 (B, 240, 240), -1/0/1, robot frame, core/grid.h raster",
                  "encoding": f"float32 (B, {encoding.ENCODING_SIZE})"},
        "output": {"level2": "int8 (B, 240, 240)", "confidence": "float32 (B, 240, 240)",
                   "heatmap": f"float32 (B, 240, 240), 0..1, {activation} of the subgoal logits"},
        # How the heatmap was trained and what it is. The runtime's decoding (argmax refined by a parabola)
        # is valid for both activations; the peak value is a per-cell probability under sigmoid and the
        # probability mass of the peak cell under spatial-softmax.
        "subgoal": {"loss": subgoal_loss, "heatmap": activation, "decoding": "argmax"},
        "grid": {"width": networks.GRID, "height": networks.GRID, "resolution_m": dataset.RESOLUTION_M},
        "training": {"data_manifest_sha256": data_hash, "state": ck.get("state", {}),
                     "run": _portable_args(run_args),
                     "validation": ck.get("metrics", {})},
        "metrics": metrics or {},
    }
    with open(os.path.join(out, "model.json"), "w") as f:
        # Strict JSON (the C++ runtime's parser refuses NaN / Infinity, e.g. an unset best_val).
        json.dump(_finite(meta), f, indent=2, sort_keys=True, allow_nan=False)
    return meta


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--version", default="1")
    ap.add_argument("--name", default=None, help="model name (default: the config name)")
    ap.add_argument("--data", default=None, help="the training data directory (its manifest hash is recorded)")
    ap.add_argument("--metrics", default=None, help="a metrics.json (from pace-eval-forecast) to embed")
    args = ap.parse_args(argv)
    metrics = json.load(open(args.metrics)) if args.metrics else None
    meta = export(args.checkpoint, args.out, args.version, args.data, metrics, args.name)
    print(f"exported {meta['model_version']} ({meta['parameters']} parameters) to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

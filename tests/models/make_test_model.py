"""Test fixture: exports a randomly initialised compact forecaster and the outputs eager PyTorch gives.

  make_test_model.py --out DIR

Writes DIR/model (an export like the shipped one) and DIR/golden/: inputs and expected outputs as raw
little-endian arrays (level1.i8 (2, 240, 240), enc.f32 (2, 36), level2.i8, confidence.f32, heatmap.f32,
subgoal.f32 (2, 3): x, y, peak), so the C++ runtime test can compare with no numpy reader.
"""
import argparse
import os
import sys

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "models"))

from pace_models import dataset, encoding, export, networks  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    torch.manual_seed(3)
    model = networks.Forecaster(networks.CONFIGS["compact"]).eval()
    # Random BatchNorm statistics so the test exercises them (fresh ones are the identity).
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.1, 0.1)
            m.running_var.uniform_(0.5, 1.5)
    os.makedirs(args.out, exist_ok=True)
    ckpt = os.path.join(args.out, "random.pt")
    torch.save({"model": model.state_dict(), "config": model.cfg.to_json(), "state": {"step": 0}}, ckpt)
    export.export(ckpt, os.path.join(args.out, "model"), version="test")

    # Reload from the fp16 canonical artifact, exactly what the export traced.
    model, _, _ = export.load_model(os.path.join(args.out, "model", "weights.pt"))
    rng = np.random.default_rng(11)
    level1 = np.full((2, 240, 240), -1, dtype=np.int8)
    level1[:, 90:150, 100:200] = rng.integers(0, 2, size=(2, 60, 100))
    triples = np.array([[[3, 2, 1], [0, 0, 0], [0, 0, 0]], [[2, 4, 3], [1, 6, 2], [0, 0, 0]]])
    enc = encoding.encode_batch(triples)
    with torch.no_grad():
        cls, conf, heat = networks.ExportedForecaster(model)(torch.from_numpy(level1), torch.from_numpy(enc))
    golden = os.path.join(args.out, "golden")
    os.makedirs(golden, exist_ok=True)
    level1.tofile(os.path.join(golden, "level1.i8"))
    enc.astype("<f4").tofile(os.path.join(golden, "enc.f32"))
    cls.numpy().astype(np.int8).tofile(os.path.join(golden, "level2.i8"))
    conf.numpy().astype("<f4").tofile(os.path.join(golden, "confidence.f32"))
    heat.numpy().astype("<f4").tofile(os.path.join(golden, "heatmap.f32"))
    peaks = np.array([[*p, v] for p, v in (dataset.heatmap_peak_m(h) for h in heat.numpy())], dtype="<f4")
    peaks.tofile(os.path.join(golden, "subgoal.f32"))
    print("wrote", args.out)


if __name__ == "__main__":
    main()

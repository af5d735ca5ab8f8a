"""Times the serving graph against the graph the export traced before it, in one process, one thread.

  PYTHONPATH=models /usr/bin/python3 bench/models/serving_graph_bench.py [--model models/weights/compact]

Prints two tables (medians; ratios against the baseline timed in the same process):
  1. FiLM at the shapes of the compact U-Net (batch 2, bf16, channels-last): the broadcast form
     x * (1 + gamma) + beta against networks.film_channels_last;
  2. the whole forecaster at batch 1 and 2: the autocast trace of ExportedForecaster (how export.py built
     forecaster_bf16.ts before ServingForecaster) against the bf16 ServingForecaster trace.
glibc malloc is set as the C++ runtime sets it (ConfigureAllocatorForInference), so both graphs run with
the allocator the service uses.
"""
import argparse
import ctypes
import os
import statistics
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "models"))
from pace_models import encoding, export, networks  # noqa: E402

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3


def median_ms(fn, runs, warm=3):
    for _ in range(warm):
        fn()
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="models/weights/compact")
    ap.add_argument("--runs", type=int, default=15)
    args = ap.parse_args()
    libc = ctypes.CDLL("libc.so.6")
    libc.mallopt(M_MMAP_THRESHOLD, 32 << 20)
    libc.mallopt(M_TRIM_THRESHOLD, 256 << 20)
    torch.set_num_threads(1)
    bf = torch.bfloat16

    print("| FiLM shape (bf16, channels-last) | broadcast ms | film_channels_last ms | speed-up |")
    print("|---|---|---|---|")
    for c, h in [(16, 128), (32, 64), (64, 32), (128, 16), (256, 8)]:
        x = torch.randn(2, c, h, h).to(bf).contiguous(memory_format=torch.channels_last)
        g, b = torch.randn(2, c).to(bf), torch.randn(2, c).to(bf)
        base = median_ms(lambda: x * (1.0 + g[:, :, None, None]) + b[:, :, None, None], args.runs * 4)
        new = median_ms(lambda: networks.film_channels_last(x, g, b), args.runs * 4)
        print(f"| 2 x {c} x {h} x {h} | {base:.3f} | {new:.3f} | {base / new:.2f}x |")

    model, _, _ = export.load_model(os.path.join(args.model, "weights.pt"))
    example = (torch.zeros(1, networks.GRID, networks.GRID, dtype=torch.int8), torch.zeros(1, encoding.ENCODING_SIZE))
    with torch.autocast(device_type="cpu", dtype=bf):
        before = export.trace_frozen(networks.ExportedForecaster(model.to(memory_format=torch.channels_last)).eval(), example)
    serving = export.trace_frozen(networks.ServingForecaster(model, bf).eval(), example)
    print()
    print("| forecaster, bf16, 1 thread | autocast trace ms | ServingForecaster ms | speed-up |")
    print("|---|---|---|---|")
    rng = np.random.default_rng(0)
    for batch in (1, 2):
        l1 = torch.from_numpy(rng.integers(-1, 2, size=(batch, networks.GRID, networks.GRID)).astype(np.int8))
        enc = torch.from_numpy(encoding.encode_batch(np.array([[[3, 2, 1], [0, 0, 0], [0, 0, 0]]] * batch)))
        with torch.no_grad():
            base = median_ms(lambda: before(l1, enc), args.runs)
            new = median_ms(lambda: serving(l1, enc), args.runs)
        print(f"| batch {batch} | {base:.1f} | {new:.1f} | {base / new:.2f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

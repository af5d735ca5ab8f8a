#!/usr/bin/env bash
# The main job: builds the Release configuration and runs the most complete end-to-end path that exists.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${PACE_JOBS:-$(nproc)}"
cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"
bin=build/release/bin
out="${PACE_DEMO_OUT:-build/demo}"
mkdir -p "$out"
echo "== PaceForecaster demo: the wire contract (pace.v1 conversion benchmark)"
"$bin/pace_core_bench" --benchmark_min_time=0.2

#!/usr/bin/env bash
# The main job: builds the Release configuration and runs the fleet demo — pace-server with the shipped
# model, simulated robots in held-out worlds, the oracle supervisor co-driving them with pace notes. Prints
# each robot's outcome and the forecast age, and writes a PNG of all trajectories (build/demo/fleet.png).
# While it runs it prints the address of the supervisor console (pace-console) to watch the fleet live in a
# browser. Loopback only, bounded in time.
#   scripts/demo.sh [--robots N] [--max-time S]     (other flags go to scripts/fleet_demo.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${PACE_JOBS:-$(nproc)}"
cmake --preset release >/dev/null
cmake --build --preset release -j "$jobs"
out="${PACE_DEMO_OUT:-build/demo}"
mkdir -p "$out"
echo "== PaceForecaster fleet demo (pace-server + simulated robots + oracle supervisor)"
exec scripts/fleet_demo.sh --build build/release --out "$out" "$@"

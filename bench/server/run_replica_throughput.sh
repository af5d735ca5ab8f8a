#!/usr/bin/env bash
# Fleet throughput with two replicas against one, on the same machine: N robots stream observations at
# HZ each over Fleet.Connect for SECS seconds (pace-load's Fleet mode) against
#   1. one pace-server on Redis with the defaults for 2 cores (2 inference workers x 1 thread), then
#   2. two replicas A and B on the same Redis, each with 1 inference worker x 1 thread (the same two
#      compute threads in all), the robots split over both (robot i to replica i mod 2).
# Both setups share one machine's cores, so on a small machine this measures what a second replica costs,
# not what it gains: the gain needs a second machine (bench/README.md, "Delivery between replicas").
# Prints pace-load's fleet row for each setup. The robots ask more than the cores can serve (at 5 Hz, 32
# robots ask 160 forecasts/s), so the forecasts per second are the capacity.
# Usage: bench/server/run_replica_throughput.sh [BUILD_DIR] [MODEL_DIR] [ROBOTS] [HZ] [SECS]
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build/release}"
model="${2:-models/weights/compact}"
robots="${3:-32}"
hz="${4:-5}"
secs="${5:-20}"
bin="$build/bin"
# shellcheck source=replicas_common.sh
source bench/server/replicas_common.sh
port_one=$((base + 1)) port_a=$((base + 2)) port_b=$((base + 3))

echo "== one replica, 2 inference workers x 1 thread: $robots robots at $hz Hz =="
start_replica one "$port_one" --inference-workers 2 --threads 1
one_pid=${pids[-1]}
wait_ready one
"$bin/pace-load" --target "127.0.0.1:$port_one" --robots "$robots" --robot-rate "$hz" --seconds "$secs" \
    --label "one replica, 2x1" | tail -n 3 || echo "(a robot got no forecast)"
kill "$one_pid"
wait "$one_pid" 2>/dev/null || true

echo "== two replicas, 1 inference worker x 1 thread each: $robots robots at $hz Hz, split =="
start_replica A "$port_a" --inference-workers 1 --threads 1
start_replica B "$port_b" --inference-workers 1 --threads 1
wait_ready A B
"$bin/pace-load" --target "127.0.0.1:$port_a,127.0.0.1:$port_b" --robots "$robots" --robot-rate "$hz" \
    --seconds "$secs" --label "two replicas, 1x1 each" | tail -n 3 || echo "(a robot got no forecast)"

#!/usr/bin/env bash
# Delivery between replicas: two pace-server replicas (A, B) on one Redis, N robots connected to B, a
# supervisor sending notes and emergency stops through B itself (the one-replica baseline) and through A
# (the note or stop crosses replicas: stored by A, announced over Redis pub/sub, read and pushed by B);
# then the robots split over A and B, the supervisor on A (a stop reaches half directly, half across).
# Prints one row per run (pace-load's Fleet delivery mode, bench/server/delivery_load.h). Issue targets:
# cross-replica note delivery p99 under 50 ms, an emergency stop to 64 robots p99 under 100 ms.
# Usage: bench/server/run_replicas.sh [BUILD_DIR] [MODEL_DIR] [ROBOTS] [NOTES] [STOPS]
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build/release}"
model="${2:-models/weights/compact}"
robots="${3:-64}"
notes="${4:-200}"
stops="${5:-20}"
bin="$build/bin"
# shellcheck source=replicas_common.sh
source bench/server/replicas_common.sh
port_a=$((base + 1)) port_b=$((base + 2))
start_replica A "$port_a"
start_replica B "$port_b"
wait_ready A B

echo "== one replica: robots on B, supervisor on B =="
"$bin/pace-load" --target "127.0.0.1:$port_b" --send-through "127.0.0.1:$port_b" --robots "$robots" \
    --notes "$notes" --stops "$stops" --label "B to B, $robots robots"
echo "== across replicas: robots on B, supervisor on A =="
"$bin/pace-load" --target "127.0.0.1:$port_b" --send-through "127.0.0.1:$port_a" --robots "$robots" \
    --notes "$notes" --stops "$stops" --label "A to B, $robots robots"
echo "== robots split over A and B, supervisor on A =="
"$bin/pace-load" --target "127.0.0.1:$port_a,127.0.0.1:$port_b" --send-through "127.0.0.1:$port_a" \
    --robots "$robots" --notes "$notes" --stops "$stops" --label "A to A and B, $robots robots"

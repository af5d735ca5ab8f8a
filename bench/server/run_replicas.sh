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
dir=$(mktemp -d)
base=$((20000 + RANDOM % 20000))
redis_port=$base port_a=$((base + 1)) port_b=$((base + 2))
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true; rm -rf "$dir"' EXIT

redis-server --port "$redis_port" --bind 127.0.0.1 --dir "$dir" --appendonly yes --appendfsync everysec \
    --save "" --logfile "$dir/redis.log" &
pids+=($!)
for _ in $(seq 1 100); do redis-cli -p "$redis_port" ping >/dev/null 2>&1 && break; sleep 0.1; done

start_replica() {  # $1 = name, $2 = port
  "$bin/pace-server" --listen "127.0.0.1:$2" --metrics-listen "" --model "$model" \
      --fleet-redis "127.0.0.1:$redis_port" --replica-id "$1" >"$dir/$1.log" 2>&1 &
  pids+=($!)
}
start_replica A "$port_a"
start_replica B "$port_b"
for name in A B; do
  for _ in $(seq 1 1200); do grep -q "ready" "$dir/$name.log" && break; sleep 0.1; done
  grep -q "ready" "$dir/$name.log" || { echo "replica $name did not become ready" >&2; cat "$dir/$name.log" >&2; exit 1; }
done

echo "== one replica: robots on B, supervisor on B =="
"$bin/pace-load" --target "127.0.0.1:$port_b" --send-through "127.0.0.1:$port_b" --robots "$robots" \
    --notes "$notes" --stops "$stops" --label "B to B, $robots robots"
echo "== across replicas: robots on B, supervisor on A =="
"$bin/pace-load" --target "127.0.0.1:$port_b" --send-through "127.0.0.1:$port_a" --robots "$robots" \
    --notes "$notes" --stops "$stops" --label "A to B, $robots robots"
echo "== robots split over A and B, supervisor on A =="
"$bin/pace-load" --target "127.0.0.1:$port_a,127.0.0.1:$port_b" --send-through "127.0.0.1:$port_a" \
    --robots "$robots" --notes "$notes" --stops "$stops" --label "A to A and B, $robots robots"

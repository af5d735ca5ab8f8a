# Sourced by the replica benchmarks (run_replicas.sh, run_replica_throughput.sh): a private redis-server on a
# free-ish loopback port in a temporary directory, and pace-server replicas on it. Expects `bin` (the build's
# bin folder) and `model` (the model directory) to be set. Sets `dir`, `redis_port` and `base` (the first of
# the ports this run uses: base + 1, base + 2, ... are for the replicas) and kills everything it started on
# exit.
dir=$(mktemp -d)
base=$((20000 + RANDOM % 20000))
redis_port=$base
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true; rm -rf "$dir"' EXIT

redis-server --port "$redis_port" --bind 127.0.0.1 --dir "$dir" --appendonly yes --appendfsync everysec \
    --save "" --logfile "$dir/redis.log" &
pids+=($!)
for _ in $(seq 1 100); do redis-cli -p "$redis_port" ping >/dev/null 2>&1 && break; sleep 0.1; done

# start_replica NAME PORT [pace-server flags...]: in the background, logging to $dir/NAME.log; its pid is
# the last of `pids`.
start_replica() {
  local name="$1" port="$2"
  shift 2
  "$bin/pace-server" --listen "127.0.0.1:$port" --metrics-listen "" --model "$model" \
      --fleet-redis "127.0.0.1:$redis_port" --replica-id "$name" "$@" >"$dir/$name.log" 2>&1 &
  pids+=($!)
}

# wait_ready NAME...: until each replica logs that it is ready (at most 120 s each), else exits.
wait_ready() {
  local name
  for name in "$@"; do
    for _ in $(seq 1 1200); do grep -q "ready" "$dir/$name.log" && break; sleep 0.1; done
    grep -q "ready" "$dir/$name.log" || { echo "replica $name did not become ready" >&2; cat "$dir/$name.log" >&2; exit 1; }
  done
}

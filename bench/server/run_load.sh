#!/usr/bin/env bash
# The standard pace-server load runs, all against loopback, each bounded in time:
#   1. gRPC overhead: one caller back to back, against the in-process runtime at batch 1 (same run);
#   2. 16 concurrent callers: one inference worker of 2 threads at max batch 4 and at max batch 1 (the
#      batch-size-1 reference), and the defaults (2 workers of 1 thread, max batch 2), back to back and at 60/s;
#   3. overload: 128 callers against a queue of 8, which must answer RESOURCE_EXHAUSTED fast;
#   4. Fleet: 8 robots streaming observations at 5 Hz each over Fleet.Connect against the defaults, the
#      forecast age per robot (issue target: p99 under 300 ms for every robot).
# Usage: bench/server/run_load.sh [BUILD_DIR] [MODEL_DIR] [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build/release}"
model="${2:-models/weights/compact}"
secs="${3:-15}"
bin="$build/bin"
port=$((20000 + RANDOM % 20000))
log=$(mktemp -d)

start_server() {  # $1 = max batch size, $2 = queue capacity, then extra pace-server flags
  local batch=$1 capacity=$2
  shift 2
  "$bin/pace-server" --listen "127.0.0.1:$port" --metrics-listen "" --model "$model" \
      --max-batch-size "$batch" --queue-capacity "$capacity" "$@" >"$log/server.log" 2>&1 &
  server_pid=$!
  for _ in $(seq 1 600); do
    grep -q "ready" "$log/server.log" && return 0
    sleep 0.1
  done
  echo "pace-server did not become ready" >&2; cat "$log/server.log" >&2; exit 1
}
stop_server() { kill -TERM "$server_pid"; wait "$server_pid"; }
trap 'kill $server_pid 2>/dev/null || true' EXIT

echo "== 1. gRPC overhead (1 caller, back to back; 1 worker x 2 threads like the in-process baseline) =="
start_server 4 64 --inference-workers 1 --threads 2
"$bin/pace-load" --target "127.0.0.1:$port" --callers 1 --seconds "$secs" --baseline-model "$model" --label "1 caller"
echo "== 2a. 16 callers, 1 worker x 2 threads, max batch 4 =="
"$bin/pace-load" --target "127.0.0.1:$port" --callers 16 --seconds "$secs" --label "16 callers, 1x2, batch<=4"
stop_server
echo "== 2b. 16 callers, 1 worker x 2 threads, max batch 1 (the batch-size-1 reference) =="
start_server 1 64 --inference-workers 1 --threads 2
"$bin/pace-load" --target "127.0.0.1:$port" --callers 16 --seconds "$secs" --label "16 callers, 1x2, batch=1"
"$bin/pace-load" --target "127.0.0.1:$port" --callers 16 --rate 60 --seconds "$secs" --label "16 callers at 60/s, 1x2, batch=1"
stop_server
echo "== 2c. 16 callers, the defaults: 2 workers x 1 thread, max batch 2 =="
start_server 2 64
"$bin/pace-load" --target "127.0.0.1:$port" --callers 1 --seconds "$secs" --label "1 caller, 2x1, batch<=2"
"$bin/pace-load" --target "127.0.0.1:$port" --callers 16 --seconds "$secs" --label "16 callers, 2x1, batch<=2"
"$bin/pace-load" --target "127.0.0.1:$port" --callers 16 --rate 60 --seconds "$secs" --label "16 callers at 60/s, 2x1, batch<=2"
stop_server
echo "== 3. overload: 128 callers, queue capacity 8 =="
start_server 2 8
"$bin/pace-load" --target "127.0.0.1:$port" --callers 128 --seconds "$secs" --label "128 callers, queue 8"
grep -o "VmHWM.*" /proc/$server_pid/status || true
stop_server
echo "== 4. Fleet: 8 robots at 5 Hz, the defaults =="
start_server 2 64
"$bin/pace-load" --target "127.0.0.1:$port" --robots 8 --robot-rate 5 --seconds "$secs" --label "8 robots at 5 Hz, 2x1, batch<=2"
stop_server

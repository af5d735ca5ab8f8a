#!/usr/bin/env bash
# The console under a fleet, measured (client/console/README.md, "Measured"): pace-server (no auth), pace-load
# streaming N synthetic robots at H Hz over Fleet.Connect, pace-console, and the page in headless Chromium
# watching one robot (measure.js). Prints the page's numbers and pace-console's CPU over the window.
# Usage: measure_console.sh BIN_DIR MODEL_DIR [ROBOTS=16] [HZ=5] [SECONDS=20]
set -euo pipefail
bin=$1 model=$2 robots=${3:-16} hz=${4:-5} seconds=${5:-20}
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
work="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

"$bin/pace-server" --listen 127.0.0.1:0 --metrics-listen "" --model "$model" --fleet-db ":memory:" \
  >"$work/server.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 600); do grep -q "ready" "$work/server.log" && break; sleep 0.1; done
port=$(grep -o "listening on port [0-9]*" "$work/server.log" | grep -o "[0-9]*$")
"$bin/pace-load" --target "127.0.0.1:$port" --robots "$robots" --robot-rate "$hz" --seconds $(( seconds + 60 )) \
  >"$work/load.log" 2>&1 &
pids+=($!)
"$bin/pace-console" --listen 127.0.0.1:0 --server "127.0.0.1:$port" >"$work/console.log" 2>&1 &
console_pid=$!
pids+=($console_pid)
for _ in $(seq 1 100); do grep -q "console on http" "$work/console.log" && break; sleep 0.1; done
url=$(grep -o "http://[0-9.]*:[0-9]*/" "$work/console.log" | head -n 1)

ticks() { awk '{print $14 + $15}' "/proc/$console_pid/stat"; }
start_ticks=$(ticks) start_s=$(date +%s.%N)
node "$here/measure.js" --url "$url" --token any --robots "$robots" --seconds "$seconds" --hz "$hz" --work "$work"
end_ticks=$(ticks) end_s=$(date +%s.%N)
awk -v t=$(( end_ticks - start_ticks )) -v hz="$(getconf CLK_TCK)" -v a="$start_s" -v b="$end_s" \
  'BEGIN { printf "pace-console CPU: %.1f %% of one core over %.1f s (page open, notes included)\n", 100 * t / hz / (b - a), b - a }'
echo "machine: $(nproc) cores; $robots robots at $hz Hz (pace-load), model $(basename "$model")"

#!/usr/bin/env bash
# The console page in a real browser: pace-server (test model, auth file), two simulated robots (pace-robot)
# in an L-shaped corridor, pace-console, and headless Chromium driven by browser_test.js (puppeteer-core).
# The page must refuse a wrong token with a clear message, list both robots, draw the map, deliver a typed
# note (checked with pace-supervisor list, i.e. through the Fleet API) and engage and release emergency stops.
# Saves WORK_DIR/console.png.
# Usage: browser_test.sh PACE_SERVER PACE_ROBOT PACE_CONSOLE PACE_SUPERVISOR MODEL_DIR WORK_DIR
# Environment: PACE_CHROMIUM (default: chromium on PATH), PACE_NODE (default: node on PATH).
set -euo pipefail
server=$1 robot=$2 console=$3 supervisor=$4 model=$5 work=$6
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
chromium="${PACE_CHROMIUM:-$(command -v chromium || true)}"
node="${PACE_NODE:-$(command -v node || true)}"
[[ -x "$chromium" ]] || { echo "FAIL: no chromium (Debian package chromium; scripts/setup-deps.sh installs it)"; exit 1; }
[[ -x "$node" ]] || { echo "FAIL: no node (Debian packages nodejs and npm; scripts/setup-deps.sh installs them)"; exit 1; }
[[ -d "$here/node_modules/puppeteer-core" ]] || {
  echo "FAIL: puppeteer-core is not installed in $here: run scripts/setup-deps.sh (it runs npm ci there)"; exit 1; }

rm -rf "$work" && mkdir -p "$work/out"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

cat > "$work/auth.json" <<'JSON'
{"supervisor_token": "console-test-token", "robots": {"robot-1": "t-1", "robot-2": "t-2"}}
JSON
# An L: 14 m east along a 2 m corridor, then 12 m north; slow robots (0.5 m/s) so both are still driving
# while the page is tested. They plan on Level-1 alone (--stale-s: no forecast is fresh enough), so the test
# model's untrained forecasts cannot steer them into a wall and off the fleet; forecasts still flow and are
# drawn.
cat > "$work/world.json" <<'JSON'
{"format": "pace.world", "version": 1,
 "outer": [[0, 0], [14, 0], [14, 14], [12, 14], [12, 2], [0, 2]], "holes": [],
 "meta": {"path": [[1, 1], [13, 1], [13, 13]]}}
JSON

"$server" --listen 127.0.0.1:0 --metrics-listen "" --model "$model" --auth-file "$work/auth.json" \
  --fleet-db ":memory:" --threads 1 >"$work/server.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 600); do grep -q "ready" "$work/server.log" && break; sleep 0.1; done
grep -q "ready" "$work/server.log" || { cat "$work/server.log"; echo "FAIL: server not ready"; exit 1; }
port=$(grep -o "listening on port [0-9]*" "$work/server.log" | grep -o "[0-9]*$")
target="127.0.0.1:$port"

for i in 1 2; do
  "$robot" --server "$target" --robot-id "robot-$i" --token "t-$i" --world "$work/world.json" --out "$work/out" \
    --rate 5 --max-time 100 --v-max 0.5 --stale-s 0.001 >"$work/robot-$i.log" 2>&1 &
  pids+=($!)
done

"$console" --listen 127.0.0.1:0 --server "$target" >"$work/console.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 100); do grep -q "console on http" "$work/console.log" && break; sleep 0.1; done
url=$(grep -o "http://[0-9.]*:[0-9]*/" "$work/console.log" | head -n 1)
[[ -n "$url" ]] || { cat "$work/console.log"; echo "FAIL: pace-console did not start"; exit 1; }

status=0
PACE_CHROMIUM="$chromium" "$node" "$here/browser_test.js" --url "$url" --token console-test-token \
  --server "$target" --supervisor "$supervisor" --work "$work" || status=$?
if [[ $status -ne 0 ]]; then
  echo "--- console.log"; tail -n 20 "$work/console.log"
  echo "--- server.log"; tail -n 20 "$work/server.log"
  echo "--- robot-1.log"; tail -n 10 "$work/robot-1.log"
  exit "$status"
fi
echo "ok: screenshot $work/console.png"

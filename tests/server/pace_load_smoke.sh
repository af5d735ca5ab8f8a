#!/usr/bin/env bash
# pace-load against a real pace-server on a loopback port the OS picks: the Forecaster mode (2 callers)
# and the Fleet mode (2 robots at 5 Hz, with robot tokens from an auth file) both print their tables and
# every call / every robot is answered.
# Usage: pace_load_smoke.sh PACE_SERVER PACE_LOAD MODEL_DIR WORK_DIR
set -euo pipefail
server=$1 load=$2 model=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
cat > "$work/auth.json" <<'JSON'
{"supervisor_token": "s-token", "robots": {"r-1": "t-1", "r-2": "t-2", "r-3": "t-3"}}
JSON
"$server" --listen 127.0.0.1:0 --metrics-listen "" --model "$model" --auth-file "$work/auth.json" \
  --fleet-db "$work/fleet.db" >"$work/server.log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
for _ in $(seq 1 300); do grep -q "ready" "$work/server.log" && break; sleep 0.1; done
grep -q "ready" "$work/server.log" || { cat "$work/server.log"; exit 1; }
port=$(grep -o "listening on port [0-9]*" "$work/server.log" | grep -o "[0-9]*$")

"$load" --target "127.0.0.1:$port" --callers 2 --seconds 2 --label forecaster >"$work/forecaster.txt"
cat "$work/forecaster.txt"
grep -q "^| forecaster | 2 | max | " "$work/forecaster.txt"
grep "^| forecaster" "$work/forecaster.txt" | grep -q "| none |" || { echo "forecaster calls failed"; exit 1; }

"$load" --target "127.0.0.1:$port" --robots 2 --robot-rate 5 --seconds 2 --auth-file "$work/auth.json" \
  --label fleet >"$work/fleet.txt"
cat "$work/fleet.txt"
# The first two robots of the auth file, by id, each streamed and got forecasts on an OK stream.
for r in r-1 r-2; do
  row=$(grep "^| $r |" "$work/fleet.txt")
  forecasts=$(echo "$row" | awk -F'|' '{gsub(/ /, "", $4); print $4}')
  [[ "$forecasts" -gt 0 ]] || { echo "$r got no forecasts"; exit 1; }
  echo "$row" | grep -q "| OK |$" || { echo "$r: stream failed"; exit 1; }
done
grep -q "^| fleet | 2 | 5.0 | " "$work/fleet.txt"

# A wrong token is refused: the stream ends UNAUTHENTICATED and pace-load says the robot got nothing.
sed 's/"t-1"/"wrong"/' "$work/auth.json" > "$work/bad_auth.json"
if "$load" --target "127.0.0.1:$port" --robots 1 --seconds 1 --auth-file "$work/bad_auth.json" >"$work/bad.txt"; then
  echo "a robot with a wrong token was served"; cat "$work/bad.txt"; exit 1
fi
grep -q "UNAUTHENTICATED" "$work/bad.txt" || { cat "$work/bad.txt"; exit 1; }
kill -TERM $pid
wait $pid

#!/usr/bin/env bash
# The fleet demo: pace-server with the shipped model, N simulated robots (pace-robot) in held-out worlds
# (the test split of freshly generated worlds), and the oracle supervisor co-driving all of them with
# natural-language pace notes. Prints the per-robot outcome table and the fleet's forecast age p99, writes a
# PNG of all trajectories. Loopback only; bounded in time. While it runs, pace-console serves the supervisor
# console (client/console/README.md) on --console (default 127.0.0.1:8470, or a free port when that one is
# taken): its address and token are printed so a person can watch the fleet live.
#
#   scripts/fleet_demo.sh [--build DIR] [--robots N] [--rate HZ] [--max-time S] [--out DIR] [--robot PRESET]
#                         [--console HOST:PORT | --no-console]
#   (--robot: every robot's preset, planner/presets.h, e.g. f1tenth for a fleet of cars; default diff-drive)
#   (model: $PACE_MODEL_DIR, else models/weights/compact)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${PACE_BUILD_DIR:-$ROOT/build/release}"
ROBOTS=8
RATE=5
MAX_TIME=60
OUT="$ROOT/build/demo"
ROBOT_PRESET=diff-drive
CONSOLE=127.0.0.1:8470
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) BUILD="$2"; shift 2 ;;
    --robots) ROBOTS="$2"; shift 2 ;;
    --rate) RATE="$2"; shift 2 ;;
    --max-time) MAX_TIME="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --robot) ROBOT_PRESET="$2"; shift 2 ;;
    --console) CONSOLE="$2"; shift 2 ;;
    --no-console) CONSOLE=""; shift ;;
    *) echo "fleet_demo.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
MODEL="${PACE_MODEL_DIR:-$ROOT/models/weights/compact}"
BIN="$BUILD/bin"
for exe in pace-server pace-robot pace-oracle pace-fleet-report pace-datagen; do
  [[ -x "$BIN/$exe" ]] || { echo "fleet_demo.sh: $BIN/$exe not built" >&2; exit 2; }
done
[[ -f "$MODEL/model.json" ]] || { echo "fleet_demo.sh: no model at $MODEL (set PACE_MODEL_DIR)" >&2; exit 2; }

WORK="$(mktemp -d)"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
mkdir -p "$OUT"
rm -f "$OUT"/*.result.json "$OUT"/*.png "$OUT"/*.csv

# Held-out worlds: the test split (80 % of 10 worlds here, so there are enough for the fleet).
# Enough worlds that each split gets some (pace-datagen refuses fewer): robots reuse test worlds in turn.
WORLDS_N=$(( ROBOTS * 5 / 4 + 2 ))
(( WORLDS_N < 12 )) && WORLDS_N=12
"$BIN/pace-datagen" --worlds "$WORLDS_N" --seed 2024 --out "$WORK/data" --samples-per-world 1 \
  --train-fraction 0.1 --val-fraction 0.1 --threads 2 --quiet 2>"$WORK/datagen.log"
mapfile -t TEST_WORLDS < <(grep -l '"split": *"test"' "$WORK"/data/worlds/*.json | sort)
[[ ${#TEST_WORLDS[@]} -gt 0 ]] || { echo "fleet_demo.sh: no test-split worlds" >&2; exit 1; }

# Tokens: one per robot and one for the supervisor.
{
  echo '{"supervisor_token": "supervisor-demo-token", "robots": {'
  for i in $(seq 1 "$ROBOTS"); do
    sep=","; [[ $i -eq $ROBOTS ]] && sep=""
    echo "  \"robot-$i\": \"robot-$i-token\"$sep"
  done
  echo '}}'
} > "$WORK/auth.json"

PORT=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"$BIN/pace-server" --listen "127.0.0.1:$PORT" --metrics-listen "" --model "$MODEL" --auth-file "$WORK/auth.json" \
  --fleet-db "$WORK/fleet.db" --max-queue-delay-ms 5 >"$WORK/server.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 1 600); do
  grep -q "ready" "$WORK/server.log" && break
  grep -q "failed to load" "$WORK/server.log" && { cat "$WORK/server.log" >&2; exit 1; }
  sleep 0.2
done
grep -q "ready" "$WORK/server.log" || { echo "fleet_demo.sh: server not ready" >&2; cat "$WORK/server.log" >&2; exit 1; }
echo "pace-server on 127.0.0.1:$PORT, model $MODEL; $ROBOTS robots at $RATE Hz"

# The supervisor console, so a person can watch: the fixed address when it is free, else one the OS picks.
if [[ -n "$CONSOLE" && -x "$BIN/pace-console" ]]; then
  for listen in "$CONSOLE" "${CONSOLE%:*}:0"; do
    "$BIN/pace-console" --listen "$listen" --server "127.0.0.1:$PORT" >"$WORK/console.log" 2>&1 &
    CONSOLE_PID=$!
    for _ in $(seq 1 50); do
      grep -q "console on http" "$WORK/console.log" && break
      kill -0 "$CONSOLE_PID" 2>/dev/null || break
      sleep 0.1
    done
    if grep -q "console on http" "$WORK/console.log"; then PIDS+=("$CONSOLE_PID"); break; fi
    kill "$CONSOLE_PID" 2>/dev/null || true
  done
  CONSOLE_URL=$(grep -o "http://[^ ]*/" "$WORK/console.log" | head -n 1 || true)
  if [[ -n "$CONSOLE_URL" ]]; then
    echo "watch live: $CONSOLE_URL  (supervisor token: supervisor-demo-token; the console stops with the demo)"
  else
    echo "fleet_demo.sh: pace-console did not start (the demo goes on without it):" >&2
    cat "$WORK/console.log" >&2
  fi
fi

ORACLE_ARGS=()
ROBOT_PIDS=()
for i in $(seq 1 "$ROBOTS"); do
  world="${TEST_WORLDS[$(( (i - 1) % ${#TEST_WORLDS[@]} ))]}"
  ORACLE_ARGS+=(--robot "robot-$i=$world")
  "$BIN/pace-robot" --server "127.0.0.1:$PORT" --robot-id "robot-$i" --token "robot-$i-token" --world "$world" \
    --out "$OUT" --rate "$RATE" --max-time "$MAX_TIME" --robot "$ROBOT_PRESET" >"$WORK/robot-$i.log" 2>&1 &
  ROBOT_PIDS+=($!)
  PIDS+=($!)
done
"$BIN/pace-oracle" --server "127.0.0.1:$PORT" --token supervisor-demo-token "${ORACLE_ARGS[@]}" \
  --duration $(( MAX_TIME + 20 )) >"$WORK/oracle.log" 2>&1 &
PIDS+=($!)
for p in "${ROBOT_PIDS[@]}"; do wait "$p" || true; done
cat "$WORK"/robot-*.log
echo "--- oracle pace notes ---"
head -n 40 "$WORK/oracle.log"
"$BIN/pace-fleet-report" --dir "$OUT" --png "$OUT/fleet.png"

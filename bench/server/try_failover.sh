#!/usr/bin/env bash
# The failover by hand: Redis and two replicas A and B on loopback, a simulated robot (pace-robot) given
# both servers and connected to A, a note sent through B (it reaches the robot through A), then A killed
# with SIGKILL. Prints ListRobots on B before and after: the robot reconnects to B and keeps its note,
# aged by the distance it drove (server/README.md, "Several replicas").
# Usage: bench/server/try_failover.sh [BUILD_DIR] [MODEL_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build/release}"
model="${2:-models/weights/compact}"
bin="$build/bin"
# shellcheck source=replicas_common.sh
source bench/server/replicas_common.sh
"$bin/pace-datagen" --worlds 10 --seed 2024 --out "$dir/data" --samples-per-world 1 >/dev/null 2>&1
world=$(grep -l '"split": *"test"' "$dir"/data/worlds/*.json | sort | head -1)
port_a=$((base + 1)) port_b=$((base + 2))
start_replica A "$port_a"
pid_a=${pids[-1]}
start_replica B "$port_b"
wait_ready A B
"$bin/pace-robot" --server "127.0.0.1:$port_a,127.0.0.1:$port_b" --robot-id r1 --world "$world" \
    --out "$dir" --max-time 60 --v-max 1 >"$dir/robot.log" 2>&1 &
pids+=($!)
sleep 4
echo "== ListRobots on B: r1 is held by A"
"$bin/pace-supervisor" --server "127.0.0.1:$port_b" list
echo "== a note through B"
"$bin/pace-supervisor" --server "127.0.0.1:$port_b" send --robot r1 --text "sharp left in 30 m" --ttl 120
sleep 2
echo "== A killed (SIGKILL)"
kill -9 "$pid_a"
wait "$pid_a" 2>/dev/null || true
sleep 8
echo "== ListRobots on B: r1 reconnected here, its note aged by the distance it drove"
"$bin/pace-supervisor" --server "127.0.0.1:$port_b" list

#!/usr/bin/env bash
# Soak: a fleet that connects, streams, disconnects and reconnects against one pace-server for a set time,
# while a supervisor sends notes and engages and clears emergency stops. Every minute it samples the
# server's resident memory, open file descriptors and threads, and the fleet's forecast p99 of that
# minute, and prints a table. It fails (exit 1) if memory or descriptors grew by more than 10% between
# the end of minute 5 and the last minute (the first minutes are warm-up: allocator pools, gRPC threads).
#
#   bench/server/soak.sh [--minutes 30] [--robots 8] [--rate 5] [--build build/release] [--out DIR]
#
# Each minute: pace-load --robots N runs for 50 s (every robot connects, says hello, streams at --rate Hz,
# acknowledges its notes, and disconnects at the end), so the fleet reconnects once a minute. Meanwhile a
# note goes to every robot every 2 s and an emergency stop is engaged and cleared every 10 s. Not part of
# CI: it is meant to run for half an hour (bench/results/reliability.md has the table of a 30-minute run).
set -euo pipefail
minutes=30 robots=8 rate=5 build=build/release out=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --minutes) minutes="$2"; shift 2 ;;
    --robots) robots="$2"; shift 2 ;;
    --rate) rate="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) echo "usage: $0 [--minutes M] [--robots N] [--rate HZ] [--build DIR] [--out DIR]" >&2; exit 2 ;;
  esac
done
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "${root}"
for exe in pace-server pace-load pace-supervisor; do
  [[ -x "${build}/bin/${exe}" ]] || { echo "soak: ${build}/bin/${exe} missing (build first)" >&2; exit 2; }
done
[[ -n "${out}" ]] || out="$(mktemp -d)"
mkdir -p "${out}"

# Auth: robots soak-1..N and a supervisor token.
python3 - "${out}/auth.json" "${robots}" <<'EOF'
import json, sys
n = int(sys.argv[2])
json.dump({"supervisor_token": "soak-supervisor",
           "robots": {f"soak-{i}": f"soak-token-{i}" for i in range(1, n + 1)}}, open(sys.argv[1], "w"))
EOF
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"${build}/bin/pace-server" --listen "127.0.0.1:${port}" --metrics-listen "" --auth-file "${out}/auth.json" \
  --fleet-db "${out}/fleet.db" > "${out}/server.log" 2>&1 &
server=$!
sup=("${build}/bin/pace-supervisor" --server "127.0.0.1:${port}" --token soak-supervisor)
cleanup() {
  kill "${supervisor_loop:-}" 2>/dev/null || true
  kill "${server}" 2>/dev/null || true
  wait 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 1 600); do
  grep -q "ready" "${out}/server.log" && break
  kill -0 "${server}" 2>/dev/null || { echo "soak: pace-server exited (see ${out}/server.log)" >&2; exit 1; }
  sleep 0.2
done
grep -q "ready" "${out}/server.log" || { echo "soak: the model never became ready" >&2; exit 1; }

# The supervisor: a note to every robot every 2 s, a stop engaged and cleared every 10 s.
(
  i=0
  while true; do
    "${sup[@]}" send --all --text "sharp left in 8 m then right in 15 m" --ttl 5 > /dev/null 2>&1 || true
    i=$((i + 1))
    if (( i % 5 == 0 )); then
      "${sup[@]}" estop --all --engage --reason soak > /dev/null 2>&1 || true
      sleep 0.5
      "${sup[@]}" estop --all --clear --reason soak > /dev/null 2>&1 || true
    fi
    sleep 2
  done
) &
supervisor_loop=$!

sample() {  # prints: rss_mb fds threads
  local rss threads fds
  rss=$(awk '/^VmRSS/ {print $2}' "/proc/${server}/status")
  threads=$(awk '/^Threads/ {print $2}' "/proc/${server}/status")
  fds=$(ls "/proc/${server}/fd" | wc -l)
  echo "$(awk -v k="${rss}" 'BEGIN {printf "%.1f", k / 1024}') ${fds} ${threads}"
}

table="${out}/soak.md"
{
  echo "| minute | RSS MB | open fds | threads | forecasts/s | age p99 ms | worst robot p99 ms |"
  echo "|---|---|---|---|---|---|---|"
} > "${table}"
cat "${table}"
rss5="" fds5=""
for m in $(seq 1 "${minutes}"); do
  start=$(date +%s)
  load_rc=0
  "${build}/bin/pace-load" --target "127.0.0.1:${port}" --robots "${robots}" --robot-rate "${rate}" \
    --seconds 50 --auth-file "${out}/auth.json" --label "minute ${m}" > "${out}/load-${m}.txt" 2>&1 || load_rc=$?
  # The fleet row of pace-load: | run | robots | Hz each | observations/s | forecasts/s | age p50 | age p99 | worst p99 |
  # (none when pace-load failed: the minute's figures are "?" and its exit status is noted).
  row=$(grep "^| minute ${m} |" "${out}/load-${m}.txt" | tail -1 || true)
  [[ ${load_rc} -eq 0 ]] || echo "soak: minute ${m}: pace-load exited ${load_rc} (see ${out}/load-${m}.txt)" >&2
  fps=$(echo "${row}" | awk -F'|' '{gsub(/ /, "", $6); print $6}')
  p99=$(echo "${row}" | awk -F'|' '{gsub(/ /, "", $8); print $8}')
  worst=$(echo "${row}" | awk -F'|' '{gsub(/ /, "", $9); print $9}')
  read -r rss fds threads < <(sample)
  line="| ${m} | ${rss} | ${fds} | ${threads} | ${fps:-?} | ${p99:-?} | ${worst:-?} |"
  echo "${line}" | tee -a "${table}"
  if [[ "${m}" -eq 5 ]]; then rss5="${rss}" fds5="${fds}"; fi
  kill -0 "${server}" 2>/dev/null || { echo "soak: pace-server died in minute ${m}" >&2; exit 1; }
  elapsed=$(( $(date +%s) - start ))
  (( elapsed < 60 )) && sleep $(( 60 - elapsed ))
done

echo
if [[ -z "${rss5}" ]]; then
  echo "soak: shorter than 5 minutes: no growth verdict (table: ${table})"
  exit 0
fi
verdict=$(awk -v r5="${rss5}" -v r="${rss}" -v f5="${fds5}" -v f="${fds}" 'BEGIN {
  gr = (r - r5) / r5; gf = (f - f5) / f5;
  printf "RSS %+.1f%%, fds %+.1f%% from minute 5 to the last", 100 * gr, 100 * gf;
  exit (gr > 0.10 || gf > 0.10) ? 1 : 0 }') && ok=1 || ok=0
echo "soak: ${verdict} (table: ${table})"
[[ ${ok} -eq 1 ]] || { echo "soak: FAILED: grew by more than 10%"; exit 1; }

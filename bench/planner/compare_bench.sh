#!/usr/bin/env bash
# Two pace_planner_bench binaries in one script: alternated ROUNDS times, 5 repetitions each, and the median
# CPU time per case over all rounds, side by side with their ratio. The machine is shared: compare the two
# within one invocation, never against another run.
#   bench/planner/compare_bench.sh BEFORE_BINARY AFTER_BINARY [ROUNDS]
# Build BEFORE from another commit in its own tree, e.g. git worktree add /tmp/old REV && cmake -S /tmp/old
# -B /tmp/old-build -G Ninja -DCMAKE_BUILD_TYPE=Release && cmake --build /tmp/old-build --target
# pace_planner_bench.
set -euo pipefail
before="$1"
after="$2"
rounds="${3:-3}"
filter='BM_LogMppiIteration/1024/100/1/|BM_LogMppiPreset|BM_CostPipeline/0/0|BM_ClampAndRollout'
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
for round in $(seq "$rounds"); do
  for which in before after; do
    binary="$before"
    [ "$which" = after ] && binary="$after"
    echo "== $which round $round load $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$log"
    "$binary" --benchmark_filter="$filter" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
      2>/dev/null | grep _median | tee -a "$log"
  done
done
python3 - "$log" <<'PY'
import re, statistics, sys
times = {}
which = None
units = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
for line in open(sys.argv[1]):
    if line.startswith("=="):
        which = line.split()[1]
        continue
    m = re.match(r"(\S+)_median\s+[\d.]+ \S+\s+([\d.]+) (ns|us|ms|s)\b", line)
    if m:
        times.setdefault(m.group(1), {}).setdefault(which, []).append(float(m.group(2)) * units[m.group(3)])
print("| case | before ms | after ms | after / before |")
print("|---|---|---|---|")
for name, t in times.items():
    if "before" in t and "after" in t:
        b, a = statistics.median(t["before"]), statistics.median(t["after"])
        print(f"| {name} | {b:.3f} | {a:.3f} | {a / b:.3f} |")
PY

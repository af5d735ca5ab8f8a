#!/usr/bin/env python3
"""Where a pace-eval-nav trace spends its control periods: per case and maximum speed, the share of periods
at the top speed, within 0.5 m/s below it, and backing up faster than 0.5 m/s, and the distance driven
backwards; and the medians of the commanded speed and of the planner's collision-free rollouts.

Usage: bench/nav/trace_summary.py TRACE.csv
TRACE.csv is `pace-eval-nav --trace` output (one row per control period: case, speed = the episode's top
speed, v = the robot's signed speed at the period's start). "at top" counts v >= speed - 0.01; "backing"
v < -0.5; "backwards m" sums -v * 0.1 s over the periods with v < 0 (the 0.1 s control period); "median
cmd v" is the median of cmd_v (the planner's command), "median free" that of free_rollouts (rollouts of the
period's plan that meet no wall). Standard library only.
"""
import collections
import csv
import statistics
import sys

PERIOD_S = 0.1


def summarise(rows):
    """{(case, speed): (periods, share at top, share within 0.5 below top, share backing, backwards m)}."""
    acc = collections.defaultdict(lambda: [0, 0, 0, 0, 0.0])
    for r in rows:
        top, v = float(r["speed"]), float(r["v"])
        a = acc[(r["case"], top)]
        a[0] += 1
        a[1] += v >= top - 0.01
        a[2] += top - 0.5 <= v < top - 0.01
        a[3] += v < -0.5
        a[4] += -v * PERIOD_S if v < 0.0 else 0.0
    return {k: (n, top / n, near / n, back / n, metres) for k, (n, top, near, back, metres) in acc.items()}


def medians(rows):
    """{(case, speed): (median cmd_v, median free_rollouts)}."""
    acc = collections.defaultdict(lambda: ([], []))
    for r in rows:
        cmd, free = acc[(r["case"], float(r["speed"]))]
        cmd.append(float(r["cmd_v"]))
        free.append(float(r["free_rollouts"]))
    return {k: (statistics.median(cmd), statistics.median(free)) for k, (cmd, free) in acc.items()}


def main(argv=None):
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        sys.exit(__doc__)
    with open(args[0], newline="") as f:
        rows = list(csv.DictReader(f))
    table, mid = summarise(rows), medians(rows)
    print("| case | max speed m/s | periods | at top | within 0.5 m/s below | backing > 0.5 m/s | backwards m | "
          "median cmd v | median free |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (case, top), (n, at_top, near, back, metres) in sorted(table.items()):
        cmd, free = mid[(case, top)]
        print(f"| ({case}) | {top:g} | {n} | {at_top:.3f} | {near:.3f} | {back:.3f} | {metres:.1f} | {cmd:.2f} | "
              f"{free:g} |")


if __name__ == "__main__":
    main()

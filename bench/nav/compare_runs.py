#!/usr/bin/env python3
"""Two pace-eval-nav runs of the same episodes, side by side: per case and speed, the successes of each and
the change in mean time to goal over the episodes both runs finish.

Usage: bench/nav/compare_runs.py [--cases X:Y] BEFORE/episodes.csv AFTER/episodes.csv

An episode is (case, speed, link diameter, episode index); only those in both files count. "time" is the
mean time_s of AFTER over the episodes that succeed in both, divided by BEFORE's mean over the same
episodes, minus 1 (negative: AFTER is faster); "driven" the same for driven_m, the distance driven, over the
episodes both finish that record it (older files have no driven_m: "-"). "only before" / "only after": episodes one run finishes and
the other does not; "McNemar p" the exact two-sided McNemar test on those two counts (the binomial sign
test, as pace-eval-nav's report: bench/nav/src/report.cpp, McNemarExactP). --cases X:Y pairs case X of BEFORE with case Y of AFTER instead of each case with
itself (for example a:e, forecasts against Level-1 alone from two run folders). Standard library only.
"""
import csv
import math
import sys


def mcnemar_exact_p(only_before, only_after):
    """Two-sided exact McNemar p: 2 P(X <= min), X ~ Binomial(only_before + only_after, 1/2), at most 1."""
    n = only_before + only_after
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(only_before, only_after) + 1))
    return min(1.0, 2.0 * tail / 2 ** n)


def driven_ratio(before, after):
    """Sum of AFTER's driven_m over the pairs that record it in both, over BEFORE's, minus 1, as "+x.x%"; "-"
    when no pair does."""
    pairs = [(float(b["driven_m"]), float(a["driven_m"])) for b, a in zip(before, after)
             if b.get("driven_m") and a.get("driven_m")]
    if not pairs or sum(b for b, _ in pairs) <= 0.0:
        return "-"
    return f"{100.0 * (sum(a for _, a in pairs) / sum(b for b, _ in pairs) - 1.0):+.1f}%"


def load(path, case=None, as_case=None):
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if case is None or r["case"] == case]
    return {(as_case or r["case"], r["speed"], r["link_diameter"], r["episode"]): r for r in rows}


def main():
    args = sys.argv[1:]
    pair = None
    if len(args) == 4 and args[0] == "--cases" and len(args[1].split(":")) == 2:
        pair = args[1].split(":")
        args = args[2:]
    if len(args) != 2:
        sys.exit(__doc__)
    if pair:
        label = f"{pair[0]}:{pair[1]}"
        before, after = load(args[0], pair[0], label), load(args[1], pair[1], label)
    else:
        before, after = load(args[0]), load(args[1])
    shared = [k for k in after if k in before]
    print("| case | speed m/s | episodes | successes before | successes after | collisions before | "
          "collisions after | both finish | time after / before - 1 | driven after / before - 1 | only before | "
          "only after | McNemar p |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case, speed in sorted({(k[0], k[1]) for k in shared}, key=lambda cs: (cs[0], float(cs[1]))):
        keys = [k for k in shared if k[0] == case and k[1] == speed]
        ok = lambda r: r["success"] == "1"
        both = [k for k in keys if ok(before[k]) and ok(after[k])]
        t_before = sum(float(before[k]["time_s"]) for k in both)
        t_after = sum(float(after[k]["time_s"]) for k in both)
        ratio = f"{100.0 * (t_after / t_before - 1.0):+.1f}%" if both else "-"
        driven = driven_ratio([before[k] for k in both], [after[k] for k in both])
        only_before = sum(ok(before[k]) and not ok(after[k]) for k in keys)
        only_after = sum(ok(after[k]) and not ok(before[k]) for k in keys)
        print(f"| ({case}) | {speed} | {len(keys)} | {sum(ok(before[k]) for k in keys)} | "
              f"{sum(ok(after[k]) for k in keys)} | {sum(before[k]['collided'] == '1' for k in keys)} | "
              f"{sum(after[k]['collided'] == '1' for k in keys)} | {len(both)} | {ratio} | {driven} | {only_before} | "
              f"{only_after} | {mcnemar_exact_p(only_before, only_after):.3f} |")


if __name__ == "__main__":
    main()

#!/usr/bin/env bash
# Large-map scan cost of an older commit against this tree, in one script (medians; see large_map_ab.cpp).
#   bench/sim/compare_large_map.sh [REV] [LEVEL2_POSES] [ROUNDS]
# REV defaults to 4089a90 (before scans cut large worlds to the range). Needs build/release/core (for
# libpace_core.a and the generated version header): cmake --build build/release --target pace_core.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
rev="${1:-4089a90}"
poses="${2:-1}"
rounds="${3:-2}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
git -C "$root" archive "$rev" sim | tar -x -C "$work"
flags=(-std=c++17 -O3 -DNDEBUG -isystem /usr/include/eigen3 -I"$root/build/release/core/include"
       -I"$root/core/include" -I"$root/tests/sim")
srcs() { for s in geometry world visibility lidar level2 raster ros_map local_world; do
  [ -f "$1/sim/src/$s.cpp" ] && echo "$1/sim/src/$s.cpp"; done; }
build() {  # $1 source root, $2 output
  # shellcheck disable=SC2046
  g++ "${flags[@]}" -I"$1/sim/include" -I"$1/sim/src" "$root/bench/sim/large_map_ab.cpp" $(srcs "$1") \
    "$root/build/release/core/libpace_core.a" -o "$2"
}
build "$work" "$work/old"
build "$root" "$work/new"
for _ in $(seq "$rounds"); do
  echo "$rev: $("$work/old" "$poses")"
  echo "tree:    $("$work/new" "$poses")"
done

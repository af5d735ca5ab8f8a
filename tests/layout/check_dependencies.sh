#!/usr/bin/env bash
# The dependency rules of the layout, checked on the built binaries (what the linker really pulled in):
# sim/ and planner/ link neither gRPC nor torch; the robot-side client tools never link torch.
# Usage: check_dependencies.sh BIN_DIR
set -euo pipefail
bin="$1"
fail=0
check() {  # $1 = binary, $2 = forbidden regex, $3 = rule
  local f="$bin/$1"
  if [ ! -x "$f" ]; then echo "missing binary $f"; fail=1; return; fi
  local hits
  hits=$(ldd "$f" | grep -E "$2" || true)
  if [ -n "$hits" ]; then
    echo "FAIL $1: $3"; echo "$hits"; fail=1
  else
    echo "ok   $1: $3"
  fi
}
check pace-datagen 'libgrpc|libtorch|libc10|libprotobuf' "sim links neither gRPC nor torch"
check motion_model_test 'libgrpc|libtorch|libc10|libprotobuf' "planner links neither gRPC nor torch"
check pace-parse 'libtorch|libc10' "client tools never link torch"
for extra in pace-robot pace-supervisor; do
  [ -x "$bin/$extra" ] && check "$extra" 'libtorch|libc10' "client tools never link torch"
done
exit $fail

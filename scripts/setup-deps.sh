#!/usr/bin/env bash
# Installs every system dependency of PaceForecaster from Debian 12 packages.
# Idempotent: packages already installed are skipped by apt. Works as root; uses sudo otherwise.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build git pkg-config
  # RPC and serialisation
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  # numerics, imaging, logging, command lines, tests, benchmarks
  libeigen3-dev libopencv-dev libspdlog-dev libfmt-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libsqlite3-dev libcpp-httplib-dev libssl-dev
  # the Fleet's shared store: the Redis client library, and the server its tests start
  libhiredis-dev redis-server
  # the TLS tests make throwaway certificates with the openssl command line
  openssl
  # learning: C++ inference and Python training (Debian's torch needs OpenBLAS to be fast)
  libtorch-dev python3-torch python3-numpy python3-grpcio python3-protobuf python3-tqdm
  libopenblas0-openmp
  # the deploy check (tests/layout/check_deploy.py) reads the compose and Kubernetes files
  python3-yaml
  # fuzzing (libFuzzer ships with clang); the format check (tests/layout/check_format.sh)
  clang clang-format
  # the supervisor console's browser test (tests/console): headless Chromium driven from Node.js
  chromium nodejs
)
# npm: Debian's package, unless the installed Node.js already brings its own (e.g. a NodeSource build, whose
# nodejs conflicts with Debian's npm).
command -v npm >/dev/null 2>&1 || PACKAGES+=(npm)

if [ "$(id -u)" -eq 0 ]; then SUDO=(); else SUDO=(sudo); fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-deps: all ${#PACKAGES[@]} packages already installed"
else
  echo "setup-deps: installing ${#missing[@]} packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${SUDO[@]}" apt-get update -qq
  "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# puppeteer-core for the console's browser test, exactly as tests/console/package-lock.json pins it (it
# downloads no browser: the test drives Debian's chromium). As the calling user, not root; again only when
# the lock file changed. After this, the tests need no network.
console_tests="$(cd "$(dirname "$0")/.." && pwd)/tests/console"
installed_lock="$console_tests/node_modules/.package-lock.json"
if [ ! -f "$installed_lock" ] || [ "$console_tests/package-lock.json" -nt "$installed_lock" ]; then
  echo "setup-deps: npm ci in tests/console (puppeteer-core)"
  (cd "$console_tests" && npm ci --no-audit --no-fund --loglevel=error)
fi
echo "setup-deps: done"

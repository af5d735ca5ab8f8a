#!/usr/bin/env bash
# Builds one decoder fuzz target with clang's libFuzzer + ASan + UBSan and fuzzes it for a bounded time.
#   tests/fuzz/run_fuzz.sh TARGET [OUT_DIR] [SECONDS] [-- LIBFUZZER_FLAGS...]
#   tests/fuzz/run_fuzz.sh list                    (prints the targets)
# Defaults: a temporary OUT_DIR, 20 s. Targets (tests/fuzz/README.md): forecast_request, language_request,
# fleet, ros_map, world, auth_file, server_config.
# The seed corpus is tests/fuzz/seeds/TARGET/ plus, for the protobuf targets, the messages the target
# itself writes from the tests' inputs (PACE_FUZZ_MAKE_SEEDS). New inputs go to OUT_DIR/TARGET/corpus,
# crashes to OUT_DIR/TARGET/found/. Exits non-zero on any crash, hang (-timeout per input), leak or
# sanitizer report. The sources are compiled here because libFuzzer needs clang's coverage instrumentation,
# which the project's (gcc) build does not have; objects are kept in OUT_DIR/obj and rebuilt when a source
# or a header it includes changed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "${here}/../.." && pwd)"
targets=(forecast_request language_request fleet ros_map world auth_file server_config)
if [[ $# -lt 1 || "$1" == "list" ]]; then
  printf '%s\n' "${targets[@]}"
  [[ $# -ge 1 ]] && exit 0
  echo "usage: $0 TARGET [OUT_DIR] [SECONDS] [-- LIBFUZZER_FLAGS...]" >&2
  exit 2
fi
target="$1"
shift
out="$(mktemp -d)"
seconds=20
if [[ $# -gt 0 && "$1" != "--" ]]; then out="$1"; shift; fi
if [[ $# -gt 0 && "$1" != "--" ]]; then seconds="$1"; shift; fi
[[ $# -gt 0 && "$1" == "--" ]] && shift
extra=("$@")
cxx="${CLANGXX:-clang++}"
mkdir -p "${out}"
out="$(cd "${out}" && pwd)"
obj="${out}/obj"
gen="${out}/gen"
mkdir -p "${obj}" "${gen}/pace/core"

flags=(-std=c++17 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -DSPDLOG_FMT_EXTERNAL
  -I"${gen}" -I"${root}/core/include" -I"${root}/proto/include" -I"${root}/models/include"
  -I"${root}/language/include" -I"${root}/language/src" -I"${root}/sim/include" -I"${root}/sim/src"
  -I"${root}/server/include" -I"${root}/server/src" -isystem /usr/include/eigen3)

# Compiles $1 (a path under the tree or the generated folder) unless its object is newer than it and every
# header it included last time. Prints the object's path.
compile() {
  local src="$1" o
  o="${obj}/$(echo "${src#"${root}"/}" | tr '/' '_').o"
  if [[ -f "${o}" && -f "${o}.d" ]]; then
    local stale=0 dep
    for dep in $(sed -e 's/^[^:]*://' -e 's/\\$//' "${o}.d"); do
      if [[ "${dep}" -nt "${o}" ]]; then
        stale=1
        break
      fi
    done
    if [[ ${stale} -eq 0 ]]; then
      echo "${o}"
      return
    fi
  fi
  echo "  compiling ${src#"${root}"/}" >&2
  "${cxx}" "${flags[@]}" "${@:2}" -MMD -MF "${o}.d" -c "${src}" -o "${o}"
  echo "${o}"
}

# pace/core/version.h as core/CMakeLists.txt writes it, with the project version of the top-level
# CMakeLists.txt.
version="$(sed -n 's/^project(PaceForecaster VERSION \([0-9.]*\).*/\1/p' "${root}/CMakeLists.txt")"
sed -e "s/@PROJECT_VERSION@/${version}/g" -e "s/@PACE_GIT_REVISION@/fuzz/g" \
  "${root}/core/include/pace/core/version.h.in" > "${gen}/pace/core/version.h.new"
cmp -s "${gen}/pace/core/version.h.new" "${gen}/pace/core/version.h" ||
  mv "${gen}/pace/core/version.h.new" "${gen}/pace/core/version.h"
rm -f "${gen}/pace/core/version.h.new"

# language/prompts/instructions_system.md as bytes, as language/CMakeLists.txt compiles it in (the LLM
# backend's sources are part of the server's and its config's).
prompt="${root}/language/prompts/instructions_system.md"
if [[ "${prompt}" -nt "${gen}/instructions_system_prompt.cpp" ]]; then
  {
    echo '#include <cstddef>'
    echo 'namespace pace::language {'
    echo 'extern const unsigned char kInstructionsSystemPrompt[] = {'
    od -An -v -tx1 "${prompt}" | sed -e 's/\([0-9a-f][0-9a-f]\)/0x\1,/g'
    echo '0x00};'
    echo "extern const size_t kInstructionsSystemPromptSize = $(wc -c < "${prompt}");"
    echo '}  // namespace pace::language'
  } > "${gen}/instructions_system_prompt.cpp"
fi

# The pace.v1 messages, generated as proto/CMakeLists.txt does (protoc, and grpc_cpp_plugin for the Fleet
# service, whose in-process server the fleet target drives). Regenerated when a .proto changed.
protos=(common forecaster language fleet)
# protoc takes the .proto paths relative to -I.
protos_rel() { local p; for p in "${protos[@]}"; do echo "pace/v1/${p}.proto"; done; }
generate_protos() {
  local p regen=0
  for p in "${protos[@]}"; do
    [[ "${root}/proto/pace/v1/${p}.proto" -nt "${gen}/pace/v1/${p}.pb.cc" ]] && regen=1
  done
  if [[ ${regen} -eq 1 ]]; then
    echo "  generating pace.v1 C++ code" >&2
    (cd "${root}/proto" && protoc -I. --cpp_out="${gen}" --grpc_out="${gen}" \
      --plugin=protoc-gen-grpc="$(command -v grpc_cpp_plugin)" $(protos_rel))
  fi
}

core_srcs=(core/src/status.cpp core/src/config.cpp core/src/file.cpp core/src/grid.cpp
  core/src/instruction.cpp core/src/pose.cpp)
language_srcs=(language/src/parser.cpp language/src/lexicon.cpp language/src/interpreter.cpp)
sim_srcs=(sim/src/geometry.cpp sim/src/world.cpp sim/src/visibility.cpp sim/src/local_world.cpp)
srcs=()
gens=()
libs=()
max_len=65536
grpc_libs() { pkg-config --libs grpc++ protobuf; }
case "${target}" in
  forecast_request)
    gens=(common forecaster)
    max_len=131072
    srcs=("${core_srcs[@]}" proto/src/convert.cpp models/src/input.cpp models/src/encoding.cpp)
    libs=($(grpc_libs))
    ;;
  language_request)
    gens=(common forecaster language)
    srcs=("${core_srcs[@]}" "${language_srcs[@]}" proto/src/convert.cpp)
    libs=($(grpc_libs))
    ;;
  fleet)
    gens=(common forecaster fleet)
    max_len=262144
    # The Fleet service's sources as server/CMakeLists.txt lists them (pace_fleet, pace_server), without
    # server.cpp (the process around it, which needs the libtorch runtime).
    mapfile -t fleet_srcs < <(awk '/^add_library\((pace_fleet|pace_server)$/ {on = 1; next}
      on && /^\)/ {on = 0} on && $1 ~ /^src\/.*\.cpp$/ && $1 != "src/server.cpp" {print "server/" $1}' \
      "${root}/server/CMakeLists.txt")
    srcs=("${core_srcs[@]}" "${language_srcs[@]}" language/src/llm_interpreter.cpp "${gen}/instructions_system_prompt.cpp"
      proto/src/convert.cpp
      models/src/input.cpp models/src/encoding.cpp "${fleet_srcs[@]}")
    libs=($(grpc_libs) -lsqlite3 -lhiredis -lcpp-httplib -lssl -lcrypto -lspdlog -lfmt)
    ;;
  ros_map | world)
    srcs=("${core_srcs[@]}" "${sim_srcs[@]}" sim/src/ros_map.cpp)
    ;;
  auth_file)
    srcs=("${core_srcs[@]}" server/src/auth.cpp)
    libs=($(grpc_libs) -lcrypto)
    ;;
  server_config)
    srcs=("${core_srcs[@]}" "${language_srcs[@]}" language/src/llm_interpreter.cpp
      "${gen}/instructions_system_prompt.cpp" server/src/config.cpp)
    libs=(-lhiredis -lcpp-httplib -lssl -lcrypto -lspdlog -lfmt -pthread)
    ;;
  *)
    echo "unknown target \"${target}\"; one of: ${targets[*]}" >&2
    exit 2
    ;;
esac

objects=()
if [[ ${#gens[@]} -gt 0 ]]; then
  generate_protos
  for p in "${gens[@]}"; do
    objects+=("$(compile "${gen}/pace/v1/${p}.pb.cc")")
    [[ "${p}" == fleet ]] && objects+=("$(compile "${gen}/pace/v1/${p}.grpc.pb.cc")")
  done
fi
for s in "${srcs[@]}"; do
  [[ "${s}" == /* ]] || s="${root}/${s}"
  objects+=("$(compile "${s}")")
done
if [[ "${target}" == server_config ]]; then
  # pace-server's own main(), renamed so that the fuzz target can call it with a config file; the
  # target defines PaceServer::Start (it validates the config and never starts a server).
  objects+=("$(compile "${root}/server/tools/pace_server_main.cpp" -Dmain=PaceServerMain)")
fi
objects+=("$(compile "${here}/fuzz_${target}.cpp")")

dir="${out}/${target}"
mkdir -p "${dir}/seeds" "${dir}/corpus" "${dir}/found"
"${cxx}" -fsanitize=fuzzer,address,undefined "${objects[@]}" "${libs[@]}" -o "${dir}/fuzz_${target}"

# Seeds: the committed ones, and those the target writes from the tests' inputs.
if [[ -d "${here}/seeds/${target}" ]]; then cp "${here}/seeds/${target}/"* "${dir}/seeds/"; fi
PACE_FUZZ_SOURCE_DIR="${root}" PACE_FUZZ_MAKE_SEEDS="${dir}/seeds" "${dir}/fuzz_${target}" -runs=0 > /dev/null 2>&1 || true

cd "${dir}"
# -close_fd_mask=1: the decoders' own logging (spdlog, CLI11's messages) stays out of the report;
# libFuzzer's and the sanitizers' reports go to stderr.
./"fuzz_${target}" -max_total_time="${seconds}" -timeout=10 -rss_limit_mb=2048 -max_len="${max_len}" \
  -print_final_stats=1 -close_fd_mask=1 -artifact_prefix="${dir}/found/" "${extra[@]}" \
  "${dir}/corpus" "${dir}/seeds"

#!/usr/bin/env bash
# pace-server with a model it cannot load: a missing directory, then a corrupt TorchScript file. Each must
# stop the process with exit status 3 and a message naming the problem, with health never SERVING.
#   model_fault_smoke.sh PACE_SERVER GOOD_MODEL_DIR WORK_DIR
set -euo pipefail
server="$1" good="$2" work="$3"
rm -rf "${work}"
mkdir -p "${work}/corrupt"
cp "${good}/model.json" "${work}/corrupt/"
for f in "${good}"/*.ts; do head -c 1000 "${f}" > "${work}/corrupt/$(basename "${f}")"; done  # cut short
[[ -f "${good}/weights.pt" ]] && cp "${good}/weights.pt" "${work}/corrupt/"

expect_exit_3() {  # MODEL_DIR WORDS_THE_MESSAGE_MUST_HAVE
  local rc=0
  timeout 120 "${server}" --model "$1" --listen 127.0.0.1:0 --metrics-listen "" --fleet-db :memory: \
    > "${work}/out.log" 2>&1 || rc=$?
  if [[ ${rc} -ne 3 ]]; then
    echo "FAILED: --model $1 exited ${rc}, expected 3 (124 = still running after 120 s)"
    cat "${work}/out.log"
    exit 1
  fi
  if ! grep -q "the model cannot be loaded: .*$2" "${work}/out.log"; then
    echo "FAILED: --model $1: no message naming \"$2\""
    cat "${work}/out.log"
    exit 1
  fi
  if grep -q "ready" "${work}/out.log"; then
    echo "FAILED: --model $1: the log says the model is ready"
    cat "${work}/out.log"
    exit 1
  fi
  echo "ok: --model $1 -> exit 3: $(grep -o 'the model cannot be loaded: .*' "${work}/out.log" | head -1)"
}
expect_exit_3 "${work}/missing" "missing/model.json"
expect_exit_3 "${work}/corrupt" "corrupt"

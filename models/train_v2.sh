#!/usr/bin/env bash
# Forecaster v2 training run: generates the data with pace-datagen and trains with the mirror augmentation
# and a chosen subgoal loss, writing learning curves (models/README.md, "Forecaster v2 tooling").
# Resumable end to end: pace-datagen reuses finished worlds and shards, train.py resumes from
# RUN/checkpoint.pt; run the same command again after an interruption.
#
#   models/train_v2.sh                              # defaults below
#   LOSS=spatial-ce RUN=runs/v2-spatial-ce models/train_v2.sh
#   CONFIG=paper BATCH=16 models/train_v2.sh        # the paper-size network, e.g. on a GPU
#
# Settings (environment variables):
#   DATA (data/pace-v2)  RUN (runs/v2-$LOSS)  WORLDS (2000)  SAMPLES_PER_WORLD (16)  DATA_SEED (2026)
#   LOSS (focal: mse | spatial-ce | focal)  MIRROR (0.5)  CONFIG (compact)  EPOCHS (6)  BATCH (8)  LR (3e-4)
#   EVAL_EVERY (500)  VAL_SAMPLES (256)  CHECKPOINT_EVERY (200)  MAX_STEPS (0 = no limit)  SEED (1)
#   THREADS (0 = all cores)  DEVICE (auto: CUDA when present)  PYTHON (/usr/bin/python3)
#   DATAGEN (build/release/bin/pace-datagen; built from the sim-only configuration when missing)
# A setting that changes training (LOSS, MIRROR, CONFIG) must stay the same across resumes of one RUN;
# train.py refuses a mismatch.
set -euo pipefail
cd "$(dirname "$0")/.."

LOSS="${LOSS:-focal}"
DATA="${DATA:-data/pace-v2}"
RUN="${RUN:-runs/v2-$LOSS}"
WORLDS="${WORLDS:-2000}"
SAMPLES_PER_WORLD="${SAMPLES_PER_WORLD:-16}"
DATA_SEED="${DATA_SEED:-2026}"
MIRROR="${MIRROR:-0.5}"
CONFIG="${CONFIG:-compact}"
EPOCHS="${EPOCHS:-6}"
BATCH="${BATCH:-8}"
LR="${LR:-3e-4}"
EVAL_EVERY="${EVAL_EVERY:-500}"
VAL_SAMPLES="${VAL_SAMPLES:-256}"
CHECKPOINT_EVERY="${CHECKPOINT_EVERY:-200}"
MAX_STEPS="${MAX_STEPS:-0}"
SEED="${SEED:-1}"
THREADS="${THREADS:-0}"
DEVICE="${DEVICE:-auto}"
PYTHON="${PYTHON:-/usr/bin/python3}"
DATAGEN="${DATAGEN:-build/release/bin/pace-datagen}"

if [[ ! -x "$DATAGEN" ]]; then
  # sim/ builds with the standard library and Eigen alone (no libtorch, no gRPC): enough for the data.
  echo "== building pace-datagen (sim-only configuration, build/sim)"
  cmake -S . -B build/sim -G Ninja -DCMAKE_BUILD_TYPE=Release -DPACE_WERROR=ON \
        -DPACE_BUILD_SERVICE=OFF -DPACE_BUILD_MODELS=OFF >/dev/null
  cmake --build build/sim --target pace-datagen
  DATAGEN=build/sim/bin/pace-datagen
fi

datagen_threads="$THREADS"
[[ "$datagen_threads" == 0 ]] && datagen_threads="$(nproc)"
echo "== data: $WORLDS worlds x $SAMPLES_PER_WORLD poses, seed $DATA_SEED -> $DATA"
"$DATAGEN" --worlds "$WORLDS" --seed "$DATA_SEED" --samples-per-world "$SAMPLES_PER_WORLD" \
    --threads "$datagen_threads" --out "$DATA"

echo "== train: config $CONFIG, subgoal loss $LOSS, mirror $MIRROR -> $RUN"
PYTHONPATH=models${PYTHONPATH:+:$PYTHONPATH} "$PYTHON" -m pace_models.train --data "$DATA" --out "$RUN" \
    --config "$CONFIG" --subgoal-loss "$LOSS" --mirror "$MIRROR" --epochs "$EPOCHS" --batch-size "$BATCH" \
    --lr "$LR" --eval-every "$EVAL_EVERY" --val-samples "$VAL_SAMPLES" --checkpoint-every "$CHECKPOINT_EVERY" \
    --max-steps "$MAX_STEPS" --seed "$SEED" --threads "$THREADS" --device "$DEVICE"

PYTHONPATH=models${PYTHONPATH:+:$PYTHONPATH} "$PYTHON" -m pace_models.plot_curves "$RUN" --out "$RUN/curves.png"

cat <<EOF
== done: $RUN/last.pt, $RUN/best.pt (lowest validation loss), $RUN/curves.csv, $RUN/curves.png
Export with the torch the C++ runtime links (Debian's 1.13), on the serving machine:
  PYTHONPATH=models /usr/bin/python3 -m pace_models.export --checkpoint $RUN/best.pt --data $DATA \\
      --out models/weights/$CONFIG-v2 --version 1
  build/release/bin/pace-eval-forecast --model models/weights/$CONFIG-v2 --data $DATA --out $RUN/eval
EOF

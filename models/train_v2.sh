#!/usr/bin/env bash
# Forecaster v2 training run: generates the data with pace-datagen, trains with the mirror augmentation, the
# forecast-region weighting of the map loss and a chosen subgoal loss, writing learning curves, then
# re-estimates the BatchNorm statistics for the export (models/README.md, "Forecaster v2 tooling").
# Resumable end to end: pace-datagen reuses finished worlds and shards, train.py resumes from
# RUN/checkpoint.pt; run the same command again after an interruption.
#
#   models/train_v2.sh                              # defaults below
#   LOSS=spatial-ce RUN=runs/v2-spatial-ce models/train_v2.sh
#   CONFIG=paper BATCH=16 models/train_v2.sh        # the paper-size network, e.g. on a GPU
#
# Settings (environment variables):
#   DATA (data/pace-v2)  RUN (runs/v2-$LOSS)  WORLDS (2000)  SAMPLES_PER_WORLD (16)  DATA_SEED (2026)
#   LOSS (mse | spatial-ce | focal)  MIRROR (0.5)  KNOWN_CELL_WEIGHT (0.1)  CLASS_WEIGHTS (1,2,5)
#   CONFIG (compact)  EPOCHS (6)  BATCH (8)  LR (3e-4)  INIT_FROM (none: weights.pt to continue from)
#   LR_DECAY_STEPS (20%: the learning rate falls linearly to 0 over the run's last fifth; a number of steps,
#   or 0 = constant)
#   RECAL_SAMPLES (1024: training records for the BatchNorm re-estimation)
#   EVAL_EVERY (500)  VAL_SAMPLES (256)  CHECKPOINT_EVERY (200)  MAX_STEPS (0 = no limit)  SEED (1)
#   THREADS (0 = all cores)  DEVICE (auto: CUDA when present)  PYTHON (/usr/bin/python3)
#   DATAGEN (build/release/bin/pace-datagen; built from the sim-only configuration when missing)
# A setting that changes training (LOSS, MIRROR, KNOWN_CELL_WEIGHT, CLASS_WEIGHTS, CONFIG) must stay the same across resumes of one RUN;
# train.py refuses a mismatch, and a change of EPOCHS, MAX_STEPS or LR_DECAY_STEPS once the decay has begun.
set -euo pipefail
cd "$(dirname "$0")/.."

LOSS="${LOSS:-mse}"
DATA="${DATA:-data/pace-v2}"
RUN="${RUN:-runs/v2-$LOSS}"
WORLDS="${WORLDS:-2000}"
SAMPLES_PER_WORLD="${SAMPLES_PER_WORLD:-16}"
DATA_SEED="${DATA_SEED:-2026}"
MIRROR="${MIRROR:-0.5}"
KNOWN_CELL_WEIGHT="${KNOWN_CELL_WEIGHT:-0.1}"
CLASS_WEIGHTS="${CLASS_WEIGHTS:-1,2,5}"
INIT_FROM="${INIT_FROM:-}"
RECAL_SAMPLES="${RECAL_SAMPLES:-1024}"
CONFIG="${CONFIG:-compact}"
EPOCHS="${EPOCHS:-6}"
BATCH="${BATCH:-8}"
LR="${LR:-3e-4}"
LR_DECAY_STEPS="${LR_DECAY_STEPS:-20%}"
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

# The last fifth decays by default: the decay paid more than the constant steps before it
# (bench/results/forecaster-lr-decay).
echo "== train: config $CONFIG, subgoal loss $LOSS, mirror $MIRROR, known-cell weight $KNOWN_CELL_WEIGHT, lr $LR decaying over the last $LR_DECAY_STEPS of the steps -> $RUN"
init=()
[[ -n "$INIT_FROM" ]] && init=(--init-from "$INIT_FROM")
PYTHONPATH=models${PYTHONPATH:+:$PYTHONPATH} "$PYTHON" -m pace_models.train --data "$DATA" --out "$RUN" \
    --config "$CONFIG" --subgoal-loss "$LOSS" --mirror "$MIRROR" --known-cell-weight "$KNOWN_CELL_WEIGHT" \
    --class-weights "$CLASS_WEIGHTS" --epochs "$EPOCHS" --batch-size "$BATCH" \
    --lr "$LR" --lr-decay-steps "$LR_DECAY_STEPS" --eval-every "$EVAL_EVERY" --val-samples "$VAL_SAMPLES" --checkpoint-every "$CHECKPOINT_EVERY" \
    --max-steps "$MAX_STEPS" --seed "$SEED" --threads "$THREADS" --device "$DEVICE" "${init[@]}"

PYTHONPATH=models${PYTHONPATH:+:$PYTHONPATH} "$PYTHON" -m pace_models.plot_curves "$RUN" --out "$RUN/curves.png"

# The running BatchNorm statistics are those of the last few dozen batches; one unusual stretch can halve
# the forecast's IoU at the checkpoint that happens to be last (bench/results/forecaster-map-weights).
echo "== BatchNorm statistics of $RUN/last.pt re-estimated on $RECAL_SAMPLES training records -> $RUN/recalibrated.pt"
PYTHONPATH=models${PYTHONPATH:+:$PYTHONPATH} "$PYTHON" -m pace_models.recalibrate_bn --checkpoint "$RUN/last.pt" \
    --data "$DATA" --out "$RUN/recalibrated.pt" --samples "$RECAL_SAMPLES" --batch-size $(( RECAL_SAMPLES < 16 ? RECAL_SAMPLES : 16 )) --val-samples "$VAL_SAMPLES" \
    --threads "$THREADS"

cat <<EOF
== done: $RUN/recalibrated.pt (last.pt with re-estimated BatchNorm statistics), $RUN/curves.csv, $RUN/curves.png
Export with the torch the C++ runtime links (Debian's 1.13), on the serving machine:
  PYTHONPATH=models /usr/bin/python3 -m pace_models.export --checkpoint $RUN/recalibrated.pt --data $DATA \\
      --out models/weights/$CONFIG-v2 --version 1
  build/release/bin/pace-eval-forecast --model models/weights/$CONFIG-v2 --data $DATA --out $RUN/eval
EOF

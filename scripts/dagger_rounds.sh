#!/bin/bash
# DAgger rounds: the current student drives (0.1 h per hand), the experts label; merged with all earlier
# data; the student fine-tuned on the aggregate. Resumable. Usage:
#   scripts/dagger_rounds.sh START_CHECKPOINT BASE_DATASET ROUNDS STEPS
# Environment: DAGGER_DIR (default outputs/milestone/dagger; one folder per student family, e.g. ET's),
# HANDS (default the 10 train hands of the first experts), THREADS (default 2; 1 lets another one-thread
# job use the second core), EXPERTS (the labelling experts' folder of <hand>/policy.pt; default the shipped).
set -u
cd "$(dirname "$0")/.."
export HF_HUB_OFFLINE=1 MUJOCO_GL=egl
LG=.venv/bin/lerobot-get
HANDS=${HANDS:-001 002 006 009 010 011 021 022 026 103}
R=${DAGGER_DIR:-outputs/milestone/dagger}
THREADS=${THREADS:-2}
export OMP_NUM_THREADS=$THREADS MKL_NUM_THREADS=$THREADS
mkdir -p $R
student=$1; data=$2; rounds=$3; steps=$4

collect() {  # round r's data: STUDENT drives every training hand; its summary scores the student on them
  local r=$1 d=$R/round$1_demos
  [ -f $R/round${r}_collect.json ] && return
  rm -rf $d $d.parts
  local start=$(date +%s)
  $LG demos collect --hands $HANDS --hours 0.1 --envs 18 --threads $THREADS --student $2 --seed $r --out $d \
    ${EXPERTS:+--experts $EXPERTS} --json \
    > $R/round${r}_collect.part 2> $R/round${r}_collect.log || exit 1
  mv $R/round${r}_collect.part $R/round${r}_collect.json
  echo "round $r collect $(( $(date +%s) - start )) s" >> $R/times.txt
}

for r in $(seq 1 $rounds); do
  collect $r $student
  m=$R/round${r}_all
  if [ ! -f $m/meta/embodiments.json ]; then
    rm -rf $m
    $LG demos merge $data $R/round${r}_demos --out $m > $R/round${r}_merge.log 2>&1 || exit 1
  fi
  out=$R/round${r}_get
  if [ ! -f $out/checkpoints/last/pretrained_model/model.safetensors ]; then
    rm -rf $out
    start=$(date +%s)
    .venv/bin/lerobot-train --policy.path=$student --policy.optimizer_lr=5e-4 --dataset.repo_id=local/$(basename $m) \
      --dataset.root=$m --policy.device=cpu --policy.push_to_hub=false --wandb.enable=false --steps=$steps \
      --batch_size=64 --save_freq=$steps --num_workers=0 --log_freq=500 --output_dir=$out > $out.log 2>&1 || exit 1
    echo "round $r train $(( $(date +%s) - start )) s" >> $R/times.txt
  fi
  student=$out/checkpoints/last/pretrained_model
  data=$m
done
# the last student drives once more: its training-hand score under the same protocol (and the next
# round's data, should the rounds go on)
collect $((rounds + 1)) $student
for hand in 001 009 139 004; do
  e=$R/eval_round${rounds}_$hand
  [ -f $e.json ] || $LG eval --hand $hand --policy get:$student --envs 32 --steps 400 --threads $THREADS --json > $e.json 2> $e.log
done
echo done

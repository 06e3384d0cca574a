#!/bin/bash
# The student on the training hands: offline BC on clean demos vs DART-noise demos (same 0.2 h per hand,
# same 7,500 steps at batch 64), then each evaluated on two train hands and two new_graph hands. ET on the
# DART demos too (the start of its own DAgger rounds: DAGGER_DIR=outputs/milestone/dagger_et
# scripts/dagger_rounds.sh outputs/milestone/et_dart0.2/checkpoints/last/pretrained_model ...).
# THREADS (default 2) for the training and the evaluations.
# Resumable: finished pieces are skipped. Results: outputs/milestone/ (docs/results/bc_milestone.json).
set -u
cd "$(dirname "$0")/.."
export HF_HUB_OFFLINE=1 MUJOCO_GL=egl
LG=.venv/bin/lerobot-get
HANDS="001 002 006 009 010 011 021 022 026 103"
R=outputs/milestone
THREADS=${THREADS:-2}
export OMP_NUM_THREADS=$THREADS MKL_NUM_THREADS=$THREADS
ET_FLAGS="--policy.spatial_bias=false --policy.parent_child_bias=false --policy.self_model=false"
mkdir -p $R
if [ ! -f outputs/demos_train_0.2h.json ]; then
  $LG demos collect --hands $HANDS --hours 0.2 --envs 36 --threads 1 --out outputs/demos_train_0.2h --json \
    > outputs/demos_train_0.2h.json 2> outputs/demos_train_0.2h.log
fi
if [ ! -f $R/demos_dart0.2.json ]; then
  /usr/bin/time -v $LG demos collect --hands $HANDS --hours 0.2 --envs 36 --threads 2 --action-noise 0.2 \
    --out outputs/demos_train_0.2h_dart0.2 --json > $R/demos_dart0.2.json 2> $R/demos_dart0.2.log
fi
for name in get_clean get_dart0.2 et_dart0.2; do
  ds=outputs/demos_train_0.2h; [ $name != get_clean ] && ds=outputs/demos_train_0.2h_dart0.2
  flags=""; [ $name = et_dart0.2 ] && flags=$ET_FLAGS
  out=$R/$name
  if [ ! -f $out/checkpoints/last/pretrained_model/model.safetensors ]; then
    rm -rf $out
    /usr/bin/time -v .venv/bin/lerobot-train --policy.type=get --policy.preset=small --policy.optimizer_lr=5e-4 $flags \
      --dataset.repo_id=local/$(basename $ds) --dataset.root=$ds --policy.device=cpu --policy.push_to_hub=false \
      --wandb.enable=false --steps=7500 --batch_size=64 --save_freq=2500 --num_workers=0 --log_freq=500 \
      --output_dir=$out > $out.log 2>&1
  fi
  for hand in 001 009 139 004; do
    e=$R/eval_${name#get_}_$hand  # GET's files keep their first names (eval_clean_001.json)
    [ -f $e.json ] || $LG eval --hand $hand --policy get:$out/checkpoints/last/pretrained_model \
      --envs 32 --steps 400 --threads $THREADS --json > $e.json 2> $e.log
  done
done
echo done

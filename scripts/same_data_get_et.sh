#!/bin/bash
# GET against ET trained from scratch on the same aggregate (DART + 5 DAgger rounds, 6.18 h), same
# recipe and steps; each evaluated on two train and two new_graph hands. Resumable.
set -u
cd "$(dirname "$0")/.."
export HF_HUB_OFFLINE=1 MUJOCO_GL=egl
LG=.venv/bin/lerobot-get
R=outputs/milestone/same_data
data=outputs/milestone/dagger/round5_all
mkdir -p $R
declare -A FLAGS=([GET]="" [ET]="--policy.spatial_bias=false --policy.parent_child_bias=false --policy.self_model=false")
for row in GET ET; do
  out=$R/$row
  if [ ! -f $out/checkpoints/last/pretrained_model/model.safetensors ]; then
    rm -rf $out
    start=$(date +%s)
    .venv/bin/lerobot-train --policy.type=get --policy.preset=small ${FLAGS[$row]} --policy.optimizer_lr=5e-4 \
      --dataset.repo_id=local/round5_all --dataset.root=$data --policy.device=cpu --policy.push_to_hub=false \
      --wandb.enable=false --steps=6000 --batch_size=64 --save_freq=6000 --num_workers=0 --log_freq=500 \
      --output_dir=$out > $out.log 2>&1 || exit 1
    echo "$row train $(( $(date +%s) - start )) s" >> $R/times.txt
  fi
  for hand in 001 009 139 004; do
    e=$R/eval_${row}_$hand
    [ -f $e.json ] || $LG eval --hand $hand --policy get:$out/checkpoints/last/pretrained_model --envs 32 --steps 400 \
      --json > $e.json 2> $e.log
  done
done
echo done

#!/usr/bin/env bash
# The main job: the LEAP hand family, the simulator, a shipped expert, a demo dataset, GET trained briefly on it,
# then the point of it all: the shipped GET and ET checkpoints on hands they never saw.
set -euo pipefail
cd "$(dirname "$0")"
source scripts/venv.sh
export HF_HUB_OFFLINE=1 MUJOCO_GL="${MUJOCO_GL:-egl}"
OUT="${1:-outputs/quickstart}"
mkdir -p "$OUT"
LG=.venv/bin/lerobot-get
# A LeRobot CLI with its full log in $OUT/<name>.log: shows the lines matching a pattern, or the log's tail and stops.
lerobot() {
    local name="$1" pattern="$2"; shift 2
    if ! ".venv/bin/$name" "$@" > "$OUT/$name.log" 2>&1; then tail -20 "$OUT/$name.log"; exit 1; fi
    tr '\r' '\n' < "$OUT/$name.log" | grep -E "$pattern" || true  # progress bars redraw with \r
}
echo "== the zero-shot test hands (new_graph split)"; $LG hand list --split new_graph
echo; echo "== hand 139 (middle finger removed, 3-joint thumb)"; $LG hand show 139
echo; echo "== joint frame positions (palm frame) of 139 with the index curled"; $LG hand fk 139 --q '{"1": 1.0, "2": 0.8, "3": 0.6}'
echo; $LG hand export 001 139 605 --format urdf --out "$OUT/urdf"
$LG hand export 001 139 605 --format mjcf --out "$OUT/mjcf"
for id in 001 139 605; do $LG hand render "$id" --out "$OUT/hand_$id.png"; done
echo; echo "== simulator: grasp cache of hand 139 (made once, then cached)"; $LG sim grasps 139
echo; echo "== the paper's metric (100 envs x 500 steps) for the baselines on 139; a GIF of the gait"
$LG eval --hand 139 --policy zero
$LG eval --hand 139 --policy gait --gif "$OUT/gait_139.gif"
echo; echo "== the shipped PPO expert for the full hand (checkpoints/experts/001), and a GIF of it"
$LG eval --hand 001 --policy expert:001 --gif "$OUT/expert_001.gif"
echo; echo "== demonstrations of the shipped experts as one LeRobot dataset (9 episodes of 20 s per hand)"
rm -rf "$OUT/demos" "$OUT/demos.parts"
$LG demos collect --hands 001 009 --hours 0.05 --envs 9 --out "$OUT/demos"
$LG demos info "$OUT/demos"
echo; echo "== GETPolicy: 100 steps of behaviour cloning on those demos (small preset), to show the training command"
rm -rf "$OUT/get_train"
lerobot lerobot-train "INFO.* step:|Checkpoint" --policy.type=get --policy.preset=small --dataset.repo_id=local/demos \
    --dataset.root="$OUT/demos" --policy.device=cpu --policy.push_to_hub=false --wandb.enable=false --steps=100 \
    --batch_size=16 --save_freq=100 --num_workers=0 --log_freq=100 --output_dir="$OUT/get_train"
GET=checkpoints/policies/get
echo; echo "== the shipped GET ($GET) on hand 139, which it never saw: lerobot-eval, then lerobot-rollout on its twin"
rm -rf "$OUT/get_eval"
lerobot lerobot-eval "avg_sum_reward|pc_success" --policy.path="$GET" --env.type=leap_cube --env.hand=139 \
    --env.reward=deg_per_s --env.episode_length=200 --eval.n_episodes=1 --eval.batch_size=1 --policy.device=cpu --output_dir="$OUT/get_eval"
lerobot lerobot-rollout "Robot connected|Duration limit|Rollout finished" --robot.type=leap_hand --robot.backend=sim \
    --robot.hand=139 --policy.path="$GET" --fps=20 --duration=5 --device=cpu --return_to_initial_position=false
echo; echo "== zero-shot on the paper split: the shipped GET (36 training hands) and ET and GET of 10 training hands, 2 hands of each category (32 envs x 20 s each), experts beside them"
$LG experiment zero-shot --policy "GET=$GET" --policy GET10=checkpoints/policies/get_offline \
    --policy ET10=checkpoints/policies/et --split-set paper --hands-per-category 2 --out "$OUT/zero_shot"
echo; echo "== GET on hand 605 (index joint removed, links lengthened: never seen), as a GIF"
$LG eval --hand 605 --policy "get:$GET" --envs 4 --steps 200 --gif "$OUT/get_605.gif"
echo; echo "done in $((SECONDS / 60)) min $((SECONDS % 60)) s: zero-shot table $OUT/zero_shot/zero_shot.md, chart" \
    "$OUT/zero_shot/zero_shot.png, GIF $OUT/get_605.gif; the rest of the files in $OUT"

#!/bin/bash
# Grow a DAgger student to more training hands: DART demos (σ 0.2, 0.2 h per hand) of the new hands'
# shipped experts join the student's aggregate, then DAgger rounds on every hand (scripts/dagger_rounds.sh).
# Resumable. Usage:
#   scripts/dagger_more_hands.sh STUDENT AGGREGATE ROUNDS STEPS "HANDS" "NEW HANDS"
# e.g. the 10-hand student of 10 rounds grown to the 19 train hands shipped now:
#   DAGGER_DIR=outputs/milestone/dagger19 scripts/dagger_more_hands.sh \
#     outputs/milestone/dagger/round10_get/checkpoints/last/pretrained_model outputs/milestone/dagger/round10_all 6 2500 \
#     "001 002 006 009 010 011 021 022 026 103" "003 007 012 013 014 023 051 095 119"
# Environment: DAGGER_DIR (required), THREADS (default 2), EXPERTS (folder of <hand>/policy.pt that label the
# new hands and every round; default the shipped experts).
set -u
cd "$(dirname "$0")/.."
export HF_HUB_OFFLINE=1 MUJOCO_GL=egl
LG=.venv/bin/lerobot-get
R=${DAGGER_DIR:?set DAGGER_DIR, the folder of this student family}
THREADS=${THREADS:-2}
export OMP_NUM_THREADS=$THREADS MKL_NUM_THREADS=$THREADS
student=$1; aggregate=$2; rounds=$3; steps=$4; hands=$5; new=$6
mkdir -p $R
if [ ! -f $R/new_demos.json ]; then
  rm -rf $R/new_demos $R/new_demos.parts
  $LG demos collect --hands $new --hours 0.2 --envs 36 --threads $THREADS --action-noise 0.2 --out $R/new_demos \
    ${EXPERTS:+--experts $EXPERTS} --json > $R/new_demos.part 2> $R/new_demos.log || exit 1
  mv $R/new_demos.part $R/new_demos.json
fi
if [ ! -f $R/base/meta/embodiments.json ]; then
  rm -rf $R/base
  $LG demos merge $aggregate $R/new_demos --out $R/base > $R/base_merge.log 2>&1 || exit 1
fi
DAGGER_DIR=$R HANDS="$hands $new" THREADS=$THREADS scripts/dagger_rounds.sh $student $R/base $rounds $steps

#!/usr/bin/env bash
# The MultiRobot3 models (lsd/models/multirobot3 = round 0, rounds 1-3 as multirobot3_round1..3) and the Chain8 model (lsd/models/chain8) at a
# 2-core budget, and their held-out figures. Run from the repository root in an environment with the project installed.
# MultiRobot3 follows the paper's iterative retraining (at a 2-core budget; see RESULTS section 8):
# round 0 learns from uniform-sampling FMT* solutions, rounds 1-3 plan their demonstrations with the previous
# round's learned:0.5 mixture on the same seeds (their costs compare problem by problem: benchmarks/demo_rounds.py).
# Round 0 is shipped as multirobot3, chosen on validation seeds (below); learned sampling does not beat uniform
# on the held-out problems with any round (RESULTS section 8, lsd experiment iterative-retraining).
# Training seeds 0..1499; validation uses 50000+, evaluation 100000+.
set -euo pipefail
WORKERS=${WORKERS:-2}
TRAIN=(--steps 3000 --lr 1e-3 --beta 1e-2 --threads 1 --no-progress)

# --- MultiRobot3, round 0: 1500 problems, one uniform FMT* run at N = 500, 50 states each (arc length)
lsd generate --env lsd/MultiRobot3-v0 --problems 1500 --shard-size 100 --out data/mr3_r0 --samples 500 --runs 1 \
    --workers "$WORKERS" --no-progress
lsd train --env lsd/MultiRobot3-v0 --data data/mr3_r0 --out data/models/mr3_r0 "${TRAIN[@]}"
# rounds 1, 2 and 3 (shipped): one FMT* run at N = 500 with the previous round's learned:0.5 mixture, on seeds
# 217..1499. (Round 1 was run when a problem on which the learned sampler decodes almost no valid states stopped
# the whole job — round 0's model on seed 216, 0.15%; such a problem is now recorded as unsolved (SamplerExhausted),
# and rounds 2-3 keep seeds 217..1499 so that every round compares seed by seed.)
prev=mr3_r0
for round in 1 2 3; do
    lsd generate --env lsd/MultiRobot3-v0 --problems 1283 --first-seed 217 --shard-size 100 --out "data/mr3_r$round" \
        --samples 500 --runs 1 --sampler learned:0.5 --model "data/models/$prev" --workers "$WORKERS" --no-progress
    lsd train --env lsd/MultiRobot3-v0 --data "data/mr3_r$round" --out "data/models/mr3_r$round" "${TRAIN[@]}"
    prev="mr3_r$round"
done

# --- Chain8: one round, 800 problems, one uniform FMT* run at N = 1000
lsd generate --env lsd/Chain8-v0 --problems 800 --shard-size 50 --out data/chain8 --samples 1000 --runs 1 \
    --workers "$WORKERS" --no-progress
# the voxel grid through a small 3-D CNN (--grid-cnn): an MLP on the raw 1331 voxels memorized the 640 training
# problems (held-out loss best 0.565 at step 400, rising after); the CNN's held-out loss is flat at 0.253-0.256
# from step 750 to 2000 (RESULTS section 8)
lsd train --env lsd/Chain8-v0 --data data/chain8 --out data/models/chain8 --steps 2000 --lr 1e-3 --beta 1e-2 \
    --grid-cnn --threads 1 --log-every 250 --no-progress

# choose the shipped round on validation seeds 50000+ (never the evaluation seeds): round 0 solved the most
# problems and had the lowest mean cost (RESULTS section 8)
for round in 0 1 2 3; do
    lsd evaluate --env lsd/MultiRobot3-v0 --model "data/models/mr3_r$round" --samplers learned:0.5 --samples 200,1000 \
        --problems 50 --first-seed 50000 --workers "$WORKERS" --quiet --out "data/mr3_val_r$round"
done
# ship (the models and their training records; checkpoints are not shipped): round 0 as multirobot3, rounds 1-3 for
# the iterative-retraining experiment, and the chain
for pair in multirobot3:mr3_r0:mr3_r0 multirobot3_round1:mr3_r1:mr3_r1 multirobot3_round2:mr3_r2:mr3_r2 \
            multirobot3_round3:mr3_r3:mr3_r3 chain8:chain8:chain8; do
    IFS=: read -r name model data <<< "$pair"
    rm -rf "lsd/models/$name" && mkdir -p "lsd/models/$name"
    cp "data/models/$model"/{model.safetensors,config.json,training.json} "lsd/models/$name/"
    cp "data/$data/manifest.json" "lsd/models/$name/data_manifest.json"
done

# the rounds' demonstration costs (RESULTS section 8)
python benchmarks/demo_rounds.py data/mr3_r0 data/mr3_r1 data/mr3_r2 data/mr3_r3
# the held-out figures: every round against uniform (to N = 5000) and hybrid, and the chain (docs/experiments/)
lsd experiment iterative-retraining --out docs/experiments/iterative-retraining --workers "$WORKERS"
lsd experiment chain --out docs/experiments/chain --workers "$WORKERS"

#!/usr/bin/env bash
# The MultiRobot3 model (lsd/models/multirobot3) and a Chain8 model (data/models/chain8) at a 2-core budget, and their
# held-out figures. Run from the repository root in an environment with the project installed.
# MultiRobot3 follows the paper's iterative retraining (at a 2-core budget; see RESULTS section 8):
# round 0 learns from uniform-sampling FMT* solutions, round 1 plans its demonstrations with round 0's
# learned:0.5 mixture on the same seeds (their costs compare problem by problem: benchmarks/demo_rounds.py).
# Training seeds 0..1499; validation would use 50000+, evaluation uses 100000+.
set -euo pipefail
WORKERS=${WORKERS:-2}
TRAIN=(--steps 3000 --lr 1e-3 --beta 1e-2 --threads 1 --no-progress)

# --- MultiRobot3, round 0: 1500 problems, one uniform FMT* run at N = 500, 50 states each (arc length)
lsd generate --env lsd/MultiRobot3-v0 --problems 1500 --shard-size 100 --out data/mr3_r0 --samples 500 --runs 1 \
    --workers "$WORKERS" --no-progress
lsd train --env lsd/MultiRobot3-v0 --data data/mr3_r0 --out data/models/mr3_r0 "${TRAIN[@]}"
# round 1 (shipped): one FMT* run at N = 500 with round 0's learned:0.5 mixture, on seeds 217..1499 (round 0's
# model decodes almost no valid states for seed 216 — 0.15% — and the learned sampler then stops the whole job
# rather than skip one problem). Rounds 2-3 are not run: round 1's model has five such seeds among 217..1499
# (786, 871, 1017, 1355, 1477); see RESULTS section 8.
lsd generate --env lsd/MultiRobot3-v0 --problems 1283 --first-seed 217 --shard-size 100 --out data/mr3_r1 \
    --samples 500 --runs 1 --sampler learned:0.5 --model data/models/mr3_r0 --workers "$WORKERS" --no-progress
lsd train --env lsd/MultiRobot3-v0 --data data/mr3_r1 --out data/models/mr3_r1 "${TRAIN[@]}"

# --- Chain8: one round, 800 problems, one uniform FMT* run at N = 1000
lsd generate --env lsd/Chain8-v0 --problems 800 --shard-size 50 --out data/chain8 --samples 1000 --runs 1 \
    --workers "$WORKERS" --no-progress
# 600 steps: the held-out loss is lowest near step 500 and rises after (800 problems, 1347-D conditioning)
lsd train --env lsd/Chain8-v0 --data data/chain8 --out data/models/chain8 --steps 600 --lr 1e-3 --beta 1e-2 \
    --threads 1 --no-progress

# ship (the model and its training record; checkpoints are not shipped)
for pair in multirobot3:mr3_r1:mr3_r1; do  # chain8 is not shipped (RESULTS section 8)
    IFS=: read -r name model data <<< "$pair"
    rm -rf "lsd/models/$name" && mkdir -p "lsd/models/$name"
    cp "data/models/$model"/{model.safetensors,config.json,training.json} "lsd/models/$name/"
    cp "data/$data/manifest.json" "lsd/models/$name/data_manifest.json"
done

# the rounds' demonstration costs, and 100 held-out problems against uniform and hybrid sampling
python benchmarks/demo_rounds.py data/mr3_r0 data/mr3_r1
lsd evaluate --env lsd/MultiRobot3-v0 --model lsd/models/multirobot3 --samplers uniform,hybrid,learned:0.5,learned:0.9 \
    --first-seed 100000 --problems 100 --samples 100,200,500,1000 --workers "$WORKERS" --quiet \
    --out benchmarks/results/learned/multirobot3
lsd evaluate --env lsd/Chain8-v0 --model data/models/chain8 --samplers uniform,hybrid,learned:0.5,learned:0.9 \
    --first-seed 100000 --problems 100 --samples 50,100,200,500,1000 --workers "$WORKERS" --quiet \
    --out benchmarks/results/learned/chain8

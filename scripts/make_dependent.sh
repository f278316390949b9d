#!/usr/bin/env bash
# The two NarrowPassage models of the dependent-sets experiment (Fig. 11), from the same demonstrations:
# single states (lsd/models/narrow_passage_single) and three-state dependent sets (lsd/models/narrow_passage_dependent).
# Run from the repository root in an environment with the project installed. Training seeds 0..1999; the
# experiment evaluates seeds 100000+. Budgets and wall times: benchmarks/RESULTS.md section 12.
set -euo pipefail
WORKERS=${WORKERS:-2}

# demonstrations: 2000 problems, best of 2 FMT* runs at N = 500 with the shipped NarrowPassage model's
# learned:0.5 mixture (one more round of its iterative retraining), 50 states each, evenly in time
lsd generate --env lsd/NarrowPassage-v0 --problems 2000 --shard-size 100 --out data/np_dep --samples 500 --runs 2 \
    --sampler learned:0.5 --model lsd/models/narrow_passage --workers "$WORKERS" --no-progress
TRAIN=(--steps 6000 --lr 1e-3 --beta 4e-3 --recon-weights auto --threads 1 --no-progress)   # the two trainings ran side by side
lsd train --env lsd/NarrowPassage-v0 --data data/np_dep --out data/models/np_single "${TRAIN[@]}"
lsd train --env lsd/NarrowPassage-v0 --data data/np_dep --out data/models/np_dependent --dependent 3 "${TRAIN[@]}"

for pair in narrow_passage_single:np_single narrow_passage_dependent:np_dependent; do
    IFS=: read -r name model <<< "$pair"
    rm -rf "lsd/models/$name" && mkdir -p "lsd/models/$name"
    cp "data/models/$model"/{model.safetensors,config.json,training.json} "lsd/models/$name/"
    cp data/np_dep/manifest.json "lsd/models/$name/data_manifest.json"
done
lsd experiment dependent-sets --out docs/experiments/dependent-sets --workers "$WORKERS"

# --- v1 (issue #23): the pair for lsd experiment dependent-sets --env-version v1, on the non-trivial
# NarrowPassage-v1 problems and with the sets spread along the plan: 16 sets of 3 states per plan, set j at
# phases (i + (j + 1/2) / 16) / 3 (lsd.demonstrations.spread_phases), so any 3 consecutive states, the rows of
# --dependent 3, hold one state of each third of the plan. Scaled to a machine shared by eight engineers:
# 200 problems (seeds 0-199; 44 trivial draws rejected and redrawn, all 200 solved, 9600 states), 1070 s
# wall at nice 10 with 1 worker (~190 CPU-s); each model 500 Adam steps at one thread: single states 193 s wall
# (23 CPU-s, held-out loss 0.195), three-state sets 230 s wall (29 CPU-s, 0.278). 500 steps, not v0's 6000: on
# these 160 training problems the single model's held-out loss was lowest at step 500 (0.195) and rose to 0.230
# by step 2000 (training loss 0.029): it overfits. Held-out problems of the experiment: seeds 100000+.
lsd generate --env lsd/NarrowPassage-v1 --problems 200 --shard-size 25 --out data/np_v1_dep --samples 500 --runs 2 \
    --sampler learned:0.5 --model lsd/models/narrow_passage --states-per-problem 48 --dependent 3 --phases spread \
    --workers 1 --no-progress
TRAIN_V1=(--steps 500 --lr 1e-3 --beta 4e-3 --recon-weights auto --threads 1 --no-progress)
lsd train --env lsd/NarrowPassage-v1 --data data/np_v1_dep --out data/models/np_v1_single "${TRAIN_V1[@]}"
lsd train --env lsd/NarrowPassage-v1 --data data/np_v1_dep --out data/models/np_v1_dependent --dependent 3 "${TRAIN_V1[@]}"
for pair in narrow_passage_single_v1:np_v1_single narrow_passage_dependent_v1:np_v1_dependent; do
    IFS=: read -r name model <<< "$pair"
    rm -rf "lsd/models/$name" && mkdir -p "lsd/models/$name"
    cp "data/models/$model"/{model.safetensors,config.json,training.json} "lsd/models/$name/"
    cp data/np_v1_dep/manifest.json "lsd/models/$name/data_manifest.json"
done
lsd experiment dependent-sets --env-version v1 --out docs/experiments/dependent-sets/v1 --workers 1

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

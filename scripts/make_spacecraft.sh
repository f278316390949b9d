#!/usr/bin/env bash
# The Spacecraft model (lsd/models/spacecraft) at a 2-core budget, and its held-out figures.
# Run from the repository root in an environment with the project installed (`pip install -e ".[learn]"`).
# Training seeds 0..1199; evaluation uses 100000+ (never seen in training or model selection).
# Wall times on the 2-core development machine (shared with other jobs): benchmarks/RESULTS.md section 10.
set -euo pipefail
WORKERS=${WORKERS:-2}

# Demonstrations: 1200 problems, the best of 2 uniform FMT* runs at N = 1000, 50 states each, evenly in time.
lsd generate --env lsd/Spacecraft-v0 --problems 1200 --shard-size 100 --out data/sc_r0 --samples 1000 --runs 2 \
    --workers "$WORKERS" --no-progress
lsd train --env lsd/Spacecraft-v0 --data data/sc_r0 --out data/models/spacecraft \
    --steps 4000 --lr 1e-3 --beta 1e-2 --recon-weights auto --threads 1 --no-progress

# ship (the model and its training record; checkpoints are not shipped)
rm -rf lsd/models/spacecraft && mkdir -p lsd/models/spacecraft
cp data/models/spacecraft/{model.safetensors,config.json,training.json} lsd/models/spacecraft/
cp data/sc_r0/manifest.json lsd/models/spacecraft/data_manifest.json

# One round of iterative retraining was run and is NOT shipped: its demonstrations are cheaper (1.001 against 1.200
# of the cheaper of both rounds), but its model samples worse on validation seeds 50000+ (paired cost +4-7%), and on
# the held-out problems too (benchmarks/RESULTS.md section 11). To rerun it:
#   lsd generate --env lsd/Spacecraft-v0 --problems 1200 --shard-size 100 --out data/sc_r1 --samples 1000 --runs 2 \
#       --sampler learned:0.5 --model lsd/models/spacecraft --workers "$WORKERS" --no-progress
#   lsd train --env lsd/Spacecraft-v0 --data data/sc_r1 --out data/models/spacecraft_r1 \
#       --steps 4000 --lr 1e-3 --beta 1e-2 --recon-weights auto --threads 1 --no-progress
#   lsd train --env lsd/Spacecraft-v0 --data data/sc_r0 data/sc_r1 --out data/models/spacecraft_union \
#       --steps 4000 --lr 1e-3 --beta 1e-2 --recon-weights auto --threads 1 --no-progress    # both rounds: also worse
#   for m in data/models/spacecraft data/models/spacecraft_r1 data/models/spacecraft_union; do
#       lsd evaluate --env lsd/Spacecraft-v0 --model "$m" --samplers learned:0.5,learned:0.9 --samples 200,1000 \
#       --problems 40 --first-seed 50000 --out "$m-val"; done

# the paper's Figs. 4-5 and 10 on held-out problems (docs/experiments/, claims tables)
lsd experiment spacecraft --out docs/experiments/spacecraft --workers "$WORKERS"
lsd experiment lambda-sweep --out docs/experiments/lambda-sweep --workers "$WORKERS"

#!/usr/bin/env bash
# The Geometric3D-v1 model (issue #24): lsd/models/geometric3d_v1, the plain recipe on 5200 non-trivial
# problems, conditioned on the cubes as a set (lsd train --condition boxes).
# Run from the repository root in an environment with the project installed (`pip install -e ".[learn]"`).
# Training seeds 0..5199; chosen on validation seeds 50000+ only (the held-out seeds 100000+ untouched).
# Wall times below: one worker at nice 10 on the shared 2-core development machine (~8 engineers' jobs beside it),
# so CPU time is the steadier figure. Results: benchmarks/RESULTS.md section 29.
set -euo pipefail
WORKERS=${WORKERS:-1}

# demonstrations: 5200 problems, one uniform FMT* run at N = 2000 each, 50 states evenly in arc length; all 5200
# solved, none trivial (577 trivial draws rejected and redrawn by the -v1 env), 260,000 rows.
# 757 s wall, 180 s CPU (~0.035 CPU-s a problem).
lsd generate --env lsd/Geometric3D-v1 --problems 5200 --samples 2000 --runs 1 --out data/geo3d_v1 \
    --workers "$WORKERS" --no-progress
# the plain recipe of geometric2d_v1 (128-128, latent 3, beta 1e-3, Adam 1e-3, 20000 steps, whole problems held out:
# the highest fifth of the seeds, 1040 problems, 52,000 rows) on the occupancy grid: 2252 s wall at one thread
# (~7.4 GB resident: the 1331-cell grid of each row); held-out / training reconstruction 0.0118 / 0.0035 (3.4x).
lsd train --env lsd/Geometric3D-v1 --data data/geo3d_v1 --out data/models/geometric3d_v1_grid --hidden 128,128 \
    --steps 20000 --lr 1e-3 --beta 1e-3 --threads 1 --no-progress
# shipped: the same recipe conditioned on the cubes as a set (--condition boxes) for 8000 steps: 415 s wall at
# one thread; held-out / training reconstruction 0.00176 / 0.00179 (0.98x); better on validation planning
# (benchmarks/RESULTS.md section 33)
lsd train --env lsd/Geometric3D-v1 --data data/geo3d_v1 --out data/models/geometric3d_v1 --hidden 128,128 \
    --steps 8000 --lr 1e-3 --beta 1e-3 --threads 1 --condition boxes --no-progress
lsd evaluate --env lsd/Geometric3D-v1 --model data/models/geometric3d_v1_grid --samplers learned:0.5 \
    --samples 200,1000,4000 --problems 50 --first-seed 50000 --out data/val/geometric3d_v1_grid --quiet
rm -rf lsd/models/geometric3d_v1 && mkdir -p lsd/models/geometric3d_v1
cp data/models/geometric3d_v1/{model.safetensors,config.json,training.json} lsd/models/geometric3d_v1/
cp data/geo3d_v1/manifest.json lsd/models/geometric3d_v1/data_manifest.json

# validation (seeds 50000-50049; normalized by the best cost any of these runs found): 56 s wall
lsd evaluate --env lsd/Geometric3D-v1 --model lsd/models/geometric3d_v1 --samplers uniform,learned:0.5 \
    --samples 200,1000,4000 --problems 50 --first-seed 50000 --out data/val/geometric3d_v1 --quiet

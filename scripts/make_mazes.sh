#!/usr/bin/env bash
# The four maze models of the maze-generalization experiment (Fig. 13) and the experiment itself:
# lsd/models/maze_low, maze_medium, maze_high (one complexity each) and maze_mixed (lsd/MazeMixed-v0: each problem's
# complexity drawn with equal probability, the paper's "All"). The same data budget for each: 600 problems.
# Run from the repository root in an environment with the project installed (`pip install -e ".[learn]"`).
# Training seeds 0..599 of each env; the experiment evaluates seeds 100000+ (never seen in training or in choosing
# the steps). Wall times on the 2-core development machine (shared with other jobs): benchmarks/RESULTS.md section 13.
set -euo pipefail
WORKERS=${WORKERS:-2}

for c in low medium high mixed; do
    env="lsd/Maze${c^}-v0"
    # demonstrations: 600 problems, the best of 2 uniform FMT* runs at N = 1000, 50 states each, evenly in time
    lsd generate --env "$env" --problems 600 --shard-size 100 --out "data/maze_$c" --samples 1000 --runs 2 \
        --workers "$WORKERS" --no-progress
    # 2000 Adam steps: chosen on the held-out loss of the training data's last fifth (--val-fraction 0.2), lowest
    # near 1750-2000 steps in a 4000-step run on maze_low and rising after (overfitting; RESULTS section 13)
    lsd train --env "$env" --data "data/maze_$c" --out "data/models/maze_$c" --steps 2000 --lr 1e-3 --beta 4e-3 \
        --recon-weights auto --threads 1 --log-every 250 --checkpoint-every 1000 --no-progress
    # ship (the model and its training record; checkpoints are not shipped)
    rm -rf "lsd/models/maze_$c" && mkdir -p "lsd/models/maze_$c"
    cp "data/models/maze_$c"/{model.safetensors,config.json,training.json} "lsd/models/maze_$c/"
    cp "data/maze_$c/manifest.json" "lsd/models/maze_$c/data_manifest.json"
done

# Fig. 13 on held-out problems: 3 test complexities x (4 models + uniform), N = 500 and 4000, 100 problems each
lsd experiment maze-generalization --out docs/experiments/maze-generalization --workers "$WORKERS"
lsd experiment index --out docs/experiments

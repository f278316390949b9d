#!/usr/bin/env bash
# Regenerate the shipped lane-change model (lsd/models/lane_change) from scratch: scripted-driver demonstrations
# (lsd.drivers, no human data) -> a CVAE on dependent sets of 3 consecutive states.
# Run from the repository root in an environment with the project installed (`pip install -e ".[learn]"`).
# Wall times measured on the shared 2-core development machine (load 11-15, one process each, nice 10):
#   generate: 5000 problems in 1632 s wall, 352 s CPU (3923 accepted, 1077 rejected: a car past the road's end;
#             78,460 rows; its first 1200 problems' shards are byte-identical to a PROBLEMS=1200 run's);
#   train:    12000 steps in 1133 s wall, 330 s CPU (held-out loss 0.0225; beside a 6000-step run: 953 s wall,
#             188 s CPU, held-out 0.0235, which planned the 20 validation problems 50000-50019 worse: 18 vs 19 of
#             20 within 5% of the best cost at N = 1000).
set -euo pipefail
WORKERS=${WORKERS:-1}
PROBLEMS=${PROBLEMS:-5000}   # the issue's 5000 training problems (seeds 0..4999)
STEPS=${STEPS:-12000}

# Training problems: seeds 0..PROBLEMS-1, 20 states evenly in time along each accepted episode.
lsd generate --env lsd/LaneChange-v0 --source drivers --problems "$PROBLEMS" --states-per-problem 20 \
    --out data/lane_change --workers "$WORKERS"
# Dependent sets of 3 consecutive states (~0.5 s apart), latent dimension 6.
lsd train --env lsd/LaneChange-v0 --data data/lane_change --out lsd/models/lane_change --dependent 3 \
    --latent-dim 6 --steps "$STEPS" --lr 1e-3 --beta 1e-3 --recon-weights auto --threads 1
# `lsd train` does not write data_manifest.json: the dataset's manifest without each shard's per-episode driver
# records (thousands of lines; the dataset's own manifest keeps them).
python - <<'PY'
import json

m = json.load(open("data/lane_change/manifest.json"))
for shard in m["shards"]:
    shard.pop("drivers", None)
m["note"] = ("the dataset's manifest without each shard's per-episode driver records (the dataset's own manifest "
             "holds them)")
with open("lsd/models/lane_change/data_manifest.json", "w") as f:
    f.write(json.dumps(m, indent=1) + "\n")
PY

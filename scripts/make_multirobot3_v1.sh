#!/usr/bin/env bash
# The MultiRobot3-v1 models of the iterative-retraining experiment on v1 (lsd/models/multirobot3_round0_v1,
# lsd/models/multirobot3_round1_v1, and lsd/models/multirobot3_v1 = the round chosen on validation seeds: round 1),
# the v1 reference and the v1 experiment (issues #23, #24).
# Run from the repository root in an environment with the project installed.
# Bootstrapped rounds: round 0 learns from uniform-sampling FMT* plans of non-trivial MultiRobot3-v1 problems
# (antipodal swaps: every problem needs coordination); round 1 plans the first training seeds again with round 0's
# learned:0.5 mixture and trains on the UNION of both rounds' data (lsd train --data A B).
# Training seeds 0..1999; validation 50000+ (the choice of the shipped model); evaluation 100000+.
# Scaled to a machine shared by eight engineers (2 cores, load 11-15 while this ran): 2000 round-0 problems (the
# issue asks for 5000), 500 round-1 problems, two rounds (v0: four), 50 held-out problems (v0: 100). Wall times
# below were measured at nice 10 with one worker at that load; CPU time was about a fifth of them
# (benchmarks/RESULTS.md section 26).
set -euo pipefail
WORKERS=${WORKERS:-1}
export OMP_NUM_THREADS=1
# the v1 recipe: a smaller net than v0's 512-512 and early stopping on the held-out loss (every 250 steps,
# patience 4, the best evaluation's weights kept)
TRAIN=(--steps 3000 --lr 1e-3 --beta 1e-2 --hidden 256,256 --log-every 250 --early-stopping 4 --threads 1 --no-progress)

# --- round 0: 2000 problems (seeds 0..1999, 0 trivial draws), one uniform FMT* run at N = 500, 50 states each.
# (Made as the first 8 of 20 shards of a 5000-problem run stopped for time, under a 2000-problem manifest and
# resumed with this command: the shards are byte-identical; ~300 CPU-s, ~25 min wall at load 12.)
lsd generate --env lsd/MultiRobot3-v1 --problems 2000 --shard-size 250 --out data/mr3v1_r0 --samples 500 --runs 1 \
    --workers "$WORKERS" --no-progress
# 89 s wall; stopped at step 1250, kept step 250 (held-out recon 0.0753, training 0.0702)
lsd train --env lsd/MultiRobot3-v1 --data data/mr3v1_r0 --out data/models/mr3v1_r0 "${TRAIN[@]}"

# --- round 1: seeds 0..499 planned again with round 0's learned:0.5 mixture (520 s wall); trained on rounds 0 and 1
# together (172 s wall; stopped at step 1500, kept step 500: held-out recon 0.0760, training 0.0573)
lsd generate --env lsd/MultiRobot3-v1 --problems 500 --shard-size 250 --out data/mr3v1_r1 --samples 500 --runs 1 \
    --sampler learned:0.5 --model data/models/mr3v1_r0 --workers "$WORKERS" --no-progress
lsd train --env lsd/MultiRobot3-v1 --data data/mr3v1_r0 data/mr3v1_r1 --out data/models/mr3v1_r1 "${TRAIN[@]}"

# --- choose what ships as multirobot3_v1 on validation seeds 50000-50049 (never the evaluation seeds): round 1
# (at N = 200 within 5% of the best of the three on 50/50 against round 0's 45/50; tied at N = 1000); 280 s and
# 160 s wall
for round in 0 1; do
    lsd evaluate --env lsd/MultiRobot3-v1 --model "data/models/mr3v1_r$round" --samplers uniform,learned:0.5 \
        --samples 200,1000 --problems 50 --first-seed 50000 --workers "$WORKERS" --quiet --out "data/mr3v1_val_r$round"
done

# --- ship (models and training records; checkpoints are not shipped). Round 1's data_manifest.json is the union's:
# both rounds' manifests in order and the identity lsd train records (sha256 of their hashes, one a line).
for pair in multirobot3_round0_v1:mr3v1_r0 multirobot3_round1_v1:mr3v1_r1 multirobot3_v1:mr3v1_r1; do
    IFS=: read -r name model <<< "$pair"
    rm -rf "lsd/models/$name" && mkdir -p "lsd/models/$name"
    cp "data/models/$model"/{model.safetensors,config.json,training.json} "lsd/models/$name/"
done
cp data/mr3v1_r0/manifest.json lsd/models/multirobot3_round0_v1/data_manifest.json
python - lsd/models/multirobot3_round1_v1/data_manifest.json data/mr3v1_r0 data/mr3v1_r1 <<'EOF'
import hashlib, json, sys
from pathlib import Path
out, folders = Path(sys.argv[1]), [Path(p) for p in sys.argv[2:]]
manifests = [json.loads((f / "manifest.json").read_text()) for f in folders]
hashes = [m["dataset_sha256"] for m in manifests]
union = {"format": "lsd-demonstrations-union", "datasets": manifests,
         "data_manifest_hash": hashlib.sha256("\n".join(hashes).encode()).hexdigest(),
         "problems": sum(m["seeds"]["count"] for m in manifests),
         "rows": sum(m["counts"]["rows"] for m in manifests)}
out.write_text(json.dumps(union, indent=1) + "\n")
EOF
cp lsd/models/multirobot3_round1_v1/data_manifest.json lsd/models/multirobot3_v1/data_manifest.json

# --- the rounds' demonstration costs, problem by problem on seeds 0..499 (RESULTS section 26)
python benchmarks/demo_rounds.py data/mr3v1_r0 data/mr3v1_r1

# --- the independent reference of the 50 held-out problems: best of uniform and multirobot3_v1's learned:0.5, FMT*
# at N_ref = 10000, R = 1 (2x the largest budget judged, uniform at 5000; 5x the 2000 grid); 323 s wall at load 2.
# learned:0.5 is the cheaper on all 50. (A first reference, uniform only at N_ref = 10000, run before any v1 model
# existed, 1362 s wall at load 12, was replaced: learned:0.5 at N = 100 was already within 5% of it on half the
# problems, so it could not tell the rounds apart.)
lsd reference --env lsd/MultiRobot3-v1 --problems 50 --first-seed 100000 \
    --out docs/experiments/references/MultiRobot3-v1.json --samples 10000 --runs 1 --planner fmt \
    --samplers uniform,learned:0.5 --model lsd/models/multirobot3_v1 --overwrite

# --- the experiment on v1: its runs (wall at load 12: uniform 1049 s, uniform-5000 660 s, round0 613 s, round1
# 713 s), figures and claims against the reference
lsd experiment iterative-retraining --env-version v1 --out docs/experiments/iterative-retraining/v1 \
    --references docs/experiments/references --workers "$WORKERS"
# claims.md as committed: re-measured from results.csv (adds the reference file's line and command)
lsd experiment iterative-retraining --env-version v1 --out docs/experiments/iterative-retraining/v1 --claims-only \
    --references docs/experiments/references

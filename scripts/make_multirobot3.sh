#!/usr/bin/env bash
# The MultiRobot3 model (lsd/models/multirobot3) and a Chain8 model (data/models/chain8) at a 2-core budget, and their
# held-out figures. Run from the repository root in an environment with the project installed.
# MultiRobot3 follows the paper's iterative retraining (at a 2-core budget; see RESULTS section 8):
# round 0 learns from uniform-sampling FMT* solutions, rounds 1-3 plan their demonstrations with the previous
# round's learned:0.5 mixture on the same seeds (their costs compare problem by problem: benchmarks/demo_rounds.py).
# Round 3 is shipped: on the 100 held-out problems it is level with or ahead of round 1 (round 2 is behind),
# by small margins, and learned sampling still does not beat uniform there (RESULTS section 8).
# Training seeds 0..1499; validation would use 50000+, evaluation uses 100000+.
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
# 600 steps: the held-out loss is lowest near step 500 and rises after (800 problems, 1347-D conditioning)
lsd train --env lsd/Chain8-v0 --data data/chain8 --out data/models/chain8 --steps 600 --lr 1e-3 --beta 1e-2 \
    --threads 1 --no-progress

# ship (the model and its training record; checkpoints are not shipped)
for pair in multirobot3:mr3_r3:mr3_r3; do  # chain8 is not shipped (RESULTS section 8)
    IFS=: read -r name model data <<< "$pair"
    rm -rf "lsd/models/$name" && mkdir -p "lsd/models/$name"
    cp "data/models/$model"/{model.safetensors,config.json,training.json} "lsd/models/$name/"
    cp "data/$data/manifest.json" "lsd/models/$name/data_manifest.json"
done

# the rounds' demonstration costs, and 100 held-out problems against uniform and hybrid sampling
python benchmarks/demo_rounds.py data/mr3_r0 data/mr3_r1 data/mr3_r2 data/mr3_r3
# round 1's first held-out figures (N <= 1000; benchmarks/results/learned/multirobot3, RESULTS section 8)
lsd evaluate --env lsd/MultiRobot3-v0 --model data/models/mr3_r1 --samplers uniform,hybrid,learned:0.5,learned:0.9 \
    --first-seed 100000 --problems 100 --samples 100,200,500,1000 --workers "$WORKERS" --quiet \
    --out benchmarks/results/learned/multirobot3
# round by round on the same 100 held-out problems, N up to 2000 (uniform also at 5000): uniform and hybrid do not
# use the model and every run's seed depends only on the problem and the budget's index, so they run once and the
# learned samplers once per round; then one table, each run's cost divided by the best any run found for that problem
lsd evaluate --env lsd/MultiRobot3-v0 --samplers uniform,hybrid --first-seed 100000 --problems 100 \
    --samples 100,200,500,1000,2000 --workers "$WORKERS" --quiet --out data/mr3_eval_uh
lsd evaluate --env lsd/MultiRobot3-v0 --samplers uniform --first-seed 100000 --problems 100 \
    --samples 5000 --workers "$WORKERS" --quiet --out data/mr3_eval_u5000
for round in 1 2 3; do
    lsd evaluate --env lsd/MultiRobot3-v0 --model "data/models/mr3_r$round" --samplers learned:0.5,learned:0.9 \
        --first-seed 100000 --problems 100 --samples 100,200,500,1000,2000 --workers "$WORKERS" --quiet \
        --out "data/mr3_eval_r$round"
done
python - <<'PY'
from pathlib import Path
from lsd.results import add_normalized_cost, read_results, summary_markdown, write_results
rows = []
for tag, folder in [("", "uh"), ("", "u5000"), ("r1 ", "r1"), ("r2 ", "r2"), ("r3 ", "r3")]:
    for row in read_results(Path(f"data/mr3_eval_{folder}/results.csv")):
        row["sampler"] = tag + row["sampler"]
        rows.append(row)
add_normalized_cost(rows)
Path("data/mr3_eval_all").mkdir(exist_ok=True)
write_results(Path("data/mr3_eval_all/results.csv"), rows)
print(summary_markdown(rows))
PY
lsd evaluate --env lsd/Chain8-v0 --model data/models/chain8 --samplers uniform,hybrid,learned:0.5,learned:0.9 \
    --first-seed 100000 --problems 100 --samples 50,100,200,500,1000 --workers "$WORKERS" --quiet \
    --out benchmarks/results/learned/chain8

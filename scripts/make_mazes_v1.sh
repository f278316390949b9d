#!/usr/bin/env bash
# The -v1 maze models of the maze-generalization experiment on v1 (issue #24): lsd/models/maze_low_v1,
# maze_medium_v1, maze_high_v1 (one complexity each, 2000 non-trivial problems) and maze_mixed_v1 (the paper's
# "All": the union of the three complexities' 6000 problems, a model of lsd/MazeMixed-v1, whose problems are the
# three complexities with equal probability), then the experiment on held-out problems with them.
# Run from the repository root in an environment with the project installed (`pip install -e ".[learn]"`).
# Training seeds 0..1999 of each -v1 maze; validation seeds 50000..50049 (the recipe's choice); evaluation
# 100000+ (never seen in training or in the choice). Wall times: one process at nice 5 on the 2-core development
# machine with one other job beside it (benchmarks/RESULTS.md section 35).
set -euo pipefail
export OMP_NUM_THREADS=1

# Demonstrations: one uniform FMT* run at N = 1000 per problem, 50 states each, in folders of 1000 problems (a folder's
# --problems is one of its settings: more data is another folder with the next --first-seed, trained on together).
# ~0.4 s a problem (MazeLow-v1's first 1000: 131 s, its detours shorter).
for c in low medium high; do
    for first in 0 1000; do
        lsd generate --env "lsd/Maze${c^}-v1" --problems 1000 --first-seed "$first" --shard-size 250 \
            --out "data/mz1_${c}_s${first}" --samples 1000 --runs 1 --workers 1 --no-progress
    done
done

# The recipe, chosen on MazeHigh-v1's validation seeds 50000-50049 (learned:0.5 at N = 100, 200, 500 against uniform
# and the v0 model maze_high; RESULTS section 35) among five on the same 2000 problems: the v0 recipe (512-512, the
# plain vector), a grid CNN, a grid CNN with dropout 0.3, a grid CNN with beta 1e-2, and (chosen) a grid CNN with
# 256-256 and dropout 0.3 -- the one recipe whose held-out / training reconstruction met the issue's 1.5x (1.35x)
# with the others' validation planning. Early stopping on the held-out problems (the highest fifth of the seeds)
# every 250 steps, patience 4, the best evaluation's weights kept.
TRAIN=(--steps 6000 --lr 1e-3 --beta 4e-3 --hidden 256,256 --dropout 0.3 --grid-cnn --recon-weights auto
       --log-every 250 --early-stopping 4 --threads 1 --no-progress)
lsd train --env lsd/MazeLow-v1 --data data/mz1_low_s0 data/mz1_low_s1000 --out data/models/maze_low_v1 \
    "${TRAIN[@]}"                                   # 295 s; kept step 5000; held-out / training recon 1.28x
lsd train --env lsd/MazeMedium-v1 --data data/mz1_medium_s0 data/mz1_medium_s1000 --out data/models/maze_medium_v1 \
    "${TRAIN[@]}"                                   # 225 s; kept step 4250; 1.47x
lsd train --env lsd/MazeHigh-v1 --data data/mz1_high_s0 data/mz1_high_s1000 --out data/models/maze_high_v1 \
    "${TRAIN[@]}"                                   # 90 s; kept step 2750; 1.35x
# the paper's "All": one lsd/MazeMixed-v1 model on the three complexities' 6000 problems (datasets of one env family:
# lsd train accepts them for any member); 303 s, ran all 6000 steps, kept step 5250; 1.11x
lsd train --env lsd/MazeMixed-v1 --data data/mz1_{low,medium,high}_s{0,1000} --out data/models/maze_mixed_v1 \
    "${TRAIN[@]}"

# validation (seeds 50000-50049, never the held-out 100000+): each model on its own complexity (mixed: on
# lsd/MazeMixed-v1), against uniform and the v0 model; 40-155 s each
for c in low medium high mixed; do
    lsd evaluate --env "lsd/Maze${c^}-v1" --model "data/models/maze_${c}_v1" --samplers uniform,learned:0.5 \
        --samples 100,200,500 --problems 50 --first-seed 50000 --workers 1 --quiet --out "data/val/maze_${c}_v1"
    lsd evaluate --env "lsd/Maze${c^}-v1" --model "lsd/models/maze_${c}" --samplers learned:0.5 \
        --samples 100,200,500 --problems 50 --first-seed 50000 --workers 1 --quiet --out "data/val/maze_${c}_v0model"
done

# ship (the model and its training record; checkpoints are not shipped); data_manifest.json holds the union's
# manifests and its hash (config.json's data_manifest_hash)
ship() {  # name folder...
    local name=$1; shift
    rm -rf "lsd/models/$name" && mkdir -p "lsd/models/$name"
    cp "data/models/$name"/{model.safetensors,config.json,training.json} "lsd/models/$name/"
    python - "$name" "$@" <<'PY'
import hashlib, json, sys
name, folders = sys.argv[1], sys.argv[2:]
manifests = [json.load(open(f"{d}/manifest.json")) for d in folders]
hashes = [m["dataset_sha256"] for m in manifests]
union = {"format": "lsd-demonstrations-union", "note": "the model was trained on the union of these datasets "
         "(lsd train --data A B ...); data_manifest_hash = sha256 of their dataset_sha256, one per line, in order",
         "data_manifest_hash": hashlib.sha256("\n".join(hashes).encode()).hexdigest(),
         "problems": sum(m["counts"]["problems_total"] for m in manifests), "datasets": manifests}
with open(f"lsd/models/{name}/data_manifest.json", "w") as f:
    json.dump(union, f, indent=1)
    f.write("\n")
PY
}
for c in low medium high; do ship "maze_${c}_v1" "data/mz1_${c}_s0" "data/mz1_${c}_s1000"; done
ship maze_mixed_v1 data/mz1_{low,medium,high}_s{0,1000}

# the held-out figures (100 problems of each test complexity, seeds 100000-100099), against the independent
# references: FMT* at N_ref = 1250, the best of uniform and the v0 model's learned:0.5 (independent of the v1
# models); the first 50 problems' entries are those of the earlier 50-problem files
for c in Low Medium High; do
    lsd reference --env "lsd/Maze$c-v1" --problems 100 --first-seed 100000 \
        --out "docs/experiments/references/Maze$c-v1.json" --samples 1250 --runs 1 --planner fmt \
        --samplers uniform,learned:0.5 --model "lsd/models/maze_${c,,}" --overwrite
done
lsd experiment maze-generalization --env-version v1 --references docs/experiments/references \
    --out docs/experiments/maze-generalization/v1 --workers 2 --overwrite          # 909 s at load ~4
lsd experiment index --out docs/experiments
# uniform further on MazeHigh-v1's held-out problems, to read samples-to-quality past the runs' N = 500 (RESULTS 35)
lsd evaluate --env lsd/MazeHigh-v1 --samplers uniform --samples 1000,2000 --problems 100 --first-seed 100000 \
    --reference docs/experiments/references/MazeHigh-v1.json --workers 1 --quiet --out data/maze_high_v1_uniform

# the data curve of RESULTS 35 (not shipped): a third folder per complexity and the same recipe on 3000 problems
#   lsd generate --env "lsd/Maze${c^}-v1" --problems 1000 --first-seed 2000 --shard-size 250 --out "data/mz1_${c}_s2000" \
#       --samples 1000 --runs 1 --workers 1 --no-progress
#   lsd train --env "lsd/Maze${c^}-v1" --data data/mz1_${c}_s{0,1000,2000} --out "data/models/mz1_${c}_3k" "${TRAIN[@]}"

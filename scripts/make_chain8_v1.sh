#!/usr/bin/env bash
# The Chain8-v1 model (lsd/models/chain8_v1, issue #24), its validation choice and its held-out figures.
# Run from the repository root in an environment with the project installed (`pip install -e ".[learn]"`).
# Training seeds 0..4999 (non-trivial lsd/Chain8-v1 problems); validation 50000..50049; evaluation 100000..100099
# (never seen in training or in the choice). Wall times: one process each, `nice -n 10`, on the shared 2-core
# machine at load 9-15 (a process got 15-40% of a core); benchmarks/RESULTS.md section 27. Section 34 regenerated
# the two folders (the same dataset_sha256), added seeds 2000..4999 and trained the 5000-problem candidates below
# (bracketed wall times: one process at load ~2, about a full core); none beat section 27's model on validation,
# and the one that tied it, with 5000 problems and the cubes as a set, ships (below).
set -euo pipefail
export OMP_NUM_THREADS=1

# Demonstrations: one uniform FMT* run at N = 1000 per problem, 50 states each, in folders of 1000 problems. A folder's
# --problems is one of its settings (a resume must match it), so more data is another folder with the next
# --first-seed, trained on together (`lsd train --data A B`). ~0.45 CPU-s a problem; 7% unsolved (no rows).
lsd generate --env lsd/Chain8-v1 --problems 1000 --first-seed 0 --shard-size 250 --out data/c8v1_s0 \
    --samples 1000 --runs 1 --workers 1 --no-progress          # 2436 s wall (~7.5 CPU-min) [399 s]
lsd generate --env lsd/Chain8-v1 --problems 1000 --first-seed 1000 --shard-size 250 --out data/c8v1_s1000 \
    --samples 1000 --runs 1 --workers 1 --no-progress          # 2244 s wall [365 s]
# the next folders, to the issue's 5000 (section 34; the shipped model learned from all five): [373, 370, 375 s]
for s in 2000 3000 4000; do
    lsd generate --env lsd/Chain8-v1 --problems 1000 --first-seed $s --shard-size 250 --out data/c8v1_s$s \
        --samples 1000 --runs 1 --workers 1 --no-progress
done

# Three recipes: the v0 chain recipe (--grid-cnn, beta 1e-2, latent 3) with early stopping on the held-out problems
# and at most 800 steps, on 1000 and on 2000 problems, and the same with dropout 0.3 on 2000 (section 27's choice)
TRAIN=(--env lsd/Chain8-v1 --steps 800 --lr 1e-3 --beta 1e-2 --grid-cnn --threads 1 --log-every 200 --early-stopping 2
       --no-progress)
lsd train --data data/c8v1_s0 --out data/models/c8v1_plain_1k "${TRAIN[@]}"                          # 366 s
lsd train --data data/c8v1_s0 data/c8v1_s1000 --out data/models/c8v1_plain_2k "${TRAIN[@]}"          # 416 s
lsd train --data data/c8v1_s0 data/c8v1_s1000 --out data/models/c8v1_drop_2k --dropout 0.3 "${TRAIN[@]}"  # 427 s

# Validation (seeds 50000..50049): uniform and the v0 model once, each new model's learned samplers; within 5% is
# measured against the best cost any of these runs found on the problem (RESULTS section 27)
lsd evaluate --env lsd/Chain8-v1 --model lsd/models/chain8 --samplers uniform,learned:0.5,learned:0.9 \
    --samples 200,1000 --problems 50 --first-seed 50000 --workers 1 --quiet --out data/c8v1_val/v0      # 1155 s
for m in c8v1_plain_1k c8v1_plain_2k c8v1_drop_2k; do                                                  # 86-370 s each
    lsd evaluate --env lsd/Chain8-v1 --model "data/models/$m" --samplers learned:0.5,learned:0.9 \
        --samples 200,1000 --problems 50 --first-seed 50000 --workers 1 --quiet --out "data/c8v1_val/$m"
done

# Section 34, the 5000 problems (none better than section 27's c8v1_drop_2k at learned:0.5 within 5 % at N = 200 on
# the validation seeds, 0.12-0.18 against 0.18; boxes 5k seed 1 ties it and ships, below)
D5=(data/c8v1_s0 data/c8v1_s1000 data/c8v1_s2000 data/c8v1_s3000 data/c8v1_s4000)
TRAIN5=(--env lsd/Chain8-v1 --lr 1e-3 --beta 1e-2 --dropout 0.3 --threads 1 --log-every 200 --no-progress)
lsd train --data "${D5[@]}" --out data/models/c8v1_drop_5k --grid-cnn --steps 800 --early-stopping 2 "${TRAIN5[@]}"  # [104 s]
lsd train --data "${D5[@]}" --out data/models/c8v1_drop_5k_3k --grid-cnn --steps 3000 --early-stopping 4 \
    "${TRAIN5[@]}"                                                                                     # [194 s]
# the cubes as a set in place of the voxel grid (no --grid-cnn: the set replaces the grid)
lsd train --data "${D5[@]}" --out data/models/c8v1_boxes_5k --condition boxes --steps 800 --early-stopping 2 \
    "${TRAIN5[@]}"                                                                                     # [105 s]
lsd train --data "${D5[@]}" --out data/models/c8v1_boxes_5k_3k --condition boxes --steps 3000 --early-stopping 4 \
    "${TRAIN5[@]}"                                                                                     # [230 s]
#   (--steps 8000 with the same --early-stopping 4 stops at 3600 and keeps step 2800: the same weights [279 s])
# training-seed spread: the shipped recipe again with --seed 1, 2 on the 2000 and on the 5000 problems, and boxes
for seed in 1 2; do
    lsd train --data data/c8v1_s0 data/c8v1_s1000 --out data/models/c8v1_drop_2k_s$seed --grid-cnn --steps 800 \
        --early-stopping 2 --seed $seed "${TRAIN5[@]}"                                                 # [80 s]
    lsd train --data "${D5[@]}" --out data/models/c8v1_drop_5k_s$seed --grid-cnn --steps 800 --early-stopping 2 \
        --seed $seed "${TRAIN5[@]}"                                                                    # [92 s]
done
lsd train --data "${D5[@]}" --out data/models/c8v1_boxes_5k_s1 --condition boxes --steps 800 --early-stopping 2 \
    --seed 1 "${TRAIN5[@]}"
# validation: uniform once [25 s], the shipped model again [51 s], each candidate [50-64 s]; within 5 % is against
# the best cost any of these runs found on the problem (their results.csv together; RESULTS section 34)
lsd evaluate --env lsd/Chain8-v1 --samplers uniform --samples 200,1000 --problems 50 --first-seed 50000 --workers 1 \
    --quiet --out data/c8v1_val/uniform
for m in lsd/models/chain8_v1 data/models/c8v1_{drop_5k,drop_5k_3k,boxes_5k,boxes_5k_3k,drop_2k_s1,drop_2k_s2} \
         data/models/c8v1_{drop_5k_s1,drop_5k_s2,boxes_5k_s1}; do
    lsd evaluate --env lsd/Chain8-v1 --model "$m" --samplers learned:0.5,learned:0.9 --samples 200,1000 \
        --problems 50 --first-seed 50000 --workers 1 --quiet --out "data/c8v1_val/$(basename "$m")"
done

# ship c8v1_boxes_5k_s1 (the model and its training record; checkpoints are not shipped): section 34's candidates
# tie at the selection measure (learned:0.5 within 5 % at N = 200 on seeds 50000-50049: boxes 5k seed 1 0.18, as
# section 27's c8v1_drop_2k, 4 / 4 problems each way; on the 150 validation seeds 50000-50149 0.23 each, 15 / 15);
# the tie is broken by the issue's other aims, which only the 5000-problem models meet: 5000 training problems and
# held-out / training reconstruction within 1.5x (1.18x against 2.05x). It learned from five datasets:
# data_manifest.json holds their manifests and the union's hash, as config.json's data_manifest_hash
rm -rf lsd/models/chain8_v1 && mkdir -p lsd/models/chain8_v1
cp data/models/c8v1_boxes_5k_s1/{model.safetensors,config.json,training.json} lsd/models/chain8_v1/
python - <<'PY'
import hashlib, json
manifests = [json.load(open(f"data/{d}/manifest.json")) for d in ("c8v1_s0", "c8v1_s1000", "c8v1_s2000", "c8v1_s3000",
                                                                   "c8v1_s4000")]
hashes = [m["dataset_sha256"] for m in manifests]
union = {"format": "lsd-demonstrations-union", "note": "the model was trained on the union of these datasets "
         "(lsd train --data A B); data_manifest_hash = sha256 of their dataset_sha256, one per line, in order",
         "data_manifest_hash": hashlib.sha256("\n".join(hashes).encode()).hexdigest(),
         "problems": sum(m["counts"]["problems_total"] for m in manifests), "datasets": manifests}
with open("lsd/models/chain8_v1/data_manifest.json", "w") as f:
    json.dump(union, f, indent=1)
    f.write("\n")
PY

# the held-out figures with it (EXPERIMENT_MODELS["chain8_v1"]: the v1 run uses it); the reference file
# docs/experiments/references/Chain8-v1.json was made with uniform and the v0 model's learned:0.5 (independent of
# this run)
lsd experiment chain --env-version v1 --references docs/experiments/references --out docs/experiments/chain/v1 \
    --workers 1 --overwrite                                    # 259 s

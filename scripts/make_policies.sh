#!/usr/bin/env bash
# Train the shipped RL policies (lsd/models/policies/<name>/) with `lsd rl train`, each with its own recipe.
#
# Every run validates on seeds 50000-50049 (never the evaluation seeds 100000+) and ships the policy with the
# best validation success; its config.json records the recipe, the steps, the wall time to that policy and the
# weights' sha256. Measured on 2 shared CPU cores, torch 1 thread, no GPU (benchmarks/RESULTS.md section 7):
#
#   name            recipe                                                    steps (shipped / run)  wall to shipped
#   geometric2d     SAC + HER, sparse, 16 rays, collision_penalty 5             50,000 / 118,554       3166 s
#   narrow_gap2d    SAC + HER, sparse, 16 rays                                  15,000 / 15,000        1163 s
#   narrow_passage  SAC + HER, sparse, rays                                     5,000 / 5,000          261 s
#
# SAC + HER is rl-baselines3-zoo's goal-conditioned setting (lsd.rl.config.DEFAULTS: batch 256, γ 0.95,
# lr 1e-3, τ 0.05, [128, 128], `future` k = 4). The PPO recipe on the batched env with the geodesic reward and
# the goal in the robot's frame validated at 0.48-0.56 on Geometric2D in 1.5M steps (under the shipped
# policy's 0.64; benchmarks/RESULTS.md section 18, benchmarks/rl_ablation.py rows goal-frame and
# goal-frame-stack), so it does not ship yet; PPO_GEO=1 trains it into $RUNS/geometric2d_ppo, not shipped.
# Runs resume: run the script again after an interruption, or with larger STEPS_* to go on.
set -euo pipefail
LSD=${LSD:-lsd}
RUNS=${RUNS:-runs/rl}
DEST=${DEST:-lsd/models/policies}
STEPS_GEO=${STEPS_GEO:-150000}
STEPS_GAP=${STEPS_GAP:-15000}
STEPS_NP=${STEPS_NP:-5000}
STEPS_GEO_PPO=${STEPS_GEO_PPO:-1966080}
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1

run() {  # name env steps [lsd rl train flags...]: train (or resume) into $RUNS/name
  local name=$1 env=$2 steps=$3; shift 3
  local resume=() t0=$SECONDS
  [[ -f "$RUNS/$name/run.json" ]] && resume=(--resume)
  nice -n 10 "$LSD" rl train --env "$env" --steps "$steps" --out "$RUNS/$name" --quiet "${resume[@]}" "$@"
  echo "$name: $((SECONDS - t0)) s wall in this call (the run's own: $RUNS/$name/learning_curve.csv)"
}

ship() {  # name: copy the run's best-validated policy into $DEST/name
  mkdir -p "$DEST/$1"
  cp "$RUNS/$1"/{policy.safetensors,config.json,learning_curve.csv,learning_curve.png} "$DEST/$1/"
}

# Geometric2D: a collision costs 5 steps (collision_penalty 5) instead of 1, so grazing a cube is no shortcut;
# the shipped policy is the best validated (50k steps; the run was stopped at 118k, validation flat at 0.52-0.60
# from 55k on: benchmarks/RESULTS.md section 7)
{ run geometric2d lsd/Geometric2D-v0 "$STEPS_GEO" --algo sac --her \
    --env-kwargs '{"reward_type": "sparse", "collision": "stay", "rays": true, "collision_penalty": 5}' \
  && ship geometric2d; } &
{ run narrow_gap2d lsd/NarrowGap2D-v0 "$STEPS_GAP" --algo sac --her && ship narrow_gap2d; } &
wait
run narrow_passage lsd/NarrowPassage-v0 "$STEPS_NP" --algo sac --her && ship narrow_passage

if [[ "${PPO_GEO:-0}" == 1 ]]; then
  # PPO on the batched vector env (64 envs x 128 steps, batch 4096, 10 epochs, [128, 128], γ 0.99) with the
  # geodesic potential-shaped reward, a collision costing 5 steps, 32 rays and the goal in the robot's frame,
  # validated every 245,760 steps (benchmarks/rl_ablation.py row goal-frame; add --frame-stack 4 for
  # goal-frame-stack). Not shipped: see the header.
  run geometric2d_ppo lsd/Geometric2D-v0 "$STEPS_GEO_PPO" --algo ppo --vec-env batched --n-envs 64 --gamma 0.99 \
    --env-kwargs '{"reward_type": "geodesic", "collision": "stay", "rays": 32, "collision_penalty": 5}' \
    --goal-frame --algo-kwargs '{"n_steps": 128, "batch_size": 4096, "n_epochs": 10, "net_arch": [128, 128]}' \
    --eval-every 245760 --eval-episodes 50
fi

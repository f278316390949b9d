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
#   maze_low        SAC, geodesic (grid field), γ 0.98, 16 rays                 4,000 / 12,233         463 s
#   multirobot3     SAC, geodesic (Euclidean: no boxes), γ 0.98, penalty 5      5,000 / 5,748          1354 s
#   chain8          SAC, geodesic (Euclidean: no boxes), γ 0.98, penalty 5      5,000 / 5,754          1351 s
#   spacecraft      SAC, geodesic (Euclidean: no boxes), γ 0.98, penalty 5      5,000 / 5,168          1467 s
#   lane_change     SAC, geodesic (Euclidean: no boxes), γ 0.98, penalty 5      5,000 / 5,694          1527 s
#
# The last five (issue #26, benchmarks/RESULTS.md section 28) were trained five at once on the 2 shared cores at a
# load average of 13-14 (each process got ~7% of a core, ~45 SAC steps per CPU-second), validated on 20 problems
# (seeds 50000-50019) every 4000 (maze_low) or 2500 steps; their budgets are what one session allowed and far below
# what these systems need: each ships its best-validated policy, whatever it reaches (section 28 says what).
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
STEPS_MAZE=${STEPS_MAZE:-12000}
STEPS_OTHER=${STEPS_OTHER:-5000}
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

# The maze, the arm, the robots, the spacecraft and the lane change: SAC without HER on the potential-shaped
# reward (reward_type "geodesic": MazeLow's 256² grid distance field; the goal-space Euclidean distance where the
# world has no boxes), γ 0.98 (also the shaping's γ), a collision costing 5 steps on the four without boxes
{ run maze_low lsd/MazeLow-v0 "$STEPS_MAZE" --algo sac --reward geodesic --gamma 0.98 --eval-every 4000 \
    --eval-episodes 20 && ship maze_low; } &
for spec in multirobot3:lsd/MultiRobot3-v0 chain8:lsd/Chain8-v0 spacecraft:lsd/Spacecraft-v0 \
            lane_change:lsd/LaneChange-v0; do
  { run "${spec%%:*}" "${spec#*:}" "$STEPS_OTHER" --algo sac --gamma 0.98 --eval-every 2500 --eval-episodes 20 \
      --env-kwargs '{"reward_type": "geodesic", "collision": "stay", "rays": true, "collision_penalty": 5}' \
    && ship "${spec%%:*}"; } &
done
wait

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

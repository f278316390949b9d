#!/usr/bin/env bash
# Train the shipped RL policies (lsd/models/policies/<name>/) with `lsd rl train`.
#
# SAC + HER (zoo goal-conditioned defaults, lsd.rl.config.DEFAULTS) on the RL-ready variant of each env:
# sparse reward, collision="stay", rays; validated every 5000 steps on seeds 50000-50049 (never the
# evaluation seeds 100000+); the policy with the best validation success is what ships.
# Measured on 2 shared CPU cores, torch 1 thread, no GPU (see benchmarks/RESULTS.md, section "RL baseline").
# Runs resume: run the script again after an interruption.
set -euo pipefail
LSD=${LSD:-lsd}
RUNS=${RUNS:-runs/rl}
DEST=${DEST:-lsd/models/policies}
STEPS_GEO=${STEPS_GEO:-150000}
STEPS_GAP=${STEPS_GAP:-15000}
STEPS_NP=${STEPS_NP:-5000}

train() {  # name env steps [extra flags...]
  local name=$1 env=$2 steps=$3; shift 3
  local resume=()
  [[ -f "$RUNS/$name/run.json" ]] && resume=(--resume)
  nice -n 10 "$LSD" rl train --env "$env" --algo sac --her --steps "$steps" --out "$RUNS/$name" --quiet "${resume[@]}" "$@"
  mkdir -p "$DEST/$name"
  cp "$RUNS/$name"/{policy.safetensors,config.json,learning_curve.csv,learning_curve.png} "$DEST/$name/"
}

# Geometric2D: a collision costs 5 steps (collision_penalty 5) instead of 1, so grazing a cube is no shortcut;
# the shipped policy is the best validated (50k steps; the run was stopped at 118k, validation flat at 0.52-0.60
# from 55k on: benchmarks/RESULTS.md section 7)
train geometric2d lsd/Geometric2D-v0 "$STEPS_GEO" \
  --env-kwargs '{"reward_type": "sparse", "collision": "stay", "rays": true, "collision_penalty": 5}' &
train narrow_gap2d lsd/NarrowGap2D-v0 "$STEPS_GAP" &
wait
train narrow_passage lsd/NarrowPassage-v0 "$STEPS_NP"

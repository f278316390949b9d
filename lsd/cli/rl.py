"""The RL baseline: train stable-baselines3 policies on an env (``lsd rl train``), exported to safetensors.

``lsd rl train --env ID --algo sac|tqc|ppo --steps N --out DIR [--her] [--env-kwargs JSON]
[--reward sparse|dense|geodesic|cost] [--rays K] [--gamma G] [--goal-frame] [--frame-stack K]
[--vec-env dummy|batched] [--curriculum START:STEPS] [--n-envs K] [--seed S] [--device auto|cpu|cuda]
[--resume]``
(``--reward`` and ``--rays`` set those env options, ``--gamma`` the learner's γ and so the
shaping's; a flag and ``--env-kwargs``/``--algo-kwargs`` naming the same key differently is
refused) writes ``DIR/policy.safetensors``
+ ``DIR/config.json`` (what ``lsd evaluate --rl DIR`` loads), ``learning_curve.csv`` and
``learning_curve.png`` (validation seeds 50000+) and pickle-free checkpoints for ``--resume``
(:mod:`lsd.rl.checkpoint`). See :mod:`lsd.rl.train`.
"""

from __future__ import annotations

import argparse

from lsd.cli.common import json_object
from lsd.rl.config import ALGOS, VEC_ENVS, RLConfig
from lsd.rl.curriculum import parse_curriculum
from lsd.rl.envs import DEFAULT_ENV_KWARGS
from lsd_envs.envs.base import REWARD_TYPES
from planners.errors import InvalidInput

#: RLConfig parameter -> flag
FLAGS = {"env_id": "--env", "algo": "--algo", "steps": "--steps", "out": "--out", "her": "--her",
         "env_kwargs": "--env-kwargs", "n_envs": "--n-envs", "seed": "--seed", "device": "--device",
         "eval_every": "--eval-every", "eval_episodes": "--eval-episodes", "algo_kwargs": "--algo-kwargs",
         "obs_keys": "--obs-keys", "goal_frame": "--goal-frame", "frame_stack": "--frame-stack",
         "vec_env": "--vec-env"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="rl_command", metavar="RL_COMMAND")
    sub.required = True
    train = sub.add_parser("train", help="train a policy with stable-baselines3 (checkpoints, learning curve)",
                           description="Train a stable-baselines3 policy on an lsd env; writes policy.safetensors "
                                       "+ config.json, learning_curve.csv/png and resumable checkpoints.")
    train.add_argument("--env", required=True, help="environment id")
    train.add_argument("--algo", default="sac", choices=sorted(ALGOS), help="algorithm (default sac; tqc needs sb3-contrib)")
    train.add_argument("--steps", type=int, required=True, help="environment steps in all")
    train.add_argument("--out", required=True, help="the run's folder")
    train.add_argument("--her", action="store_true", help="hindsight experience replay (sac, tqc)")
    train.add_argument("--env-kwargs", default=None,
                       help='JSON env options (default {"reward_type": "sparse", "collision": "stay", "rays": true})')
    train.add_argument("--algo-kwargs", default=None, help="JSON hyperparameter overrides (see lsd.rl.config.DEFAULTS)")
    train.add_argument("--obs-keys", default=None, help="comma-separated observation entries the policy reads")
    train.add_argument("--reward", default=None, choices=list(REWARD_TYPES),
                       help="the env's reward_type (default sparse; geodesic: potential shaping on the "
                            "obstacle-aware distance to the goal; no --her with dense or geodesic)")
    train.add_argument("--rays", type=int, default=None, help="rays in the observation (default 16 in 2-D)")
    train.add_argument("--gamma", type=float, default=None,
                       help="discount γ (also the shaping's γ for dense/geodesic rewards)")
    train.add_argument("--goal-frame", action="store_true",
                       help="observe the goal's distance and direction from the robot (goal_polar)")
    train.add_argument("--frame-stack", type=int, default=1, help="observe the last K frames (default 1)")
    train.add_argument("--vec-env", default="dummy", choices=list(VEC_ENVS),
                       help="dummy (default) or batched (all envs in one numpy step; 2-D box worlds only)")
    train.add_argument("--curriculum", default=None, metavar="START:STEPS",
                       help="near goals first: problems whose start-goal distance exceeds START (a fraction of the "
                            "goal space's diameter) are redrawn, the limit growing linearly to every problem at "
                            "STEPS training steps (START:STEPS:MAX_DRAWS sets the draws per reset, default 50); "
                            "validation always uses every problem")
    train.add_argument("--n-envs", type=int, default=None, help="parallel envs (default 1; ppo 8)")
    train.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    train.add_argument("--device", default="cpu", choices=["auto", "cpu", "cuda"], help="torch device (default cpu)")
    train.add_argument("--eval-every", type=int, default=5000, help="steps between validations/checkpoints (default 5000)")
    train.add_argument("--eval-episodes", type=int, default=50, help="validation problems, seeds 50000+ (default 50)")
    train.add_argument("--resume", action="store_true", help="go on from the folder's last checkpoint")
    train.add_argument("--quiet", action="store_true", help="no progress bar")


def _merge(base: dict, flags: dict, into: str) -> dict:
    """``base`` with the flags' values (those given); a key both give differently is refused."""
    out = dict(base)
    for (flag, key), value in flags.items():
        if value is None:
            continue
        if key in base and base[key] != value:
            raise InvalidInput(flag, f"the value {into} gives for {key!r} ({base[key]!r}), or leave one out", value)
        out[key] = value
    return out


def run(args) -> int:
    from lsd.rl.train import train_policy

    env_kwargs = json_object(args.env_kwargs, "--env-kwargs") if args.env_kwargs else {}
    env_kwargs = _merge(env_kwargs, {("--reward", "reward_type"): args.reward, ("--rays", "rays"): args.rays},
                        "--env-kwargs")
    if not args.env_kwargs:  # the flags go on top of the RL defaults
        env_kwargs = {**DEFAULT_ENV_KWARGS, **env_kwargs}
    algo_kwargs = json_object(args.algo_kwargs, "--algo-kwargs") if args.algo_kwargs else {}
    algo_kwargs = _merge(algo_kwargs, {("--gamma", "gamma"): args.gamma}, "--algo-kwargs")
    config = RLConfig(env_id=args.env, algo=args.algo, steps=args.steps, out=args.out, her=args.her,
                      env_kwargs=env_kwargs,
                      obs_keys=[k.strip() for k in args.obs_keys.split(",") if k.strip()] if args.obs_keys else None,
                      n_envs=args.n_envs, seed=args.seed, device=args.device, eval_every=args.eval_every,
                      eval_episodes=args.eval_episodes, algo_kwargs=algo_kwargs, goal_frame=args.goal_frame,
                      frame_stack=args.frame_stack, vec_env=args.vec_env,
                      curriculum=None if args.curriculum is None else parse_curriculum(args.curriculum).record())
    summary = train_policy(config, progress=not args.quiet, resume=args.resume)
    best = summary["best"] or {}
    print(f"{summary['steps']} steps in {summary['wall_s']:.0f} s; best validation success "
          f"{best.get('success_rate', float('nan')):.2f} at {best.get('steps', 0)} steps")
    print(f"wrote {args.out}/policy.safetensors, {args.out}/config.json, {args.out}/learning_curve.csv, "
          f"{args.out}/learning_curve.png")
    return 0

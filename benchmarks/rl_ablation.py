"""The RL baseline's ablation on Geometric2D (issue #26): today's recipe, then one change per row.

    nice -n 10 python benchmarks/rl_ablation.py --out /tmp/ablation [--rows baseline,gamma,...]
        [--scale 1.0] [--problems 50] [--eval-episodes 20]

Rows (each adds its change to the row before):

* ``baseline`` — today's recipe: SAC + HER, γ 0.95, 16 rays, sparse reward (``lsd.rl.config.DEFAULTS``);
* ``gamma`` — γ 0.99;
* ``rays`` — 64 rays;
* ``geodesic`` — the geodesic potential-shaped reward (so no HER: plain SAC);
* ``ppo-batched`` — PPO on the batched vector env (64 envs × 128 steps, batch 4096, 10 epochs,
  [128, 128], ``lsd.rl.vector_env``);
* ``stack`` — the goal in the robot's frame and the last 4 frames.

Two rows of the recipe the shipped Geometric2D policy comes from (``scripts/make_policies.sh``), each on its
own, not on the row before:

* ``goal-frame`` — PPO on the batched env, geodesic reward, 32 rays, ``collision_penalty`` 5, γ 0.99, the
  goal in the robot's frame (64 envs × 128 steps, batch 4096, 10 epochs, [128, 128]), validated every
  245,760 steps;
* ``goal-frame-stack`` — the same with the last 4 frames.

Each row trains with ``lsd.rl.train.train_policy`` into ``OUT/<row>/`` (the policy kept is the best on the
validation seeds 50000+), then rolls the kept policy out once on each held-out problem (seeds 100000+) and
appends one JSON line to ``OUT/rows.jsonl``: success rate, mean cost when solved, mean cost ratio to the
exact shortest path (``lsd_envs.geodesic``: the visibility graph in these worlds), mean steps, the training
steps and wall time. A row already in ``rows.jsonl`` is skipped, so the script can be stopped and run again.
``--scale`` multiplies every row's step budget. ``--no-train`` scores each row's folder as it stands (a run
stopped before its budget, e.g. by ``lsd rl train``'s Ctrl-C: its best validated policy so far).
"""

import argparse
import csv
import json
import math
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

warnings.filterwarnings("ignore")

ENV = "lsd/Geometric2D-v0"
SPARSE = {"reward_type": "sparse", "collision": "stay"}
GEODESIC = {"reward_type": "geodesic", "collision": "stay"}
GOAL_FRAME = {"reward_type": "geodesic", "collision": "stay", "rays": 32, "collision_penalty": 5}
#: PPO as ``scripts/make_policies.sh`` passes it (learning rate and λ: the defaults, 3e-4 and 0.95)
PPO_CLI = {"n_steps": 128, "batch_size": 4096, "n_epochs": 10, "net_arch": [128, 128], "gamma": 0.99}
PPO = {"n_steps": 128, "batch_size": 4096, "n_epochs": 10, "learning_rate": 3e-4, "gae_lambda": 0.95,
       "gamma": 0.99, "net_arch": [128, 128]}
#: row -> (RLConfig keyword arguments, steps at scale 1, evaluation every that many steps)
ROWS = {
    "baseline": ({"algo": "sac", "her": True, "env_kwargs": {**SPARSE, "rays": True}}, 15_000, 5_000),
    "gamma": ({"algo": "sac", "her": True, "env_kwargs": {**SPARSE, "rays": True},
               "algo_kwargs": {"gamma": 0.99}}, 15_000, 5_000),
    "rays": ({"algo": "sac", "her": True, "env_kwargs": {**SPARSE, "rays": 64},
              "algo_kwargs": {"gamma": 0.99}}, 15_000, 5_000),
    "geodesic": ({"algo": "sac", "env_kwargs": {**GEODESIC, "rays": 64}, "algo_kwargs": {"gamma": 0.99}},
                 15_000, 5_000),
    "ppo-batched": ({"algo": "ppo", "env_kwargs": {**GEODESIC, "rays": 64}, "algo_kwargs": PPO, "n_envs": 64,
                     "vec_env": "batched"}, 491_520, 163_840),
    "stack": ({"algo": "ppo", "env_kwargs": {**GEODESIC, "rays": 64}, "algo_kwargs": PPO, "n_envs": 64,
               "vec_env": "batched", "goal_frame": True, "frame_stack": 4}, 491_520, 163_840),
    "goal-frame": ({"algo": "ppo", "env_kwargs": GOAL_FRAME, "algo_kwargs": PPO_CLI, "n_envs": 64, "vec_env": "batched",
                    "goal_frame": True}, 1_966_080, 245_760),
    "goal-frame-stack": ({"algo": "ppo", "env_kwargs": GOAL_FRAME, "algo_kwargs": PPO_CLI, "n_envs": 64,
                          "vec_env": "batched", "goal_frame": True, "frame_stack": 4}, 1_966_080, 245_760),
}


def held_out(policy, problems: int, first_seed: int = 100_000) -> dict:
    """Success, cost when solved and cost / exact shortest path of ``policy`` on the held-out problems."""
    from lsd.rl.rollout import rollout
    from lsd_envs.geodesic import geodesic_field

    env = policy.make_env(ENV)
    results, ratios = [], []
    for i in range(problems):
        r = rollout(policy, env, seed=first_seed + i)
        results.append(r)
        if r.success:
            base = env.unwrapped
            best = float(geodesic_field(base.problem, 2).distance(r.path[0]))
            ratios.append(r.cost / best if best > 0 else 1.0)
    costs = [r.cost for r in results if r.success]
    return {"success_rate": float(np.mean([r.success for r in results])),
            "mean_cost": float(np.mean(costs)) if costs else math.nan,
            "cost_ratio": float(np.mean(ratios)) if ratios else math.nan,
            "mean_steps": float(np.mean([r.steps for r in results])), "problems": problems}


def run_row(name: str, out: Path, scale: float, problems: int, eval_episodes: int, train: bool = True) -> dict:
    from lsd.rl.config import RLConfig
    from lsd.rl.policy import load_policy
    from lsd.rl.train import train_policy

    kwargs, steps, every = ROWS[name]
    steps, every = max(1, int(steps * scale)), max(1, int(every * scale))
    folder = out / name
    cfg = RLConfig(env_id=ENV, steps=steps, out=str(folder), eval_every=every, eval_episodes=eval_episodes,
                   seed=0, **kwargs)
    if train:
        summary = train_policy(cfg, progress=False, resume=(folder / "run.json").exists())
    else:
        recorded = json.loads((folder / "run.json").read_text())
        if {k: v for k, v in recorded.items() if k != "steps"} != {k: v for k, v in cfg.record().items() if k != "steps"}:
            raise SystemExit(f"rl_ablation.py: error: {folder}/run.json is not the {name!r} row's run")
        curve = [{k: float(v) for k, v in r.items()} for r in csv.DictReader((folder / "learning_curve.csv").open())]
        best = max(reversed(curve), key=lambda r: r["success_rate"])  # training keeps the later of equal rows
        summary = {"steps": int(curve[-1]["steps"]), "wall_s": curve[-1]["wall_s"],
                   "best": {"steps": int(best["steps"]), "success_rate": best["success_rate"]}}
    t0 = time.perf_counter()
    scores = held_out(load_policy(folder), problems)
    best = summary["best"] or {}
    return {"row": name, **scores, "train_steps": summary["steps"], "train_wall_s": summary["wall_s"],
            "best_at_steps": best.get("steps"), "validation_success": best.get("success_rate"),
            "eval_wall_s": round(time.perf_counter() - t0, 1), "config": cfg.record()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--rows", default=",".join(ROWS))
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--problems", type=int, default=50)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--no-train", action="store_true", help="score each row's folder as it stands")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = out / "rows.jsonl"
    done = {json.loads(line)["row"] for line in log.read_text().splitlines()} if log.exists() else set()
    for name in args.rows.split(","):
        if name not in ROWS:
            raise SystemExit(f"rl_ablation.py: error: --rows: expected names of {list(ROWS)}, got {name!r}")
        if name in done:
            continue
        row = run_row(name, out, args.scale, args.problems, args.eval_episodes, train=not args.no_train)
        with log.open("a") as f:
            f.write(json.dumps(row) + "\n")
        print(f"| {name} | {row['success_rate']:.2f} | {row['mean_cost']:.3f} | {row['cost_ratio']:.2f} | "
              f"{row['mean_steps']:.0f} | {row['train_steps']} | {row['train_wall_s']:.0f} | "
              f"{row['validation_success']:.2f} @ {row['best_at_steps']} |", flush=True)


if __name__ == "__main__":
    main()

"""Our learned sampler inside OMPL's PRM* against OMPL's PRM* with its own sampler, in one run.

The problems are NarrowPassage-like geometric ones: a 3-D point among the narrow
passage's walls (``lsd/NarrowPassage-v0``'s boxes, start and goal positions, a goal
ball of radius 0.05), held-out seeds. The learned sampler is the shipped
NarrowPassage model's λ = 0.5 mixture with the positions of its 6-D states kept
(its conditioning is that of the same problem), handed to OMPL through
:func:`planners.ompl.use_sampler`; OMPL's default arm is PRM* with its own uniform
valid-state sampler. Both arms run interleaved on the same problems, with the same
time budgets and OMPL seeds; success and cost come from our own checks (exact
segment test, path length to the ball).

    python benchmarks/bench_ompl_learned.py --problems 20 --budgets 0.25,1.0 --out benchmarks/results/ompl_learned.md
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import lsd_envs  # noqa: F401
from lsd.shipped import shipped_model_dir
from planners.conformance import independent_path_check
from planners.core import box_world_problem
from planners.ompl import simple_setup, use_sampler
from planners.samplers import MixtureSampler, Sampler
from wrappers.samplers import make_sampler


class Positions(Sampler):
    """The first ``k`` coordinates of another sampler's states (a 6-D double-integrator state → its position)."""

    def __init__(self, inner: Sampler, k: int):
        super().__init__(None)
        self.inner, self.k, self.dim = inner, k, k

    def sample(self, n: int) -> np.ndarray:
        return self.inner.sample(n)[:, : self.k]

    def get_params(self) -> dict:
        return {"type": "Positions", "k": self.k, "inner": self.inner.get_params()}


def point_problem(env):
    """The 3-D point problem among the env's walls (bounds [0, 1]^3, goal ball 0.05 at the goal position)."""
    base = env.unwrapped
    boxes = np.clip(np.asarray(base.problem.conditioning["boxes"]), 0.0, 1.0)
    start, goal = base.problem.start[:3], base.problem.goal.center[:3]
    return box_world_problem(([0, 0, 0], [1, 1, 1]), [(b[0], b[1]) for b in boxes], start, goal, 0.05)


def run(problems: int, budgets: list[float], first_seed: int, lam: float) -> list[dict]:
    model = shipped_model_dir("narrow_passage")
    env = gym.make("lsd/NarrowPassage-v0")
    rows = []
    for i in range(problems):
        seed = first_seed + i
        env.reset(seed=seed)
        base = env.unwrapped
        point = point_problem(env)
        for budget in budgets:
            for arm in ("ompl-default", f"learned:{lam}"):
                setup = simple_setup(point, "PRMstar", seed=seed)
                if arm != "ompl-default":
                    def mixture(seed=seed, base=base, point=point):
                        learned = make_sampler(f"learned:{lam}", base.problem, seed=seed, model=model,
                                               conditioning=base.conditioning_vector())
                        return MixtureSampler.with_uniform(Positions(learned.primary, 3), point, lam=lam, seed=seed)
                    use_sampler(setup, mixture)
                t0 = time.perf_counter()
                setup.solve(budget)
                wall = time.perf_counter() - t0
                path = setup.path()
                ok = (len(path) > 1 and np.linalg.norm(path[-1] - point.goal.center) <= point.goal.radius + 1e-6
                      and independent_path_check(point, path))
                cost = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if ok else math.inf
                rows.append({"seed": seed, "budget": budget, "arm": arm, "success": bool(ok), "cost": cost,
                             "wall_s": wall, "drawn": setup.samples_drawn})
    return rows


def table(rows: list[dict], command: str) -> str:
    best = {}
    for r in rows:
        if r["success"]:
            best[r["seed"]] = min(best.get(r["seed"], math.inf), r["cost"])
    lines = [f"Command: `{command}`", "", "| budget (s) | arm | success | mean normalized cost (solved) | "
             "states from our sampler (median) |", "|---:|---|---:|---:|---:|"]
    for budget in sorted({r["budget"] for r in rows}):
        for arm in dict.fromkeys(r["arm"] for r in rows):
            rs = [r for r in rows if r["budget"] == budget and r["arm"] == arm]
            costs = [r["cost"] / best[r["seed"]] for r in rs if r["success"]]
            lines.append(f"| {budget:g} | {arm} | {sum(r['success'] for r in rs)}/{len(rs)} | "
                         f"{np.mean(costs):.3f} | {int(np.median([r['drawn'] for r in rs]))} |" if costs else
                         f"| {budget:g} | {arm} | 0/{len(rs)} | — | {int(np.median([r['drawn'] for r in rs]))} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=20)
    parser.add_argument("--budgets", default="0.25,1.0")
    parser.add_argument("--first-seed", type=int, default=100_000)
    parser.add_argument("--lam", type=float, default=0.5)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    rows = run(args.problems, [float(b) for b in args.budgets.split(",")], args.first_seed, args.lam)
    text = table(rows, "python " + " ".join(sys.argv))
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""How near-optimal a dataset's demonstrations are: their cost against a stronger reference, problem by problem.

Run: ``python benchmarks/demo_quality.py --env lsd/Spacecraft-v0 --data data/sc_r0 --problems 20
[--model lsd/models/spacecraft] [--samples 3000]``

For the first ``--problems`` solved seeds of the dataset (``lsd generate`` folder), the reference
cost is the cheapest of the demonstration itself, two uniform FMT* runs at ``--samples`` and, with
``--model``, two ``learned:0.9`` FMT* runs at ``--samples`` (sampler seeds 0 and 1, different from the
dataset's run seeds). Prints the demonstrations' cost ratio to it: mean, median, p90 and worst.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
from demo_rounds import problem_costs as dataset_costs  # the same folder of benchmarks/

import lsd_envs  # noqa: F401
from planners import FMTStar
from wrappers.samplers import make_sampler


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--problems", type=int, default=20)
    parser.add_argument("--samples", type=int, default=3000)
    parser.add_argument("--model", default=None)
    args = parser.parse_args()
    costs = dataset_costs(args.data)
    seeds = [s for s in sorted(costs) if np.isfinite(costs[s])][: args.problems]
    ratios = []
    for seed in seeds:
        env = gym.make(args.env)
        env.reset(seed=seed)
        base = env.unwrapped
        best = costs[seed]
        specs = ["uniform"] + (["learned:0.9"] if args.model else [])
        for spec in specs:
            for run in (0, 1):
                sampler = make_sampler(spec, base.problem, seed=run, model=args.model,
                                       conditioning=base.conditioning_vector() if args.model else None)
                result = FMTStar(base.problem, sampler, seed=run).solve(args.samples)
                if result.success:
                    best = min(best, result.cost)
        ratios.append(costs[seed] / best)
        print(f"seed {seed}: demonstration {costs[seed]:.4f}, reference {best:.4f}, ratio {ratios[-1]:.3f}", flush=True)
    r = np.array(ratios)
    print(f"\n{len(r)} problems: demonstration / reference cost mean {r.mean():.3f}, median {np.median(r):.3f}, "
          f"p90 {np.percentile(r, 90):.3f}, worst {r.max():.3f}")


if __name__ == "__main__":
    main()

"""Kinodynamic FMT* with uniform samples on the double-integrator envs (issue: kinodynamic FMT*).

For each env, seeded problems 0..P-1 and each n: success rate, mean cost (solved), median wall
time and the median time split (sampling / neighbour+cost computation / collision checks /
search), written as a markdown table.

Usage:
    python benchmarks/bench_kinodynamic.py --problems 50 --samples 250 500 1000 2000 4000 \
        --envs lsd/NarrowPassage-v0 lsd/MazeLow-v0 lsd/MazeMedium-v0 lsd/MazeHigh-v0 \
        --out benchmarks/results/kinodynamic.md
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np


def machine() -> str:
    try:
        cpu = [line.split(":", 1)[1].strip() for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()
               if line.startswith("Model name")][0]
    except Exception:  # noqa: BLE001  # pragma: no cover
        cpu = platform.processor()
    import os

    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["lsd/NarrowPassage-v0", "lsd/MazeLow-v0", "lsd/MazeMedium-v0",
                                                      "lsd/MazeHigh-v0"])
    parser.add_argument("--problems", type=int, default=50)
    parser.add_argument("--samples", type=int, nargs="+", default=[250, 500, 1000, 2000, 4000])
    parser.add_argument("--out", default="benchmarks/results/kinodynamic.md")
    parser.add_argument("--json", default=None, help="also write the raw rows here")
    args = parser.parse_args(argv)

    import gymnasium as gym
    from tqdm import tqdm

    import lsd_envs  # noqa: F401
    from planners.fmt import FMTStar

    rows = []
    for env_id in args.envs:
        env = gym.make(env_id)
        env.reset(seed=10_000)
        FMTStar(env.unwrapped.problem, seed=0).solve(n_samples=200)  # compile / load kernels
        for n in args.samples:
            for seed in tqdm(range(args.problems), desc=f"{env_id} n={n}", leave=False):
                env.reset(seed=seed)
                r = FMTStar(env.unwrapped.problem, seed=seed).solve(n_samples=n)
                split = r.info["time_split"]
                rows.append({"env": env_id, "n": n, "seed": seed, "success": r.success,
                             "cost": r.cost if r.success else None, "time_s": r.time_s,
                             "radius": r.info["radius"], "edges": r.info["n_edges"], **split})
    lines = [f"Machine: {machine()}", "", f"Command: `python {' '.join(sys.argv)}`", "",
             "| env | n | success | mean cost (solved) | median time (s) | sampling | neighbours + costs | collision | "
             "search | mean out-degree |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for env_id in args.envs:
        for n in args.samples:
            rs = [r for r in rows if r["env"] == env_id and r["n"] == n]
            costs = [r["cost"] for r in rs if r["success"]]
            med = lambda k, rs=rs: float(np.median([r[k] for r in rs]))  # noqa: E731
            lines.append(f"| {env_id} | {n} | {np.mean([r['success'] for r in rs]):.2f} | "
                         f"{np.mean(costs) if costs else float('nan'):.3f} | {med('time_s'):.3f} | {med('sampling_s'):.3f} | "
                         f"{med('neighbors_s'):.3f} | {med('collision_s'):.3f} | {med('search_s'):.3f} | "
                         f"{np.mean([r['edges'] for r in rs]) / (n + 2):.1f} |")
    text = "\n".join(lines) + "\n"
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    if args.json:
        Path(args.json).write_text(json.dumps(rows))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

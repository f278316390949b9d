"""Normalised demonstration cost of each round of iterative retraining, problem by problem.

Run: ``python benchmarks/demo_rounds.py DATASET_DIR [DATASET_DIR ...]`` (``lsd generate`` folders of the
same env, one per round, over the same seeds). For every seed that every round solved, each round's
demonstration cost is divided by the cheapest any round found for that seed; prints one row per round
(mean, median, p90 of that ratio, and how many problems it solved).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def problem_costs(folder: Path) -> dict[int, float]:
    """seed -> the dataset's best cost for it (inf when unsolved), from every shard of ``folder``."""
    out: dict[int, float] = {}
    for shard in sorted(folder.glob("shard-*.npz")):
        with np.load(shard, allow_pickle=False) as data:
            out.update(zip(data["seeds"].tolist(), data["problem_cost"].tolist()))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("datasets", nargs="+", type=Path)
    args = parser.parse_args()
    costs = [problem_costs(d) for d in args.datasets]
    seeds = sorted(set.intersection(*(set(c) for c in costs)))
    table = np.array([[c[s] for s in seeds] for c in costs])     # (rounds, seeds)
    common = np.all(np.isfinite(table), axis=0)
    ratio = table[:, common] / table[:, common].min(axis=0)
    print(f"{common.sum()} of {len(seeds)} seeds solved by every round")
    print("| round | dataset | solved | mean | median | p90 |")
    print("|---|---|---:|---:|---:|---:|")
    for r, (folder, row) in enumerate(zip(args.datasets, ratio)):
        solved = int(np.isfinite(table[r]).sum())
        print(f"| {r} | `{folder}` | {solved} / {len(seeds)} | {row.mean():.3f} | {np.median(row):.3f} | "
              f"{np.quantile(row, 0.9):.3f} |")


if __name__ == "__main__":
    main()

"""FMT* speed alone: median wall time and time split on the seeded Geometric2D/3D problems.

Usage:
    python benchmarks/bench_fmt_speed.py --problems 20 --samples 500 2000 4000
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=20)
    parser.add_argument("--samples", type=int, nargs="+", default=[500, 2000, 4000])
    parser.add_argument("--dims", type=int, nargs="+", default=[2, 3])
    args = parser.parse_args(argv)

    from lsd_envs.worlds import random_box_world
    from planners.fmt import FMTStar

    FMTStar(random_box_world(2, 0).to_problem()).solve(n_samples=100)  # load compiled kernels
    print(f"load average {os.getloadavg()[0]:.2f}")
    print("| d | n | success | median ms | neighbours ms | search (incl. edge checks) ms | sampling ms | mean cost |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for d in args.dims:
        for n in args.samples:
            times, costs, splits, ok = [], [], [], 0
            for s in range(args.problems):
                r = FMTStar(random_box_world(d, np.random.default_rng(s)).to_problem(), seed=s).solve(n_samples=n)
                times.append(r.time_s)
                splits.append(r.info["time_split"])
                ok += r.success
                if r.success:
                    costs.append(r.cost)
            med = lambda k, splits=splits: 1e3 * float(np.median([x[k] for x in splits]))  # noqa: E731
            print(f"| {d} | {n} | {ok}/{args.problems} | {1e3 * np.median(times):.1f} | {med('neighbors_s'):.1f} | "
                  f"{med('search_s'):.1f} | {med('sampling_s'):.1f} | {np.mean(costs):.4f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

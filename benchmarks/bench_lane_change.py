"""Speed on lsd/LaneChange-v0: the joint triple integrator's pair costs, and FMT* at N = 1000 and 2000.

Run: ``OMP_NUM_THREADS=1 nice -n 10 .venv-test/bin/python benchmarks/bench_lane_change.py [--problems 5]
[--pairs 200000] [--model lsd/models/lane_change]``

1. Pair costs per second: ``TripleIntegrator.costs`` (the exact free-final-time 2PBVP, T* the best root of
   the sextic) on batches of ``--pairs`` pairs of one problem's states, kernels compiled first: pairs of
   uniform states of the box, and pairs of a uniform state and a state near it (positions within 10 m,
   velocities within 1 m/s, accelerations within 0.5 m/s²: the pairs a neighbour graph asks for); per wall
   second and per CPU second of the process (``time.process_time``: less sensitive to a shared machine).
2. FMT* (seed 0) on held-out problems (seeds 100000+) at N = 1000 and 2000 with uniform samples and, when
   ``--model`` is given, ``learned:0.5``: solved, median ``time_s`` and CPU time (kernels and the decoder warmed first by a
   solve at N = 100), and the shares of the total in sampling, the neighbour graph, the motion checks and the
   rest of the search (FMT*'s own ``info["time_split"]``).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import gymnasium as gym
import numpy as np

import lsd_envs  # noqa: F401
from planners import FMTStar
from wrappers.samplers import make_sampler

ENV_ID = "lsd/LaneChange-v0"
#: the parts of FMT*'s own ``time_split``: sampling, the neighbour graph, motion checks, the rest of the search
PARTS = ("sampling", "neighbors", "collision", "search")


def _env():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(ENV_ID)


def pair_costs_per_second(pairs: int, repeats: int = 3) -> dict:
    env = _env()
    env.reset(seed=100_000)
    problem = env.unwrapped.problem
    connection = problem.connection
    connection.warm_up()
    rng = np.random.default_rng(0)
    a = problem.space.sample_uniform(pairs, rng)
    far = problem.space.sample_uniform(pairs, rng)
    scale = np.r_[np.full(4, 10.0), np.full(4, 1.0), np.full(4, 0.5)]
    near = np.clip(a + rng.uniform(-1, 1, a.shape) * scale, problem.space.low, problem.space.high)
    connection.costs(a[:1000], far[:1000])
    out = {}
    for name, b in (("uniform pairs", far), ("near pairs", near)):
        rates, cpu = [], []
        for _ in range(repeats):
            t, c = time.perf_counter(), time.process_time()
            cost = connection.costs(a, b)
            rates.append(pairs / (time.perf_counter() - t))
            cpu.append(pairs / max(time.process_time() - c, 1e-9))
        out[name] = (statistics.median(rates), statistics.median(cpu), float(np.mean(np.isfinite(cost))))
    return out


def fmt_rows(problems: int, n: int, spec: str, model) -> dict:
    rows = []
    for i in range(problems):
        env = _env()
        env.reset(seed=100_000 + i)
        base = env.unwrapped
        problem = base.problem
        sampler = make_sampler(spec, problem, seed=0, model=model,
                               conditioning=base.conditioning_vector() if model else None)
        planner = FMTStar(problem, sampler, seed=0)
        planner.warm_up()
        planner.solve(100)                      # warm every kernel and the decoder
        c = time.process_time()
        result = planner.solve(n)
        cpu = time.process_time() - c
        split = result.info.get("time_split", {})
        rows.append({"time_s": result.time_s, "cpu_s": cpu, "success": result.success,
                     **{k: split.get(f"{k}_s", 0.0) for k in PARTS}})
    total = sum(r["time_s"] for r in rows)
    return {"median_s": statistics.median(r["time_s"] for r in rows),
            "median_cpu_s": statistics.median(r["cpu_s"] for r in rows), "solved": sum(r["success"] for r in rows),
            "problems": problems, **{k: sum(r[k] for r in rows) / total for k in PARTS}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=5, help="held-out problems for FMT* (0: pair costs only)")
    parser.add_argument("--pairs", type=int, default=200_000)
    parser.add_argument("--samples", default="1000,2000")
    parser.add_argument("--model", default=None, help="a model folder: also time learned:0.5")
    args = parser.parse_args()
    for name, (rate, cpu, finite) in pair_costs_per_second(args.pairs).items():
        print(f"pair costs, {name}: {rate:,.0f} pairs/s wall, {cpu:,.0f} per CPU second ({finite:.1%} finite)")
    if args.problems <= 0:  # the pair costs only
        return
    specs = ["uniform"] + (["learned:0.5"] if args.model else [])
    print("\n| sampler | N | solved | median time (s) | median CPU (s) | sampling | neighbours | motion checks | rest of search |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for spec in specs:
        for n in (int(v) for v in args.samples.split(",")):
            r = fmt_rows(args.problems, n, spec, args.model)
            print(f"| {spec} | {n} | {r['solved']}/{r['problems']} | {r['median_s']:.2f} | {r['median_cpu_s']:.2f} | "
                  + " | ".join(f"{r[k]:.0%}" for k in PARTS) + " |")


if __name__ == "__main__":
    main()

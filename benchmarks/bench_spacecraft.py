"""Speed on lsd/Spacecraft-v0: validity throughput, and FMT* at n = 2000 with the share of each part of a solve.

Run: ``nice -n 10 .venv-test/bin/python benchmarks/bench_spacecraft.py [--problems 10] [--states 200000]``

1. States checked per second: the compiled validity (:mod:`lsd_envs._arms_kernel`)
   against the numpy reference (:meth:`lsd_envs.arms.ArmsValidity.reference`); the two must agree.
2. FMT* at n = 2000 (seed 0) on held-out problems (seeds 100000+), with uniform samples
   and, when ``--model`` is given, ``learned:0.5``: median ``time_s`` (compilation excluded,
   kernels warmed first), and the share of it spent in the neighbour graph
   (``connection.neighbor_graph``), motion checks (``problem.check_motions``) and sampling
   (``sampler.sample``), timed by wrapping those methods of the solve's own objects.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import lsd_envs  # noqa: F401
from planners import FMTStar
from wrappers.samplers import make_sampler


def states_per_second(n_states: int, seeds=(0, 1, 2)) -> dict:
    fast, ref = [], []
    for seed in seeds:
        env = gym.make("lsd/Spacecraft-v0")
        env.reset(seed=seed)
        validity = env.unwrapped.problem.validity
        validity.warm_up()
        x = env.unwrapped.problem.space.sample_uniform(n_states, np.random.default_rng(seed))
        t = time.perf_counter()
        a = validity(x)
        fast.append(n_states / (time.perf_counter() - t))
        m = min(n_states, 50_000)
        t = time.perf_counter()
        b = validity.reference(x[:m])
        ref.append(m / (time.perf_counter() - t))
        assert np.array_equal(a[:m], b), "the compiled validity and the numpy reference disagree"
    return {"kernel": statistics.median(fast), "numpy": statistics.median(ref)}


class _Timer:
    """Wraps ``obj.name`` to add its wall time to ``self.seconds``."""

    def __init__(self, obj, name: str):
        self.seconds = 0.0
        inner = getattr(obj, name)

        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t

        setattr(obj, name, timed)


def fmt_breakdown(problems: int, n: int, sampler_spec: str, model) -> dict:
    rows = []
    for i in range(problems):
        env = gym.make("lsd/Spacecraft-v0")
        env.reset(seed=100_000 + i)
        base = env.unwrapped
        problem = base.problem
        sampler = make_sampler(sampler_spec, problem, seed=0, model=model,
                               conditioning=base.conditioning_vector() if model else None)
        planner = FMTStar(problem, sampler, seed=0)
        planner.warm_up()
        planner.solve(100)                       # warm every kernel and the decoder
        timers = {"neighbours": _Timer(problem.connection, "neighbor_graph"),
                  "motion checks": _Timer(problem, "check_motions"), "sampling": _Timer(sampler, "sample")}
        result = planner.solve(n)
        rows.append({"time_s": result.time_s, "success": result.success, "cost": result.cost,
                     **{k: t.seconds for k, t in timers.items()}})
    total = sum(r["time_s"] for r in rows)
    return {"median_ms": 1e3 * statistics.median(r["time_s"] for r in rows),
            "solved": sum(r["success"] for r in rows), "problems": problems,
            **{f"{k} share": sum(r[k] for r in rows) / total for k in ("neighbours", "motion checks", "sampling")}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=10)
    parser.add_argument("--states", type=int, default=200_000)
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--model", default=None, help="a model folder: also time learned:0.5")
    args = parser.parse_args()
    rates = states_per_second(args.states)
    print(f"validity: compiled {rates['kernel']:,.0f} states/s, numpy reference {rates['numpy']:,.0f} states/s "
          f"({rates['kernel'] / rates['numpy']:.0f}x)")
    specs = ["uniform"] + (["learned:0.5"] if args.model else [])
    print("\n| sampler | N | solved | median time (ms) | neighbours | motion checks | sampling |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for spec in specs:
        r = fmt_breakdown(args.problems, args.samples, spec, args.model)
        print(f"| {spec} | {args.samples} | {r['solved']}/{r['problems']} | {r['median_ms']:.0f} | "
              f"{r['neighbours share']:.0%} | {r['motion checks share']:.0%} | {r['sampling share']:.0%} |")


if __name__ == "__main__":
    main()

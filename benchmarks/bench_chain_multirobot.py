"""Speed of the chain's batched FCL validity and of FMT* on lsd/Chain8-v0 and lsd/MultiRobot3-v0.

Run: ``nice -n 10 .venv-test/bin/python benchmarks/bench_chain_multirobot.py [--problems 5] [--states 20000]``

1. States checked per second on the chain (box collisions of the 8 link capsules,
   the part FCL does): the batched path (:class:`lsd_envs.collision.FCLCapsuleWorld`,
   slab broad phase, then FCL's narrow phase) against a plain per-state python-fcl
   loop (forward kinematics of one state, its 8 capsules placed and collided against
   FCL's broad-phase manager, :meth:`lsd_envs.collision.FCLBoxWorld.is_valid_robot`);
   the results must agree. Also the full validity (workspace, self-collision, boxes):
   the compiled kernel (:mod:`lsd_envs._chain_kernel`) against the reference check
   (numpy kinematics and distances, python-fcl), which must agree.
2. FMT* at n = 2000 (uniform samples, seed 0) on the first ``--problems`` seeds of
   each env: median time (``time_s``), success and cost.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import lsd_envs  # noqa: F401
from lsd_envs.collision import FCLBoxWorld
from planners import FMTStar


def chain_states_per_second(n_states: int, seeds=(0, 1, 2)) -> dict:
    rows = {"batched": [], "loop": [], "full": [], "reference": []}
    for seed in seeds:
        env = gym.make("lsd/Chain8-v0")
        env.reset(seed=seed)
        problem = env.unwrapped.problem
        validity = problem.validity
        chain, capsules = validity.chain, validity.fcl
        q = problem.space.sample_uniform(n_states, np.random.default_rng(seed))
        pos = chain.forward(q)
        t = time.perf_counter()
        batched = capsules.capsules_free(pos[:, :-1].reshape(-1, 3), pos[:, 1:].reshape(-1, 3))
        batched = batched.reshape(n_states, chain.dof).all(axis=1)
        rows["batched"].append(n_states / (time.perf_counter() - t))
        world = FCLBoxWorld(capsules.lo, capsules.hi)
        m = min(n_states, 4000)

        def place(state, chain=chain, capsules=capsules):
            p = chain.forward(state[None])[0]
            return capsules.place(p[:-1], p[1:])

        t = time.perf_counter()
        loop = world.is_valid_robot(q[:m], place)
        rows["loop"].append(m / (time.perf_counter() - t))
        assert np.array_equal(loop, batched[:m]), "the batched check and the per-state loop disagree"
        validity.warm_up()
        t = time.perf_counter()
        fast = validity(q)
        rows["full"].append(n_states / (time.perf_counter() - t))
        t = time.perf_counter()
        ref = validity.reference(q)
        rows["reference"].append(n_states / (time.perf_counter() - t))
        assert np.array_equal(fast, ref), "the compiled validity and the reference check disagree"
    return {k: statistics.median(v) for k, v in rows.items()}


def fmt_times(env_id: str, problems: int, n: int = 2000) -> dict:
    times, costs, solved = [], [], 0
    for seed in range(problems):
        env = gym.make(env_id)
        env.reset(seed=seed)
        result = FMTStar(env.unwrapped.problem, seed=0).solve(n_samples=n)
        times.append(result.time_s)
        solved += result.success
        if result.success:
            costs.append(result.cost)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times), "solved": solved,
            "problems": problems, "mean_cost": float(np.mean(costs)) if costs else float("nan")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=5)
    parser.add_argument("--states", type=int, default=20000)
    args = parser.parse_args()
    rates = chain_states_per_second(args.states)
    print(f"chain box checks: batched FCL {rates['batched']:.0f} states/s, per-state python-fcl loop "
          f"{rates['loop']:.0f} states/s ({rates['batched'] / rates['loop']:.1f}x); full validity: compiled "
          f"{rates['full']:.0f} states/s, reference (numpy + FCL) {rates['reference']:.0f} states/s")
    for env_id in ("lsd/MultiRobot3-v0", "lsd/Chain8-v0"):
        r = fmt_times(env_id, args.problems)
        print(f"{env_id} FMT* n=2000: median {r['median_s']:.3f} s (min {r['min_s']:.3f}, max {r['max_s']:.3f}), "
              f"solved {r['solved']}/{r['problems']}, mean cost {r['mean_cost']:.3f}")


if __name__ == "__main__":
    main()

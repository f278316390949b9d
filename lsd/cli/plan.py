"""Solve a problem file with FMT*, PRM*, RRT* or BIT*; print a summary or one JSON object."""

from __future__ import annotations

import argparse
import json

import numpy as np

from lsd.cli.common import add_max_memory, apply_max_memory, seed_arg
from lsd.outputs import check_output_file
from lsd_envs.render import save_problem_plot
from lsd_envs.worlds.problem_io import load_planning_problem
from planners.errors import InvalidInput
from planners.registry import PLANNERS, planner_class
from wrappers.samplers import SamplerSpec, make_sampler

FLAGS = {"n_samples": "--samples"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--problem", required=True, help="problem JSON file (box-world schema, see README)")
    parser.add_argument("--planner", default="fmt", choices=sorted(PLANNERS), help="planner (default fmt)")
    parser.add_argument("--samples", type=int, default=1000, help="number of samples N (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="sampler seed S (default 0)")
    parser.add_argument("--sampler", default="uniform", help="sampler: uniform (default) or hybrid")
    parser.add_argument("--time-limit", type=float, default=None, help="stop after this many seconds")
    parser.add_argument("--json", action="store_true", help="print exactly one JSON object")
    parser.add_argument("--plot", metavar="OUT.png", help="draw samples, tree and path to this file")
    add_max_memory(parser)


def run(args) -> int:
    apply_max_memory(args.max_memory)
    seed = seed_arg(str(args.seed))
    if args.samples < 1:
        raise InvalidInput("--samples", "an integer >= 1", args.samples)
    plot = check_output_file(args.plot, "--plot", plot=True) if args.plot else None
    problem = load_planning_problem(args.problem)
    cls = planner_class(args.planner)
    spec = SamplerSpec.parse(args.sampler)
    if spec.learned:
        raise InvalidInput("--sampler", "uniform or hybrid (learned samplers: lsd evaluate --model)", args.sampler)
    sampler = make_sampler(spec, problem, seed=seed)
    planner = cls(problem, sampler, seed=seed)
    result = planner.solve(n_samples=args.samples, time_limit=args.time_limit)
    if args.plot:
        nodes, parent = result.info.get("nodes"), result.info.get("parent")
        tree = None
        if nodes is not None and parent is not None:
            child = np.flatnonzero(np.asarray(parent) >= 0)
            tree = np.stack([nodes[parent[child]], nodes[child]], axis=1)
        title = f"{args.planner} N={args.samples}: " + (f"cost {result.cost:.3f}" if result.success else result.status.value)
        save_problem_plot(problem, plot, samples=nodes, path=result.path, tree=tree, title=title)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        line = f"{result.status.value}: cost {result.cost:.4f}" if result.success else result.status.value
        print(f"{line}  ({result.n_samples} samples, {result.collision_checks} checks, {result.time_s * 1e3:.1f} ms)")
    return 0

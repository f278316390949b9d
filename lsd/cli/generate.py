"""Make a demonstration dataset: near-optimal solutions of M seeded problems, K states along each.

    lsd generate --env lsd/Geometric2D-v0 --problems 2000 --out data/geo2d

solves the problems of seeds 0..1999 (best of 3 FMT* runs at N = 4000 each),
writes compressed ``.npz`` shards of 100 problems and ``manifest.json`` to the
folder, and resumes where it stopped when run again with the same settings
(Ctrl-C stops it cleanly). See :mod:`lsd.demonstrations` for the recipe and
:mod:`lsd.dataset_format` for the files.

    lsd generate --env lsd/LaneChange-v0 --source drivers --problems 5000 --out data/lane_change

drives the lane-change problems with the scripted drivers of :mod:`lsd.drivers`
instead (accepted episodes are the solved problems).

    lsd generate --env lsd/LaneChange-v0 --source highd --highd-dir ~/highD/data --out ~/lsd-data/highd

reads the user's own highD copy with :mod:`lsd.highd` (every accepted pair, or the first
``--problems M``); highD's licence forbids redistribution, so the folder may not lie in a package.
"""

from __future__ import annotations

import argparse
import os
import time

from lsd.cli.common import add_max_memory, add_planner_option, apply_max_memory, json_object, planner_options
from lsd.demonstrations import DEFAULT_RUNS, DEFAULT_SAMPLES, DEFAULT_STATES, PHASES
from lsd.generate import DEFAULT_SHARD_SIZE, SOURCES, GenerateConfig, run_generate
from planners.errors import InvalidInput
from planners.registry import PLANNERS

#: GenerateConfig parameter -> flag, where the names differ
FLAGS = {"env_id": "--env", "n_problems": "--problems", "n_samples": "--samples", "store_paths": "--no-paths",
         "env_kwargs": "--env-kwargs", "planner_kwargs": "--planner-option", "highd_dir": "--highd-dir"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, help="environment id (see `lsd envs`)")
    parser.add_argument("--problems", type=int, default=None, metavar="M",
                        help="number of problems M (required, except with --source highd: at most M pairs)")
    parser.add_argument("--out", required=True, metavar="DIR", help="dataset folder (created; resumed if it exists)")
    parser.add_argument("--source", default=SOURCES[0], choices=SOURCES,
                        help="planner (default: plan each problem), drivers (lane-change envs: the scripted "
                             "IDM/MOBIL drivers of lsd.drivers; no planner options) or highd (lane-change envs: "
                             "your own highD copy, --highd-dir)")
    parser.add_argument("--highd-dir", default=None, metavar="DIR",
                        help="the highD folder (NN_tracks.csv, NN_tracksMeta.csv, NN_recordingMeta.csv) for "
                             "--source highd; what it gives must not be redistributed")
    parser.add_argument("--planner", default="fmt", choices=sorted(PLANNERS), help="planner (default fmt)")
    add_planner_option(parser)
    parser.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, metavar="N",
                        help=f"planner samples per run (default {DEFAULT_SAMPLES})")
    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS, metavar="R",
                        help=f"runs per problem, the cheapest kept (default {DEFAULT_RUNS})")
    parser.add_argument("--first-seed", type=int, default=0, metavar="S", help="first problem seed (default 0)")
    parser.add_argument("--states-per-problem", type=int, default=None, metavar="K",
                        help=f"states stored per solved problem (default {DEFAULT_STATES}; with --phases spread, "
                             "--dependent: one set)")
    parser.add_argument("--dependent", type=int, default=1, metavar="K",
                        help="states per dependent sample set (lsd train --dependent K), recorded in the manifest")
    parser.add_argument("--phases", default=PHASES[0], choices=PHASES,
                        help="where states lie along a plan: even (default; ends included), spread (sets of "
                             "--dependent states at (2i+1)/(2K), e.g. 1/6, 1/2, 5/6 for K = 3) or bottleneck "
                             "(bottleneck targets: the K least-clearance of 4K even candidates)")
    parser.add_argument("--shard-size", type=int, default=DEFAULT_SHARD_SIZE,
                        help=f"problems per shard (default {DEFAULT_SHARD_SIZE})")
    parser.add_argument("--env-kwargs", default="{}", metavar="JSON", help="keyword arguments for gym.make, as JSON")
    parser.add_argument("--no-paths", action="store_true", help="do not keep the solution waypoints")
    parser.add_argument("--sampler", default="uniform", metavar="SPEC",
                        help="the planner's sampler: uniform (default), hybrid, or learned:λ with --model "
                             "(bootstrapped demonstrations from an earlier model's λ-mixture)")
    parser.add_argument("--model", metavar="MODEL_DIR", help="model folder for a learned --sampler")
    backend = parser.add_mutually_exclusive_group()
    backend.add_argument("--workers", type=int, default=None, metavar="W",
                         help=f"local worker processes (default: all {os.cpu_count()} cores)")
    backend.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask distributed scheduler instead")
    parser.add_argument("--overwrite", action="store_true", help="replace a dataset made with other settings")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_max_memory(parser)


def _states(args) -> int:
    """--states-per-problem, or its default: one set of --dependent states with spread phases, else 50."""
    if args.states_per_problem is not None:
        return args.states_per_problem
    return args.dependent if args.phases == "spread" else DEFAULT_STATES


def run(args) -> int:
    apply_max_memory(args.max_memory)
    if args.problems is None and args.source != "highd":
        raise InvalidInput("n_problems", "a number of problems M (required unless --source highd)", None)
    config = GenerateConfig(
        args.out, args.env, args.problems, first_seed=args.first_seed, planner=args.planner,
        n_samples=args.samples, runs=args.runs, states_per_problem=_states(args),
        shard_size=args.shard_size, env_kwargs=json_object(args.env_kwargs, "--env-kwargs"),
        store_paths=not args.no_paths, workers=None if args.scheduler else args.workers, scheduler=args.scheduler,
        overwrite=args.overwrite, sampler=args.sampler, model=args.model,
        planner_kwargs=planner_options(args.planner_option), dependent=args.dependent, phases=args.phases,
        source=args.source, highd_dir=args.highd_dir)
    t0 = time.perf_counter()
    manifest = run_generate(config, progress=not args.no_progress)
    c = manifest["counts"]
    print(f"{args.out}: {c['problems_done']} problems ({c['solved']} solved, {c['unsolved']} unsolved), "
          f"{c['rows']} rows in {c['shards_done']} shards ({time.perf_counter() - t0:.1f} s)")
    return 0

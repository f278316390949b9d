"""Run one of the paper's experiments: its evaluations, figures and claims table (``lsd experiment list``)."""

from __future__ import annotations

import argparse

from lsd.experiments import EXPERIMENTS, run_experiment, write_index
from planners.errors import InvalidInput


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", metavar="NAME",
                        help=f"an experiment ({', '.join(EXPERIMENTS)}), 'list', or 'index' (gather the claims "
                             "tables found under --out into --out/README.md)")
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (results.csv, figures, claims.md)")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: few problems and budgets, the same code path (not a measurement)")
    parser.add_argument("--workers", type=int, default=1, help="parallel worker processes (default 1)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--overwrite", action="store_true",
                        help="discard the runs' finished work in --out and start again (e.g. after retraining a model)")


def run(args) -> int:
    if args.name == "list":
        width = max(len(name) for name in EXPERIMENTS)
        for name, experiment in EXPERIMENTS.items():
            print(f"{name:<{width}}  {experiment.figure}: {experiment.summary}")
        return 0
    if args.name not in EXPERIMENTS and args.name != "index":
        raise InvalidInput("NAME", f"one of {list(EXPERIMENTS)}, 'list' or 'index'", args.name)
    if args.out is None:
        raise InvalidInput("--out", "an output folder", None)
    if args.name == "index":
        print(f"wrote {write_index(args.out, EXPERIMENTS.values())}")
        return 0
    report = run_experiment(EXPERIMENTS[args.name], args.out, quick=args.quick, workers=args.workers,
                            progress=not args.quiet, overwrite=args.overwrite)
    for claim, figure, verdict in report["claims"]:
        print(f"- {claim}\n    {figure}\n    -> {'holds' if verdict else 'does not hold' if verdict is False else 'undecided'}")
    print(f"wrote {args.out}/results.csv, {args.out}/claims.md and {len(report['figures'])} figures")
    return 0

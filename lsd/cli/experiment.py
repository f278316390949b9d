"""Run one of the paper's experiments: its evaluations, figures and claims table (``lsd experiment list``).

``--env-version v1`` runs it on the non-trivial ``-v1`` ids of its envs (results beside v0's, e.g.
``--out docs/experiments/NAME/v1``); ``--claims-only`` re-measures the claims of the ``results.csv``
already in ``--out`` without running anything.
"""

from __future__ import annotations

import argparse

from lsd.experiments import EXPERIMENTS, run_experiment, write_index
from lsd.experiments.base import ENV_VERSIONS, VERDICTS, for_version, unregistered_envs
from lsd.shipped import REFUSED_ON
from planners.errors import InvalidInput


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", metavar="NAME",
                        help=f"an experiment ({', '.join(EXPERIMENTS)}), 'list', or 'index' (gather the claims "
                             "tables found under --out, v0 and v1, into --out/README.md)")
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (results.csv, figures, claims.md)")
    parser.add_argument("--env-version", default=ENV_VERSIONS[0], metavar="V",
                        help=f"the env ids to run on: {' or '.join(ENV_VERSIONS)} (default {ENV_VERSIONS[0]}; v1: the "
                             "non-trivial -v1 problem families, with MODEL_v1 models where they ship)")
    parser.add_argument("--claims-only", action="store_true",
                        help="run nothing: re-measure the claims of the results.csv in --out and write claims.md")
    parser.add_argument("--rl-only", action="store_true",
                        help="roll out the RL arm alone (the shipped policy and controller:straight) on the problems "
                             "of the results.csv in --out, put its rows in that file (the planner rows kept as they "
                             "are) and write claims.md")
    parser.add_argument("--references", default=None, metavar="DIR",
                        help="a folder of `lsd reference` files (NAME.json for each env lsd/NAME): normalize every "
                             "run by its env's independent reference costs instead of the best any run found")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: few problems and budgets, the same code path (not a measurement)")
    parser.add_argument("--workers", type=int, default=1, help="parallel worker processes (default 1)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--overwrite", action="store_true",
                        help="discard the runs' finished work in --out and start again (e.g. after retraining a model)")


def _list() -> None:
    width = max(len(name) for name in EXPERIMENTS)
    for name, experiment in EXPERIMENTS.items():
        print(f"{name:<{width}}  {experiment.figure}: {experiment.summary}")
        for version in ENV_VERSIONS[1:]:
            versioned = for_version(experiment, version)
            missing = unregistered_envs(versioned)
            refused = {run.model: REFUSED_ON.get(version, {})[run.model] for run in versioned.runs
                       if run.model in REFUSED_ON.get(version, {})}
            state = f"not yet: {', '.join(missing)} not registered" if missing else "ids registered (models checked when run)"
            if refused and not missing:
                state = "not yet: models refused: " + "; ".join(f"{m} {why}" for m, why in refused.items())
            print(f"{'':<{width}}  --env-version {version}: {state}")


def run(args) -> int:
    if args.name == "list":
        _list()
        return 0
    if args.name not in EXPERIMENTS and args.name != "index":
        raise InvalidInput("NAME", f"one of {list(EXPERIMENTS)}, 'list' or 'index'", args.name)
    if args.env_version not in ENV_VERSIONS:
        raise InvalidInput("--env-version", f"one of {list(ENV_VERSIONS)}", args.env_version)
    if args.out is None:
        raise InvalidInput("--out", "an output folder", None)
    if args.name == "index":
        print(f"wrote {write_index(args.out, EXPERIMENTS.values())}")
        return 0
    experiment = for_version(EXPERIMENTS[args.name], args.env_version)
    report = run_experiment(experiment, args.out, quick=args.quick, workers=args.workers, progress=not args.quiet,
                            overwrite=args.overwrite, claims_only=args.claims_only, references=args.references,
                            rl_only=args.rl_only)
    for claim, figure, verdict in report["claims"]:
        print(f"- {claim}\n    {figure}\n    -> {VERDICTS[verdict]}")
    if args.claims_only or args.rl_only:
        print(f"wrote {args.out}/{'results.csv, ' if args.rl_only else ''}claims.md")
    else:
        print(f"wrote {args.out}/results.csv, {args.out}/claims.md and {len(report['figures'])} figures")
    return 0

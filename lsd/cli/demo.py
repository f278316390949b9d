"""The main demo: shipped learned samplers against uniform sampling on fresh problems.

Writes per-env results.csv, summary.md and convergence.png, a summary.md with
both tables and learned_samples.png under --out (see :mod:`lsd.demo`).
"""

from __future__ import annotations

import argparse

from lsd.cli.common import int_list, names_list
from lsd.demo import run_demo
from lsd.shipped import SHIPPED, shipped_models_dir

FLAGS = {"name": "--envs", "names": "--envs", "budgets": "--samples"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="demo", help="output folder (default demo/)")
    parser.add_argument("--models", default=None, help=f"folder of shipped models (default {shipped_models_dir()})")
    parser.add_argument("--problems", type=int, default=20, help="problems per env (default 20)")
    parser.add_argument("--samples", default="50,100,200,500,1000", help="sample budgets (default 50,100,200,500,1000)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--envs", default=",".join(SHIPPED), help=f"which shipped models (default {','.join(SHIPPED)})")
    parser.add_argument("--quiet", action="store_true")


def run(args) -> int:
    text = run_demo(args.out, models=args.models, names=names_list(args.envs, "--envs"), problems=args.problems,
                    budgets=int_list(args.samples, "--samples"), workers=args.workers, progress=not args.quiet)
    print(text)
    print(f"wrote {args.out}/summary.md, {args.out}/learned_samples.png and per-env results")
    return 0

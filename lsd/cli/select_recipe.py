"""Choose β and the latent size by validation planning performance (within-5% at N = 200), not by loss.

    lsd select --env lsd/Geometric2D-v0 --data data/geo2d --out select/geo2d --steps 20000

trains one model per (β, latent size) of ``--betas`` x ``--latents`` (default 1e-3,4e-3,1e-2 x 3,6,8) with the
other training options shared (as ``lsd train``), plans ``--problems`` validation problems from
``--validation-seeds`` (default 50 from 50000; seeds 100000+ are the held-out problems and are refused) with
each model's ``learned:0.5`` mixture and with uniform at N = ``--budget`` (FMT*), and scores each model by the
share of problems within 5% of uniform's cost at ``--large-budget`` (or of ``--reference FILE``,
made by ``lsd reference``). Writes ``OUT/selection.json`` (every candidate's within-5% fraction, solved
fraction and held-out loss, the chosen one and why) and ``OUT/chosen`` (a copy of the chosen model folder).
Finished candidates and evaluated problems are kept: the same command resumes (see :mod:`lsd.recipe_selection`).
"""

from __future__ import annotations

import argparse

from lsd.cli.common import (
    add_max_memory,
    add_planner_option,
    apply_max_memory,
    float_list,
    int_list,
    json_object,
    planner_options,
)
from planners.registry import PLANNERS

#: SelectConfig / TrainConfig parameter -> flag, where the names differ
FLAGS = {"env_id": "--env", "validation_seed": "--validation-seeds", "num_threads": "--threads",
         "planner_kwargs": "--planner-option", "env_kwargs": "--env-kwargs", "lam": "--lambda"}


EXAMPLE = """example (a small grid on a small dataset; a few minutes on one core):
  lsd generate --env lsd/Geometric2D-v0 --problems 100 --samples 1000 --runs 1 --out data/geo2d
  lsd select --env lsd/Geometric2D-v0 --data data/geo2d --out select/geo2d --betas 1e-3,1e-2 --latents 3 \\
      --steps 2000 --hidden 64,64 --problems 10 --threads 1
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = EXAMPLE
    parser.add_argument("--env", required=True, help="environment id the datasets were made for")
    parser.add_argument("--data", required=True, nargs="+", metavar="DIR",
                        help="dataset folder(s) (lsd generate --out); several: each model on their union")
    parser.add_argument("--out", required=True, metavar="DIR", help="selection folder")
    parser.add_argument("--betas", default="1e-3,4e-3,1e-2", help="KL weights β to try (default 1e-3,4e-3,1e-2)")
    parser.add_argument("--latents", default="3,6,8", help="latent sizes to try (default 3,6,8)")
    parser.add_argument("--validation-seeds", type=int, default=50_000, metavar="S",
                        help="seed of the first validation problem (default 50000; all must be below 100000)")
    parser.add_argument("--problems", type=int, default=50, metavar="M", help="validation problems (default 50)")
    parser.add_argument("--budget", type=int, default=200, metavar="N", help="sample budget judged (default 200)")
    parser.add_argument("--large-budget", type=int, default=2000, metavar="N_REF",
                        help="uniform's budget whose cost is the reference (default 2000)")
    parser.add_argument("--reference", default=None, metavar="FILE",
                        help="reference costs of the validation problems (lsd reference) instead")
    parser.add_argument("--lambda", dest="lam", type=float, default=0.5, metavar="λ",
                        help="learned share of the judged mixture (default 0.5)")
    parser.add_argument("--planner", default="fmt", choices=sorted(PLANNERS), help="planner (default fmt)")
    add_planner_option(parser)
    parser.add_argument("--env-kwargs", default="{}", metavar="JSON", help="keyword arguments for gym.make, as JSON")
    parser.add_argument("--workers", type=int, default=1, metavar="W", help="evaluation worker processes (default 1)")
    train = parser.add_argument_group("training (as lsd train)")
    train.add_argument("--steps", type=int, default=20_000, help="Adam steps (default 20000)")
    train.add_argument("--batch-size", type=int, default=256)
    train.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate (default 1e-3)")
    train.add_argument("--hidden", default="512,512", help="hidden widths (default 512,512)")
    train.add_argument("--dropout", type=float, default=0.0)
    train.add_argument("--recon-weights", default="auto", help="per-dimension weights, or 'auto'")
    train.add_argument("--grid-cnn", action="store_true", help="encode the occupancy grid with a small CNN")
    train.add_argument("--condition", choices=("vector", "boxes"), default="vector",
                       help="the condition, as lsd train --condition (default vector; boxes: the problem's boxes "
                            "as a set in place of the occupancy grid)")
    train.add_argument("--dependent", type=int, default=1, metavar="K", help="K consecutive states per row")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--val-fraction", type=float, default=0.2)
    train.add_argument("--checkpoint-every", type=int, default=2000)
    train.add_argument("--log-every", type=int, default=500)
    train.add_argument("--early-stopping", type=int, default=None, metavar="PATIENCE")
    train.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    train.add_argument("--device", default="cpu", help="torch device (default cpu)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    add_max_memory(parser)


def run(args) -> int:
    apply_max_memory(args.max_memory)
    from lsd.recipe_selection import SELECTION_FILE, SelectConfig, run_selection  # needs torch (the learn extra)
    from wrappers.learning.config import TrainConfig

    train = TrainConfig(steps=args.steps, batch_size=args.batch_size, lr=args.lr,
                        hidden=int_list(args.hidden, "--hidden"), dropout=args.dropout, seed=args.seed,
                        val_fraction=args.val_fraction, checkpoint_every=args.checkpoint_every,
                        log_every=args.log_every, early_stopping=args.early_stopping, num_threads=args.threads,
                        device=args.device)
    recon = "auto" if args.recon_weights == "auto" else float_list(args.recon_weights, "--recon-weights")
    config = SelectConfig(
        env_id=args.env, data=args.data, out=args.out, betas=float_list(args.betas, "--betas"),
        latents=tuple(int_list(args.latents, "--latents")), train=train, dependent=args.dependent,
        recon_weights=recon, grid_cnn=args.grid_cnn, condition=args.condition, validation_seed=args.validation_seeds,
        problems=args.problems, budget=args.budget, large_budget=args.large_budget, lam=args.lam,
        reference=args.reference, planner=args.planner, planner_kwargs=planner_options(args.planner_option),
        env_kwargs=json_object(args.env_kwargs, "--env-kwargs"), workers=args.workers)
    doc = run_selection(config, progress=not args.quiet)
    for e in doc["candidates"]:
        loss = "n/a" if e["held_out_loss"] is None else f"{e['held_out_loss']:.4f}"
        print(f"{e['name']}: within 5% {e['within_5pct']:.3f}, solved {e['solved']:.3f}, held-out loss {loss}"
              + ("" if e["trained_now"] else " (kept)"))
    print(f"uniform: within 5% {doc['uniform']['within_5pct']:.3f}, solved {doc['uniform']['solved']:.3f}")
    print(f"chosen {doc['chosen']['name']}: {doc['chosen']['why']}")
    print(f"wrote {args.out}/{SELECTION_FILE} and {args.out}/chosen")
    return 0

"""Train a CVAE sampler on a demonstration dataset (made by ``lsd generate``).

    lsd train --env lsd/Geometric2D-v0 --data data/geo2d --out models/geo2d --steps 20000

writes ``model.safetensors`` + ``config.json`` to ``--out`` (load with
``wrappers.learning.model_io.load_model``), ``training.json`` (history, held-out ELBO,
timings), ``learning_curve.png`` (training and held-out reconstruction and KL) and checkpoints
under ``--out/checkpoints`` so an interrupted run resumes where it stopped (see :mod:`lsd.train`).
Whole problems are held out (the highest ``--val-fraction`` of the seeds); ``--early-stopping P``
stops once the held-out loss has not improved for ``P`` logged evaluations and keeps the best weights. ``--data A B`` trains one model
on the union of several datasets (say, rounds of iterative retraining); the held-out problems are
then the highest ``--val-fraction`` of all their seeds, with those problems' rows from every dataset.
"""

from __future__ import annotations

import argparse

from lsd.cli.common import add_max_memory, apply_max_memory, float_list, int_list

#: train_model / TrainConfig parameter -> flag, where the names differ
FLAGS = {"env_id": "--env", "num_threads": "--threads", "tensorboard_dir": "--tensorboard"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default=None,
                        help="environment id the dataset was made for (default: the one its manifest records); datasets "
                             "of other members of its env family are accepted too (the maze complexities: one "
                             "lsd/MazeMixed-v1 model)")
    parser.add_argument("--data", required=True, nargs="+", metavar="DIR",
                        help="dataset folder (lsd generate --out); several: one model on their union, the held-out "
                             "problems' rows taken from every one")
    parser.add_argument("--out", required=True, metavar="MODEL_DIR", help="model folder")
    parser.add_argument("--steps", type=int, default=20_000, help="Adam steps (default 20000; the paper ran 500k)")
    parser.add_argument("--beta", type=float, default=1e-3, help="KL weight β (default 1e-3; reference 4e-4)")
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--lr", type=float, default=1e-3,
                        help="Adam learning rate (default 1e-3: the held-out loss settles within the default "
                             "20k steps; the reference ran 1e-4 for 500k)")
    parser.add_argument("--latent-dim", type=int, default=3)
    parser.add_argument("--hidden", default="512,512", help="hidden widths (default 512,512)")
    parser.add_argument("--dropout", type=float, default=0.0)
    parser.add_argument("--recon-weights", default="auto",
                        help="per-dimension weights, or 'auto' (velocities 0.5 for dynamical systems, as the reference)")
    parser.add_argument("--grid-cnn", action="store_true", help="encode the occupancy grid with a small CNN")
    parser.add_argument("--condition", choices=("vector", "boxes"), default="vector",
                        help="the condition: the env's conditioning vector (default), or 'boxes': its occupancy grid "
                             "replaced by the problem's exact boxes as a set, encoded by a DeepSets encoder (box "
                             "worlds such as Geometric2D/3D; Chain8: its workspace cubes)")
    parser.add_argument("--dependent", type=int, default=1, metavar="K",
                        help="dependent sample sets: K consecutive states per row (default 1)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--val-fraction", type=float, default=0.2)
    parser.add_argument("--checkpoint-every", type=int, default=2000)
    parser.add_argument("--log-every", type=int, default=500)
    parser.add_argument("--early-stopping", type=int, default=None, metavar="PATIENCE",
                        help="stop once the held-out loss has not improved for PATIENCE logged evaluations (every "
                             "--log-every steps) and keep the best evaluation's weights (default: run every step)")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    parser.add_argument("--device", default="cpu",
                        help="torch device to train on: cpu (default) or cuda[:i] (refused where torch sees no GPU)")
    parser.add_argument("--tensorboard", metavar="DIR", default=None, help="write TensorBoard logs here")
    parser.add_argument("--no-progress", action="store_true")
    add_max_memory(parser)


def run(args) -> int:
    apply_max_memory(args.max_memory)
    from lsd.train import train_model  # needs torch (the learn extra)

    recon = "auto" if args.recon_weights == "auto" else float_list(args.recon_weights, "--recon-weights")
    data = args.data[0] if len(args.data) == 1 else args.data
    result = train_model(args.env, data, args.out, dependent=args.dependent, recon_weights=recon,
                         grid_cnn=args.grid_cnn, condition=args.condition, progress=not args.no_progress,
                         steps=args.steps,
                         batch_size=args.batch_size, lr=args.lr, beta=args.beta, latent_dim=args.latent_dim,
                         hidden=int_list(args.hidden, "--hidden"), dropout=args.dropout, seed=args.seed,
                         val_fraction=args.val_fraction, checkpoint_every=args.checkpoint_every,
                         log_every=args.log_every, tensorboard_dir=args.tensorboard, num_threads=args.threads,
                         device=args.device, early_stopping=args.early_stopping)
    final = result.final
    val = (f"held-out loss {final['val_loss']:.4f}, negative ELBO {final['val_nelbo']:.3f} nats" if final
           else "no held-out split")
    print(f"trained {result.steps_run} steps in {result.wall_time:.1f} s ({result.steps_per_second:.0f} steps/s); {val}")
    stop = result.early_stopping
    if stop is not None:
        ended = f"stopped at step {stop['stopped_at']}" if stop["stopped_at"] is not None else "ran every step"
        print(f"early stopping: {ended}; kept the weights of step {stop['best_step']} "
              f"(held-out loss {stop['best_val_loss']:.4f})")
    print(f"wrote {args.out}/model.safetensors and {args.out}/config.json")
    return 0

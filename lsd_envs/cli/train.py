"""Train a CVAE sampler on a demonstration dataset (made by ``lsd generate``).

    lsd train --env lsd/Geometric2D-v0 --data data/geo2d --out models/geo2d --steps 20000

writes ``model.safetensors`` + ``config.json`` to ``--out`` (load with
``wrappers.model_io.load_model``), ``training.json`` (history, held-out ELBO,
timings) and checkpoints under ``--out/checkpoints`` so an interrupted run
resumes where it stopped. Rows are held out by problem (the last
``--val-fraction`` of the dataset, which is ordered by problem).
"""

from __future__ import annotations

import argparse


def _floats(text: str, flag: str) -> tuple[float, ...]:
    from planners.errors import InvalidInput

    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InvalidInput(flag, "comma-separated numbers", text) from None


def _ints(text: str, flag: str) -> tuple[int, ...]:
    from planners.errors import InvalidInput

    try:
        return tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InvalidInput(flag, "comma-separated integers", text) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, help="environment id the dataset was made for")
    parser.add_argument("--data", required=True, metavar="DIR", help="dataset folder (lsd generate --out)")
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
    parser.add_argument("--dependent", type=int, default=1, metavar="K",
                        help="dependent sample sets: K consecutive states per row (default 1)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--val-fraction", type=float, default=0.2)
    parser.add_argument("--checkpoint-every", type=int, default=2000)
    parser.add_argument("--log-every", type=int, default=500)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    parser.add_argument("--tensorboard", metavar="DIR", default=None, help="write TensorBoard logs here")
    parser.add_argument("--no-progress", action="store_true")


def dependent_rows(x, y, problem, k: int):
    """Rows of ``k`` consecutive states of the same problem (stride 1), with that problem's condition."""
    import numpy as np

    xs, ys = [], []
    starts = np.flatnonzero(np.r_[True, problem[1:] != problem[:-1]])
    ends = np.r_[starts[1:], problem.size]
    for s, e in zip(starts, ends):
        if e - s >= k:
            windows = np.lib.stride_tricks.sliding_window_view(x[s:e], (k, x.shape[1]))[:, 0]
            xs.append(windows.reshape(windows.shape[0], -1))
            ys.append(np.repeat(y[s:s + 1], windows.shape[0], axis=0))
    return np.concatenate(xs), np.concatenate(ys)


def run(args) -> int:
    from pathlib import Path

    import numpy as np

    from lsd_envs.cli.common import make_env
    from lsd_envs.demonstrations import load_dataset
    from lsd_envs.worlds.problem_io import write_json_atomic
    from planners.errors import DatasetError, InvalidInput
    from wrappers.model_io import save_model
    from wrappers.training import TrainConfig, train_cvae

    env = make_env(args.env)
    env.reset(seed=0)
    x, y, meta = load_dataset(args.data)
    if meta["env_id"] != args.env:
        raise DatasetError(f"{args.data}: a dataset for {meta['env_id']}, not for --env {args.env}")
    if y.shape[1] != env.unwrapped.conditioning_vector().size:
        raise DatasetError(f"{args.data}: conditions of {y.shape[1]} values; {args.env} gives "
                           f"{env.unwrapped.conditioning_vector().size}")
    if x.shape[0] < 10:
        raise DatasetError(f"{args.data}: expected at least 10 rows to train on, got {x.shape[0]}")
    if args.dependent < 1:
        raise InvalidInput("--dependent", "an integer >= 1", args.dependent)
    d = x.shape[1]
    if args.dependent > 1:
        x, y = dependent_rows(x, y, meta["problem"], args.dependent)
    problem = env.unwrapped.problem
    if args.recon_weights == "auto":
        k = getattr(problem.connection, "k", None)
        per_state = [1.0] * d if k is None else [1.0] * k + [0.5] * (d - k)
        weights = tuple(per_state * args.dependent)
    else:
        weights = _floats(args.recon_weights, "--recon-weights")
        if len(weights) != x.shape[1]:
            raise InvalidInput("--recon-weights", f"{x.shape[1]} weights (one per dimension)", len(weights))
    grid_shape = None
    if args.grid_cnn:
        occ = problem.conditioning.get("occupancy")
        if occ is None:
            raise InvalidInput("--grid-cnn", "an env whose conditioning ends with an occupancy grid", args.env)
        grid_shape = tuple(np.asarray(occ).shape)
    config = TrainConfig(steps=args.steps, batch_size=args.batch_size, lr=args.lr, beta=args.beta, recon_weights=weights,
                         latent_dim=args.latent_dim, hidden=_ints(args.hidden, "--hidden"), dropout=args.dropout,
                         seed=args.seed, val_fraction=args.val_fraction, checkpoint_every=args.checkpoint_every,
                         log_every=args.log_every, tensorboard_dir=args.tensorboard, grid_shape=grid_shape,
                         num_threads=args.threads)
    out = Path(args.out)
    metadata = {"env_id": args.env, "data_manifest_hash": meta["dataset_sha256"], "data_dir": str(args.data),
                "dependent": args.dependent, "rows": int(x.shape[0])}
    result = train_cvae(x, y, config, out_dir=out / "checkpoints", progress=not args.no_progress, metadata=metadata)
    metadata["training"] = {"wall_time_s": result.wall_time, "steps": config.steps, "steps_run": result.steps_run,
                            "steps_per_second": result.steps_per_second, "final": result.final}
    save_model(result.model, out, metadata)
    write_json_atomic(out / "training.json", {"config": config.to_dict(), "final": result.final,
                                              "wall_time_s": result.wall_time, "history": result.history})
    final = result.final
    val = f"held-out loss {final['val_loss']:.4f}, negative ELBO {final['val_nelbo']:.3f} nats" if final else "no held-out split"
    print(f"trained {result.steps_run} steps in {result.wall_time:.1f} s ({result.steps_per_second:.0f} steps/s); {val}")
    print(f"wrote {out}/model.safetensors and {out}/config.json")
    return 0

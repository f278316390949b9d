"""``lsd train``: a CVAE sampler from a demonstration dataset, written as a model folder.

:func:`train_model` reads a dataset (:mod:`lsd.dataset_format`), checks it is for
the env, builds the :class:`~wrappers.learning.training.TrainConfig` the env calls
for (reconstruction weights 0.5 on velocities for dynamical systems, as the
reference; the occupancy grid's shape for a grid CNN), trains with checkpoints
under ``OUT/checkpoints`` (an interrupted run resumes where it stopped; one
training at a time per folder) and
writes ``model.safetensors`` + ``config.json`` (load with
:func:`wrappers.learning.model_io.load_model`) and ``training.json`` (history,
held-out ELBO, timings). Rows are held out by problem: the last
``val_fraction`` of the dataset, which is ordered by problem.

Example:
    >>> import tempfile, os
    >>> from lsd.generate import generate_dataset
    >>> from lsd.train import train_model
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = generate_dataset(os.path.join(d, "data"), "lsd/Geometric2D-v0", 4, n_samples=300, runs=1,
    ...                          states_per_problem=5, progress=False)
    ...     result = train_model("lsd/Geometric2D-v0", os.path.join(d, "data"), os.path.join(d, "model"),
    ...                          steps=20, hidden=(16,), progress=False, num_threads=1)
    ...     sorted(os.listdir(os.path.join(d, "model")))
    ['checkpoints', 'config.json', 'model.safetensors', 'training.json']
"""

from __future__ import annotations

import math
import os

import numpy as np

from lsd.dataset_format import load_dataset
from lsd.directory_lock import DirectoryLock
from lsd.outputs import check_output_dir
from lsd_envs.registration import make_env
from lsd_envs.worlds.problem_io import write_json_atomic
from planners.core.validation import positive_int
from planners.errors import DatasetError, InvalidInput
from wrappers.learning.dependent import stack_dependent
from wrappers.learning.model_io import save_model
from wrappers.learning.training import TrainConfig, TrainResult, train_cvae

__all__ = ["default_recon_weights", "dependent_rows", "train_model"]


def dependent_rows(x: np.ndarray, y: np.ndarray, problem: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``k`` consecutive states of the same problem (stride 1), each with that problem's condition.

    Args:
        x: states (rows, d), ordered by problem.
        y: conditions (rows, y_dim).
        problem: the problem (seed) of each row, (rows,).
        k: states per row.

    Example:
        >>> import numpy as np
        >>> xs, ys = dependent_rows(np.arange(10.0).reshape(5, 2), np.array([[0.], [0.], [0.], [1.], [1.]]),
        ...                         np.array([3, 3, 3, 4, 4]), 2)
        >>> xs.shape, ys[:, 0].tolist()
        ((3, 4), [0.0, 0.0, 1.0])
    """
    starts = np.flatnonzero(np.r_[True, problem[1:] != problem[:-1]])
    xs, index = stack_dependent(np.split(x, starts[1:]), k)
    return xs.astype(x.dtype, copy=False), y[starts][index]


def default_recon_weights(problem, d: int, dependent: int) -> tuple[float, ...]:
    """Reconstruction weights per dimension: 1 on positions, 0.5 on velocities (the reference's), 1 on the joint
    angles of a body with joints (the spacecraft's arms), per state."""
    k = getattr(problem.connection, "k", None)
    joints = int(getattr(problem.connection, "joints", 0) or 0)
    per_state = [1.0] * d if k is None else [1.0] * k + [0.5] * (d - k - joints) + [1.0] * joints
    return tuple(per_state * dependent)


def train_model(env_id: str, data, out, *, dependent: int = 1, recon_weights="auto", grid_cnn: bool = False,
                progress: bool = True, **train_settings) -> TrainResult:
    """Train a CVAE on the dataset in ``data`` for ``env_id``; write the model folder ``out``.

    Args:
        env_id: the env the dataset was made for.
        data: the dataset folder (``lsd generate --out``).
        out: the model folder.
        dependent: dependent sample sets: ``k`` consecutive states per row.
        recon_weights: per-dimension weights, or ``"auto"`` (:func:`default_recon_weights`).
        grid_cnn: encode the occupancy grid at the end of the condition with a small CNN.
        progress: show a progress bar.
        **train_settings: the remaining :class:`TrainConfig` fields (``steps``, ``beta``, ...).

    Raises:
        DatasetError: a dataset for another env, of another condition size, or too small.
        InvalidInput: a bad setting.
    """
    out = check_output_dir(out, "out")
    TrainConfig(**train_settings)  # every setting checked before the data are read
    env = make_env(env_id)
    env.reset(seed=0)
    x, y, meta = load_dataset(data)
    y_dim = env.unwrapped.conditioning_vector().size
    if meta["env_id"] != env_id:
        raise DatasetError(f"{data}: a dataset for {meta['env_id']}, not for {env_id}")
    if y.shape[1] != y_dim:
        raise DatasetError(f"{data}: conditions of {y.shape[1]} values; {env_id} gives {y_dim}")
    if x.shape[0] < 10:
        raise DatasetError(f"{data}: expected at least 10 rows to train on, got {x.shape[0]}")
    dependent = positive_int(dependent, "dependent")
    d = x.shape[1]
    if dependent > 1:
        x, y = dependent_rows(x, y, meta["problem"], dependent)
        if x.shape[0] < 10:
            longest = int(np.unique(meta["problem"], return_counts=True)[1].max())
            raise InvalidInput("dependent", f"at most {longest} (the states of one solution in {data}) and "
                               "small enough to leave 10 rows", dependent)
    problem = env.unwrapped.problem
    if isinstance(recon_weights, str) and recon_weights == "auto":
        recon_weights = default_recon_weights(problem, d, dependent)
    elif recon_weights is not None and len(recon_weights) != x.shape[1]:
        raise InvalidInput("recon_weights", f"{x.shape[1]} weights (one per dimension)", len(recon_weights))
    grid_shape = None
    if grid_cnn:
        occ = problem.conditioning.get("occupancy")
        if occ is None:
            raise InvalidInput("grid_cnn", "an env whose conditioning ends with an occupancy grid", env_id)
        grid_shape = tuple(np.asarray(occ).shape)
    config = TrainConfig(recon_weights=recon_weights, grid_shape=grid_shape, **train_settings)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    metadata = {"env_id": env_id, "data_manifest_hash": meta["dataset_sha256"], "data_dir": os.fspath(data),
                "dependent": dependent, "rows": int(x.shape[0])}
    with DirectoryLock(out / "checkpoints", "lsd train"):
        result = train_cvae(x, y, config, out_dir=out / "checkpoints", progress=progress, metadata=metadata)
        final = {k: (v if math.isfinite(v) else None) for k, v in (result.final or {}).items()}
        metadata["training"] = {"wall_time_s": result.wall_time, "steps": config.steps, "steps_run": result.steps_run,
                                "steps_per_second": result.steps_per_second, "final": final}
        save_model(result.model, out, metadata)
        write_json_atomic(out / "training.json", {"config": config.to_dict(), "final": final,
                                                  "wall_time_s": result.wall_time, "history": result.history})
    return result

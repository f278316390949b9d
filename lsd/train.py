"""``lsd train``: a CVAE sampler from a demonstration dataset, written as a model folder.

:func:`train_model` reads a dataset (:mod:`lsd.dataset_format`), checks it is for
the env, builds the :class:`~wrappers.learning.training.TrainConfig` the env calls
for (reconstruction weights 0.5 on velocities for dynamical systems, as the
reference; the occupancy grid's shape for a grid CNN), trains with checkpoints
under ``OUT/checkpoints`` (an interrupted run resumes where it stopped; one
training at a time per folder) and
writes ``model.safetensors`` + ``config.json`` (load with
:func:`wrappers.learning.model_io.load_model`), ``training.json`` (history with
training and held-out reconstruction and KL, held-out ELBO, timings, the split,
early stopping, the conditioning's per-feature range) and ``learning_curve.png``
(:func:`lsd.learning_curve.plot_learning_curve`). Whole problems are held out
(``"val_split": "problem"`` in ``training.json`` and the model's metadata): the
highest ``floor(val_fraction · seeds)`` seeds, every row of each
(:func:`union_of_datasets`; models trained before this record no split: they
held out the last ``val_fraction`` of the rows, which could cut one problem in
two). Several datasets (rounds of iterative retraining, say) train one model on
their union: the held-out problems are then the highest ``val_fraction`` of the
seeds any of them holds, with their rows from every dataset, so no held-out
problem is trained on under another dataset's name. ``early_stopping=P`` stops
once the held-out loss has not improved for ``P`` logged evaluations and keeps
the best evaluation's weights. ``condition="boxes"`` conditions on the exact obstacles: the grid at the end of
the env's conditioning vector is replaced by the problem's boxes as a padded set (:mod:`lsd.box_conditions`),
encoded by a DeepSets encoder; the model records it (``metadata.condition``) and builds it from each
problem at planning time (:mod:`wrappers.obstacle_sets`).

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
    ['checkpoints', 'config.json', 'learning_curve.png', 'model.safetensors', 'training.json']
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from pathlib import Path

import numpy as np

from lsd.box_conditions import box_condition_rows
from lsd.dataset_format import MANIFEST, load_dataset, read_manifest
from lsd.directory_lock import DirectoryLock
from lsd.learning_curve import plot_learning_curve
from lsd.outputs import check_output_dir
from lsd_envs.registration import ENV_FAMILIES, env_family, make_env
from lsd_envs.worlds.problem_io import write_json_atomic
from planners.core.kinodynamic import KinodynamicModel
from planners.core.validation import positive_int
from planners.errors import DatasetError, InvalidInput
from wrappers.learning.dependent import stack_dependent
from wrappers.learning.training import TrainConfig, TrainResult, train_cvae
from wrappers.obstacle_sets import CONDITIONS

__all__ = ["CURVE_FILE", "VAL_SPLIT", "default_recon_weights", "dependent_rows", "train_model", "union_of_datasets"]

#: the learning curve's file in the model folder
CURVE_FILE = "learning_curve.png"
#: how held-out rows are chosen (recorded as ``val_split``): whole problems, never rows of a trained-on one
VAL_SPLIT = "problem"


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


def union_of_datasets(loaded: list, val_fraction: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Several datasets' rows as one, the held-out problems' rows last.

    The held-out seeds are the highest ``floor(val_fraction · seeds)`` of all the seeds in the
    datasets; every row of such a seed, from whichever dataset, is held out.

    Args:
        loaded: ``(x, y, meta)`` of each dataset (:func:`lsd.dataset_format.load_dataset`).
        val_fraction: the fraction of problems to hold out, in [0, 1).

    Returns:
        ``(x, y, group, n_val)``: rows with the training ones first (dataset by dataset, in their
        order) and the held-out ones last (likewise); ``group`` tells apart the rows of one
        problem in one dataset (a solution), and the last ``n_val`` rows are the held-out ones.

    Example:
        >>> import numpy as np
        >>> a = (np.zeros((4, 1)), np.zeros((4, 1)), {"problem": np.array([0, 0, 1, 1])})
        >>> b = (np.ones((3, 1)), np.ones((3, 1)), {"problem": np.array([1, 2, 3])})
        >>> x, y, group, n_val = union_of_datasets([a, b], 0.5)     # seeds 0-3: 2 and 3 held out
        >>> x[:, 0].tolist(), n_val
        ([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0], 2)
    """
    seeds = np.unique(np.concatenate([meta["problem"] for _, _, meta in loaded]))
    held = seeds[seeds.size - int(math.floor(seeds.size * val_fraction)):] if val_fraction > 0 else seeds[:0]
    offset = int(seeds.max()) + 1 if seeds.size else 1
    parts = {False: [], True: []}
    for k, (x, y, meta) in enumerate(loaded):
        out = np.isin(meta["problem"], held)
        for is_held in (False, True):
            rows = out == is_held
            parts[is_held].append((x[rows], y[rows], meta["problem"][rows].astype(np.int64) + k * offset))
    chunks = parts[False] + parts[True]
    x = np.concatenate([c[0] for c in chunks])
    y = np.concatenate([c[1] for c in chunks])
    group = np.concatenate([c[2] for c in chunks])
    return x, y, group, int(sum(c[0].shape[0] for c in parts[True]))


def default_recon_weights(problem, d: int, dependent: int) -> tuple[float, ...]:
    """Reconstruction weights per dimension: 1 on positions, 0.5 on velocities (the reference's), 1 on the joint
    angles of a body with joints (the spacecraft's arms), per state."""
    conn = problem.connection
    k = conn.k if isinstance(conn, KinodynamicModel) else None
    joints = conn.joints
    per_state = [1.0] * d if k is None else [1.0] * k + [0.5] * (d - k - joints) + [1.0] * joints
    return tuple(per_state * dependent)


def _family_text(env_id: str) -> str:
    family = env_family(env_id)
    return "it belongs to none" if family is None else f"{family!r}: {', '.join(ENV_FAMILIES[family])}"


def train_model(env_id: str | None, data, out, *, dependent: int = 1, recon_weights="auto", grid_cnn: bool = False,
                progress: bool = True, condition: str = "vector", **train_settings) -> TrainResult:
    """Train a CVAE on the dataset in ``data`` for ``env_id``; write the model folder ``out``.

    Args:
        env_id: the env the dataset was made for (None: the one its manifest records). A dataset of another
            member of ``env_id``'s family (:data:`lsd_envs.registration.ENV_FAMILIES`: the same robot, bounds and
            conditioning layout, problems drawn differently) is accepted too, e.g. the three maze complexities'
            datasets for one model of ``lsd/MazeMixed-v1``; the config's ``data_env_ids`` records each one's env.
        data: the dataset folder (``lsd generate --out``), or several: one model on their union
            (:func:`union_of_datasets`; the config records every dataset's hash).
        out: the model folder.
        dependent: dependent sample sets: ``k`` consecutive states per row.
        recon_weights: per-dimension weights, or ``"auto"`` (:func:`default_recon_weights`).
        grid_cnn: encode the occupancy grid at the end of the condition with a small CNN.
        progress: show a progress bar.
        condition: ``"vector"``, the env's conditioning vector as the dataset stores it, or ``"boxes"``: its
            occupancy grid replaced by the problem's boxes as a set (:func:`lsd.box_conditions.box_condition_rows`).
        **train_settings: the remaining :class:`TrainConfig` fields (``steps``, ``beta``, ...).

    Raises:
        DatasetError: a dataset for an env of another family, of another condition size, or too small.
        InvalidInput: a bad setting.
    """
    out = check_output_dir(out, "out")
    settings = TrainConfig(**train_settings)  # every setting checked before the data are read
    if condition not in CONDITIONS:
        raise InvalidInput("condition", f"one of {list(CONDITIONS)}", condition)
    if condition == "boxes" and grid_cnn:
        raise InvalidInput("grid_cnn", "False with condition 'boxes' (the boxes replace the grid)", grid_cnn)
    folders = [data] if isinstance(data, (str, os.PathLike)) else list(data)
    if not folders:
        raise InvalidInput("data", "one dataset folder or more", data)
    if env_id is None:
        manifest = read_manifest(Path(folders[0]))
        if manifest is None:
            raise DatasetError(f"{folders[0]}: expected a dataset folder with a {MANIFEST} (it names the env)")
        env_id = manifest["settings"]["env_id"]
    env = make_env(env_id)
    env.reset(seed=0)
    y_dim = env.unwrapped.conditioning_vector().size
    loaded = []
    for folder in folders:
        x, y, meta = load_dataset(folder)
        if meta["env_id"] != env_id and (env_family(env_id) is None or env_family(meta["env_id"]) != env_family(env_id)):
            raise DatasetError(f"{folder}: a dataset for {meta['env_id']}, not for {env_id} or another env of its "
                               f"family ({_family_text(env_id)})")
        if y.shape[1] != y_dim:
            raise DatasetError(f"{folder}: conditions of {y.shape[1]} values; {env_id} gives {y_dim}")
        if loaded and x.shape[1] != loaded[0][0].shape[1]:
            raise DatasetError(f"{folder}: states of {x.shape[1]} values; {folders[0]} has {loaded[0][0].shape[1]}")
        loaded.append((x, y, meta))
    record = None
    if condition == "boxes":
        ys, record = box_condition_rows(env, [(f, y, m) for f, (_, y, m) in zip(folders, loaded)])
        loaded = [(x, yb, m) for (x, _, m), yb in zip(loaded, ys)]
    x, y, group, n_val = union_of_datasets(loaded, settings.val_fraction)  # whole problems held out
    if x.shape[0] < 10:
        raise DatasetError(f"{', '.join(map(os.fspath, folders))}: expected at least 10 rows to train on, "
                           f"got {x.shape[0]}")
    dependent = positive_int(dependent, "dependent")
    d = x.shape[1]
    if dependent > 1:  # the training and the held-out rows each on their own, so n_val counts the latter's sets
        cut = x.shape[0] - n_val
        xt, yt = dependent_rows(x[:cut], y[:cut], group[:cut], dependent)
        if n_val:
            xv, yv = dependent_rows(x[cut:], y[cut:], group[cut:], dependent)
            x, y, n_val = np.concatenate([xt, xv]), np.concatenate([yt, yv]), xv.shape[0]
        else:
            x, y = xt, yt
        if x.shape[0] < 10:
            longest = int(np.unique(group, return_counts=True)[1].max())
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
    set_shape = None if record is None else (record["max_boxes"], 2 * record["box_dim"] + 1)
    config = dataclasses.replace(settings, recon_weights=recon_weights, grid_shape=grid_shape, set_shape=set_shape)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    hashes = [m["dataset_sha256"] for _, _, m in loaded]
    metadata = {"env_id": env_id, "dependent": dependent, "rows": int(x.shape[0]), "val_split": VAL_SPLIT,
                "held_out_rows": n_val}
    data_env_ids = [m["env_id"] for _, _, m in loaded]
    if any(e != env_id for e in data_env_ids):
        metadata["data_env_ids"] = data_env_ids
    if record is not None:
        metadata["condition"] = record
    if len(loaded) == 1:
        metadata.update(data_manifest_hash=hashes[0], data_dir=os.fspath(folders[0]))
    else:  # the union's identity: the sha256 of its datasets' hashes, one per line, in the given order
        metadata.update(data_manifest_hash=hashlib.sha256("\n".join(map(str, hashes)).encode()).hexdigest(),
                        data_manifest_hashes=hashes, data_dir=[os.fspath(f) for f in folders])
    with DirectoryLock(out / "checkpoints", "lsd train"):
        result = train_cvae(x, y, config, out_dir=out / "checkpoints", progress=progress, metadata=metadata,
                            n_val=n_val, model_dir=out)
        final = {k: (v if math.isfinite(v) else None) for k, v in (result.final or {}).items()}
        write_json_atomic(out / "training.json", {
            "config": config.record(), "final": final, "final_train": result.final_train or {},
            "wall_time_s": result.wall_time,
            "val_split": VAL_SPLIT, "held_out_rows": n_val, "training_rows": int(x.shape[0]) - n_val,
            "early_stopping": result.early_stopping, "condition_range": result.condition_range,
            "history": result.history})
        best = (result.early_stopping or {}).get("best_step")
        plot_learning_curve(result.history, out / CURVE_FILE, title=f"{env_id}: {int(x.shape[0]) - n_val} training "
                            f"rows, {n_val} held out (whole problems)", best_step=best)
    return result

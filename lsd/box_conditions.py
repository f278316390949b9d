"""A dataset's conditions as the obstacles' set: the rows' ``boxes`` condition (``lsd train --condition boxes``).

A dataset stores each row's condition as the env's conditioning vector (occupancy grid included) and each
problem as JSON (``problems_json``); the boxes are not stored as an array. :func:`box_condition_rows`
sets the env to each problem of the rows (``env.reset(options={"problem": ...})``), checks that the
env gives the stored vector for it (a dataset of another env version or a damaged one is refused), and
builds every row's :func:`wrappers.obstacle_sets.box_condition`: the vector without its grid, then the
problem's boxes in ``max_boxes`` slots (the most boxes of any problem of the datasets). The dataset
format is unchanged.

Example:
    >>> import tempfile
    >>> from lsd.generate import generate_dataset
    >>> from lsd.dataset_format import load_dataset
    >>> from lsd.box_conditions import box_condition_rows
    >>> from lsd_envs.registration import make_env
    >>> with tempfile.TemporaryDirectory() as out:
    ...     _ = generate_dataset(out, "lsd/Geometric2D-v0", 2, n_samples=300, runs=1, states_per_problem=5,
    ...                          progress=False)
    ...     x, y, meta = load_dataset(out)
    ...     ys, record = box_condition_rows(make_env("lsd/Geometric2D-v0"), [(out, y, meta)])
    >>> y.shape, ys[0].shape, record["max_boxes"]     # [start, goal, 121-cell grid] -> [start, goal, 10 x 5 slots]
    ((10, 125), (10, 54), 10)
"""

from __future__ import annotations

import numpy as np

from lsd.dataset_format import load_problems
from planners.errors import DatasetError, InvalidInput
from wrappers.obstacle_sets import box_condition, condition_record, obstacle_boxes

__all__ = ["box_condition_rows"]


def box_condition_rows(env, datasets: list) -> tuple[list[np.ndarray], dict]:
    """Each dataset's rows' ``boxes`` conditions, and the record a model trained on them stores.

    Args:
        env: an env of the datasets' id (it is reset to their problems).
        datasets: ``(folder, y, meta)`` per dataset (:func:`lsd.dataset_format.load_dataset`'s ``y`` and ``meta``).

    Returns:
        ``(ys, record)``: the conditions (rows, y_dim') float32 of each dataset, in its row order, and
        :func:`wrappers.obstacle_sets.condition_record` (``max_boxes`` the most boxes of any of the problems).

    Raises:
        InvalidInput: field ``condition``, an env whose problems have no boxes.
        DatasetError: a problem missing from a dataset's JSON, or whose stored condition is not the env's.
    """
    base = env.unwrapped
    problems = []  # per dataset: (inverse row -> problem index, [(env vector, problem)] in seed order)
    for folder, y, meta in datasets:
        stored = load_problems(folder, verify=False)
        seeds, first, inverse = np.unique(meta["problem"], return_index=True, return_inverse=True)
        if not np.array_equal(y, y[first][inverse]):
            raise DatasetError(f"{folder}: rows of one problem with different conditions (a damaged dataset)")
        per = []
        for seed, row in zip(seeds.tolist(), first.tolist()):
            if seed not in stored:
                raise DatasetError(f"{folder}: problem {seed} has rows but no problems_json entry")
            env.reset(options={"problem": stored[seed]})
            vector = np.asarray(base.conditioning_vector(), dtype=np.float32)
            if vector.shape != y[row].shape or not np.array_equal(vector, y[row]):
                raise DatasetError(f"{folder}: the stored condition of problem {seed} is not the one "
                                   f"{meta['env_id']} gives for it (another env version, or a damaged dataset)")
            if obstacle_boxes(base.problem) is None:
                raise InvalidInput("condition", "'vector' for an env whose problems have no box obstacles "
                                   "('boxes' is their set)", f"'boxes' for {meta['env_id']}")
            per.append((vector, base.problem))
        problems.append((inverse, per))
    max_boxes = max([1, *(len(obstacle_boxes(p)[0]) for _, per in problems for _, p in per)])
    ys = []
    for (_, y, _), (inverse, per) in zip(datasets, problems):
        table = np.array([box_condition(vector, problem, max_boxes) for vector, problem in per], dtype=np.float32)
        ys.append(table[inverse] if per else np.zeros((0, y.shape[1]), dtype=np.float32))
    if not any(per for _, per in problems):
        raise DatasetError(f"{datasets[0][0]}: no rows to build the obstacles' condition of")
    vector, problem = next(per[0] for _, per in problems if per)
    return ys, condition_record(vector, problem, max_boxes)

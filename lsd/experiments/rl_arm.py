"""The RL arm of an experiment: rollout rows of the shipped policy and the straight-line controller, and the
three-way table (learned vs uniform vs RL on the same held-out problems) of ``claims.md``.

An env has an RL arm when a shipped policy (:data:`lsd.rl.shipped.SHIPPED_POLICIES`) was trained on it or on
another version of the same problem (a ``-v0`` policy on the ``-v1`` id) and reads observation entries of the
same sizes there (:func:`lsd.rl.evaluation.check_policy_for_env`, which refuses it otherwise). Its rows are
those of ``lsd evaluate --rl``: one per problem and actor, ``sampler`` ``rl:<algo>`` or ``controller:straight``,
``n_samples`` 0, ``planner`` ``rl``. Their ``normalized_cost`` divides by the planners' reference for the
problem: the independent reference file's cost where the planner rows have one, else the best cost any
planner run on that env found (an RL cost below it gives a value under 1; a problem only RL solved gets 1).
The planner rows are never changed.

Example:
    >>> from lsd.experiments.rl_arm import rl_policy_name, three_way_table
    >>> rl_policy_name("lsd/Geometric2D-v1"), rl_policy_name("lsd/Geometric3D-v0")
    ('geometric2d', None)
    >>> rows = {"fmt": [{"problem": 0, "sampler": "uniform", "n_samples": 200, "success": True,
    ...                  "normalized_cost": 1.1, "time_s": 0.01, "planner": "fmt"}],
    ...         "rl": [{"problem": 0, "sampler": "rl:sac", "n_samples": 0, "success": False,
    ...                 "normalized_cost": float("nan"), "time_s": 0.2, "planner": "rl"}]}
    >>> print(three_way_table({"fmt": "lsd/Geometric2D-v0"}, {"rl": "lsd/Geometric2D-v0"}, rows).splitlines()[4])
    | FMT\\* uniform | 200 | 100% (1/1) | 1.100 | 0.0100 |
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lsd.reference import load_reference, reference_digest
from lsd.rl.evaluation import check_rl, rl_rows
from lsd.rl.shipped import SHIPPED_POLICIES, shipped_policy_dir
from lsd_envs.registration import unversioned
from planners.errors import InvalidInput, ModelFileError

__all__ = ["RL_CONTROLLERS", "rl_arm_rows", "rl_policy_name", "rl_run_names", "rl_specs", "three_way_table"]

#: the reference controllers rolled out beside each shipped policy
RL_CONTROLLERS = ("controller:straight",)
#: the planners' budgets the three-way table shows (those a run has), and always its largest
TABLE_BUDGETS = (200,)


def rl_policy_name(env_id: str) -> str | None:
    """The shipped policy trained on ``env_id`` or on another version of the same problem, or None."""
    for name, trained_on in SHIPPED_POLICIES.items():
        if unversioned(trained_on) == unversioned(env_id) and shipped_policy_dir(name) is not None:
            return name
    return None


def rl_specs(env_id: str) -> list[str]:
    """The ``--rl`` entries of ``env_id``'s RL arm: the shipped policy's folder and :data:`RL_CONTROLLERS`."""
    return [str(shipped_policy_dir(rl_policy_name(env_id))), *RL_CONTROLLERS]


def rl_run_names(env_ids) -> dict[str, str]:
    """RL run name -> env id for the envs among ``env_ids`` that have a shipped policy: ``rl`` when one env has,
    ``rl-NAME`` (``lsd/NAME``) for each when several have."""
    envs = [e for e in dict.fromkeys(env_ids) if rl_policy_name(e) is not None]
    if len(envs) == 1:
        return {"rl": envs[0]}
    return {f"rl-{e.split('/')[-1]}": e for e in envs}


def check_rl_arm(env_id: str) -> None:
    """Refuse, before any work, a shipped policy of ``env_id``'s problem that cannot act on ``env_id``.

    Raises:
        InvalidInput: on ``rl``, with the reason (another observation layout, say).
    """
    try:
        check_rl(rl_specs(env_id), env_id)
    except ModelFileError as err:
        raise InvalidInput("rl", f"a shipped policy that acts on {env_id} (the experiment's RL arm)", str(err)) from None


def _planner_reference(planner_rows) -> tuple[dict[int, float], str]:
    """Problem -> the cost the planner rows' ``normalized_cost`` divides by (the smallest over runs), and their
    ``reference`` label (a shared ``file:…`` label, else ``best``)."""
    reference: dict[int, float] = {}
    for r in planner_rows:
        nc = r.get("normalized_cost", math.nan)
        if r["success"] and math.isfinite(r["cost"]) and isinstance(nc, float) and math.isfinite(nc) and nc > 0:
            reference[r["problem"]] = min(reference.get(r["problem"], math.inf), r["cost"] / nc)
    labels = {str(r.get("reference", "")) for r in planner_rows}
    label = labels.pop() if len(labels) == 1 and next(iter(labels), "").startswith("file:") else "best"
    return reference, label


def rl_arm_rows(env_id: str, problems: int, planner_rows, *, first_seed: int, reference_file: Path | None = None,
                progress=None) -> list[dict]:
    """The RL arm's rows on ``env_id``'s problems ``first_seed .. first_seed + problems - 1`` (index 0, 1, ...),
    normalized like ``planner_rows`` (those of the planner runs on ``env_id``), see the module docstring.

    Args:
        env_id: the env.
        problems: the number of held-out problems.
        planner_rows: the rows of the planner runs on these problems.
        first_seed: the first problem's seed.
        reference_file: the env's ``lsd reference`` file, whose costs then normalize the rows.
        progress: called with each problem index as it finishes (or None).
    """
    specs = rl_specs(env_id)
    check_rl(specs, env_id)
    rows = []
    for i in range(int(problems)):
        rows.extend(rl_rows(specs, env_id, seed=first_seed + i, index=i))
        if progress is not None:
            progress(i)
    reference, label = _planner_reference(list(planner_rows))
    if reference_file is not None:
        seeds = [first_seed + i for i in range(int(problems))]
        costs = load_reference(reference_file, env_id, seeds, field="references")
        reference = {s - first_seed: c for s, c in costs.items() if math.isfinite(c) and c > 0}
        label = "file:" + reference_digest(reference_file)[:16]
    for r in rows:
        best = reference.get(r["problem"])
        if not r["success"]:
            r["normalized_cost"] = math.nan
        else:
            r["normalized_cost"] = r["cost"] / best if best else (1.0 if label == "best" else math.nan)
        r["reference"] = label
    return rows


def _cells(rows) -> tuple[str, str, str]:
    solved = [r for r in rows if r["success"]]
    costs = [r["normalized_cost"] for r in solved if math.isfinite(r["normalized_cost"])]
    share = f"{len(solved) / len(rows):.0%} ({len(solved)}/{len(rows)})" if rows else "—"
    cost = f"{np.mean(costs):.3f}" if costs else "—"
    time = f"{np.median([r['time_s'] for r in rows]):.4f}" if rows else "—"
    return share, cost, time


def three_way_table(planner_runs: dict[str, str], rl_runs: dict[str, str], rows_by_run) -> str:
    """Markdown: per env with an RL arm, every planner run's samplers at N = 200 and its largest budget beside the
    RL rows, on the same problems (``planner_runs``/``rl_runs``: run name -> env id)."""
    parts = []
    for rl_run, env_id in rl_runs.items():
        rl = rows_by_run.get(rl_run) or []
        if not rl:
            continue
        problems = len({r["problem"] for r in rl})
        by_file = str(rl[0].get("reference", "")).startswith("file:")
        reference = ("the reference file's cost" if by_file else
                     "the best cost found (planner rows: by their run; RL rows: by any planner run here)")
        lines = [f"Three-way table, {env_id} ({problems} held-out problems, the same for every row): learned vs "
                 "uniform vs RL. *Cost when solved* is the mean `normalized_cost` of the solved problems (cost over "
                 f"{reference}), *median time* the planning time (planners) or the rollout's wall time, inference "
                 "included (RL).", "",
                 "| arm | N | success | cost when solved | median time (s) |", "|---|---|---|---|---|"]
        arms = []  # (run, its rows, planner label, sampler)
        for run, run_env in planner_runs.items():
            if run_env != env_id:
                continue
            rows = rows_by_run.get(run) or []
            planner = str(rows[0].get("planner", run)).upper() + "\\*" if rows else run
            arms += [(run, rows, planner, sampler) for sampler in dict.fromkeys(r["sampler"] for r in rows)]
        labels = [f"{planner} {sampler}" for _, _, planner, sampler in arms]
        for (run, rows, _, sampler), label in zip(arms, labels):
            if labels.count(label) > 1:  # several runs of one sampler (the maze's models): name the run
                label = f"{label} (run {run})"
            budgets = sorted({r["n_samples"] for r in rows})
            shown = sorted({n for n in budgets if n in TABLE_BUDGETS} | set(budgets[-1:]))
            for n in shown:
                cells = _cells([r for r in rows if r["sampler"] == sampler and r["n_samples"] == n])
                lines.append(f"| {label} | {n} | " + " | ".join(cells) + " |")
        for actor in dict.fromkeys(r["sampler"] for r in rl):
            cells = _cells([r for r in rl if r["sampler"] == actor])
            lines.append(f"| {actor} (rollout) | — | " + " | ".join(cells) + " |")
        parts.append("\n".join(lines))
    return "\n\n".join(parts)

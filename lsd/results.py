"""The results table of ``lsd evaluate``: its columns, its CSV file, normalized cost and the summary.

``results.csv`` has one row per problem × sampler × budget, columns :data:`COLUMNS`
(the first seven are the documented contract). ``normalized_cost`` is the cost
over the best cost any run found for the same problem, or, given a reference file
(``lsd evaluate --reference``), over the problem's independent reference cost. ``status`` is a
:class:`planners.result.Status` value; the summary counts the runs whose sampler
gave up (``sampler exhausted``) in a column of their own when there are any.

Example:
    >>> from lsd.results import add_normalized_cost, summarize
    >>> rows = [{"problem": 0, "sampler": s, "n_samples": 100, "success": True, "cost": c, "time_s": 0.01}
    ...         for s, c in (("uniform", 1.2), ("learned:0.5", 1.0))]
    >>> [r["normalized_cost"] for r in add_normalized_cost(rows)]
    [1.2, 1.0]
    >>> [(t["sampler"], t["success_rate"]) for t in summarize(rows)]
    [('uniform', 1.0), ('learned:0.5', 1.0)]
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from planners.core.files import atomic_write_bytes
from planners.errors import DatasetError
from planners.result import Status

__all__ = ["COLUMNS", "ResultRow", "add_normalized_cost", "read_results", "summarize", "summary_markdown", "write_results"]

@dataclass(frozen=True)
class ResultRow:
    """One row of ``results.csv``: the CSV's schema (:data:`COLUMNS` are its fields, in order).

    The first seven fields are the documented contract. ``cost`` is NaN where the run did not
    solve; ``normalized_cost`` is filled in once every run of the problem is known
    (:func:`add_normalized_cost`); ``status`` is a :class:`planners.result.Status` value
    (or a rollout's status for RL rows); ``rejection_rate`` is the learned sampler's (NaN for others);
    ``reference`` says what ``normalized_cost`` divides by: ``"best"`` (the best cost any run found) or
    ``"file:<sha256 prefix>"`` (an independent reference file's cost, :func:`add_normalized_cost`).
    ``lambda_used`` is the learned share a λ-mixture drew with (λ, or less where the out-of-distribution
    guard shrank it, :mod:`wrappers.ood_guard`; NaN for samplers without one) and ``ood`` the guard's tests
    that tripped (``"rejection"``, ``"condition"``, both joined by ``+``; empty when none did or no guard
    ran). Results files written before these two columns existed read as they are (rows without them).
    """

    problem: int
    sampler: str
    n_samples: int
    success: bool
    cost: float
    time_s: float
    collision_checks: int
    normalized_cost: float = math.nan
    planner: str = ""
    seed: int = 0
    status: str = ""
    n_used: int = 0
    rejection_rate: float = math.nan
    reference: str = ""
    lambda_used: float = math.nan
    ood: str = ""

    def as_dict(self) -> dict:
        """The row as the dict the pipelines pass around and :func:`write_results` writes."""
        return asdict(self)


#: columns of results.csv, :class:`ResultRow`'s fields (the first seven are the documented contract)
COLUMNS = [f.name for f in fields(ResultRow)]
_TYPES = {f.name: f.type for f in fields(ResultRow)}


def write_results(path: Path, rows: list[dict]) -> None:
    """Write ``rows`` as a results CSV with the :data:`COLUMNS` header, atomically."""
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=COLUMNS)
    writer.writeheader()
    for row in rows:
        writer.writerow({k: row.get(k, "") for k in COLUMNS})
    atomic_write_bytes(path, buf.getvalue().encode())


def _parse_value(key: str, value: str):
    """A CSV cell typed as :class:`ResultRow` declares its field (columns it does not know stay text)."""
    kind = _TYPES.get(key, "str")
    if kind == "int":
        return int(value)
    if kind == "bool":
        if value not in ("True", "False"):
            raise ValueError(f"{key} {value!r} is not True or False")
        return value == "True"
    if kind == "float":
        return float(value) if value not in ("", "nan") else math.nan
    return value


def read_results(path) -> list[dict]:
    """Rows of a results CSV (typed).

    Raises:
        DatasetError: the file is unreadable, lacks the columns, or holds a value of the wrong type.
    """
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            missing = [c for c in COLUMNS[:7] if c not in (reader.fieldnames or [])]
            if missing:
                raise DatasetError(f"{path}: expected a results CSV with the columns {COLUMNS[:7]}, got the header "
                                   f"{reader.fieldnames}")
            return [{k: _parse_value(k, v) for k, v in row.items()} for row in reader]
    except (OSError, UnicodeDecodeError, ValueError, TypeError, csv.Error) as err:
        if isinstance(err, DatasetError):
            raise
        raise DatasetError(f"{path}: expected a readable results CSV, got {type(err).__name__}: {err}") from None


def add_normalized_cost(rows: list[dict], reference: dict[int, float] | None = None,
                        reference_label: str = "file") -> list[dict]:
    """Set ``normalized_cost`` = cost / the best cost found for the same problem by any run, or, with
    ``reference`` (problem seed -> reference cost, :func:`lsd.reference.load_reference`), cost / the reference
    cost of the row's ``seed`` (NaN where the run did not solve or the reference is missing, NaN or 0).
    Each row's ``reference`` column is set to ``"best"`` or ``reference_label`` (e.g. ``"file:" + sha256[:16]``).

    Example:
        >>> from lsd.results import add_normalized_cost
        >>> rows = [{"problem": 0, "seed": 7, "success": True, "cost": 1.2}]
        >>> add_normalized_cost(rows, reference={7: 1.0})[0]["normalized_cost"]
        1.2
    """
    if reference is not None:
        for r in rows:
            b = reference.get(r["seed"], math.nan)
            r["normalized_cost"] = r["cost"] / b if r["success"] and math.isfinite(b) and b > 0 else math.nan
            r["reference"] = reference_label
        return rows
    best: dict[int, float] = {}
    for r in rows:
        if r["success"] and math.isfinite(r["cost"]):
            best[r["problem"]] = min(best.get(r["problem"], math.inf), r["cost"])
    for r in rows:
        b = best.get(r["problem"])
        r["normalized_cost"] = r["cost"] / b if r["success"] and b and b > 0 else math.nan
        r["reference"] = "best"
    return rows


def summarize(rows: list[dict]) -> list[dict]:
    """Per sampler x budget: success rate, mean and std of normalized cost, median time, and the runs whose
    sampler gave up (``sampler_exhausted``: rows of status ``sampler exhausted``)."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["sampler"], r["n_samples"]), []).append(r)
    table = []
    for (sampler, n), rs in groups.items():
        costs = np.array([r["normalized_cost"] for r in rs if r["success"]])
        table.append({
            "sampler": sampler, "n_samples": n, "problems": len(rs),
            "success_rate": float(np.mean([r["success"] for r in rs])),
            "normalized_cost_mean": float(costs.mean()) if costs.size else math.nan,
            "normalized_cost_std": float(costs.std()) if costs.size else math.nan,
            "time_s_median": float(np.median([r["time_s"] for r in rs])),
            "time_s_mean": float(np.mean([r["time_s"] for r in rs])),
            "sampler_exhausted": sum(r.get("status") == Status.SAMPLER_EXHAUSTED.value for r in rs),
        })
    order = {s: i for i, s in enumerate(dict.fromkeys(r["sampler"] for r in rows))}
    return sorted(table, key=lambda t: (order[t["sampler"]], t["n_samples"]))


def summary_markdown(rows: list[dict], config=None) -> str:
    """The summary table as markdown; with runs whose sampler gave up, a ``sampler exhausted`` column counts them
    and a line below the table says how many there are in all."""
    table = summarize(rows)
    exhausted = sum(t["sampler_exhausted"] for t in table)
    lines = []
    if config is not None:
        lines.append(f"{config.env_id}, planner {config.planner}, {len({r['problem'] for r in rows})} problems\n")
        if config.reference:
            lines.append(f"normalized cost: cost / the reference cost of {config.reference}\n")
    extra = " sampler exhausted |" if exhausted else ""
    lines.append(f"| sampler | N | success |{extra} normalized cost (mean ± std, solved) | median time (ms) |")
    lines.append("|---|---:|---:|" + ("---:|" if exhausted else "") + "---:|---:|")
    for t in table:
        cost = "—" if math.isnan(t["normalized_cost_mean"]) else f"{t['normalized_cost_mean']:.3f} ± {t['normalized_cost_std']:.3f}"
        count = f" {t['sampler_exhausted']} |" if exhausted else ""
        lines.append(f"| {t['sampler']} | {t['n_samples']} | {t['success_rate']:.2f} |{count} {cost} | "
                     f"{t['time_s_median'] * 1e3:.1f} |")
    if exhausted:
        lines.append(f"\n{exhausted} of {len(rows)} runs: sampler exhausted (the sampler found too few valid states "
                     "within its draw budget; status in results.csv)")
    return "\n".join(lines) + "\n"

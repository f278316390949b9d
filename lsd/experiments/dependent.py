"""The dependent-sets experiment (the paper's Fig. 11): three states drawn jointly against one, on NarrowPassage.

Both models learn from the same demonstrations (``scripts/make_dependent.sh``): one decodes single
states (``narrow_passage_single``), the other three consecutive states of a plan at once
(``narrow_passage_dependent``, ``lsd train --dependent 3``), so the comparison isolates the sets.

Example:
    >>> from lsd.experiments.dependent import DEPENDENT_SETS
    >>> [run.name for run in DEPENDENT_SETS.runs], DEPENDENT_SETS.runs[1].model
    (['single', 'dependent'], 'narrow_passage_dependent')
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from lsd.experiments.base import Claim, Experiment, Run, table

__all__ = ["DEPENDENT_SETS"]

ENV_ID = "lsd/NarrowPassage-v0"
BUDGETS = (50, 100, 200, 500, 1000)
SAMPLERS = ("learned:0.5", "learned:0.9")


def _success_at_100(rows_by_run) -> tuple[str, bool | None]:
    """Success at N = 100, λ = 0.9: dependent sets above single states by at least 5 points (the paper: 82% -> 93%)."""
    single = table(rows_by_run["single"], "learned:0.9", "success")
    dependent = table(rows_by_run["dependent"], "learned:0.9", "success")
    n = 100 if 100 in single else min(single)
    text = (f"success at N = {n}, λ = 0.9: single states {single[n]:.0%}, three-state sets {dependent[n]:.0%}; "
            f"λ = 0.5: {table(rows_by_run['single'], 'learned:0.5', 'success')[n]:.0%} and "
            f"{table(rows_by_run['dependent'], 'learned:0.5', 'success')[n]:.0%}")
    return text, bool(dependent[n] - single[n] >= 0.05)


def _paired_cost_ratio(rows_by_run, spec: str, n: int) -> float:
    """Mean of dependent / single cost over the problems both solve at ``spec`` and ``n`` (nan when none)."""
    def costs(run):
        return {r["problem"]: r["cost"] for r in rows_by_run[run]
                if r["sampler"] == spec and r["n_samples"] == n and r["success"]}
    single, dependent = costs("single"), costs("dependent")
    both = sorted(set(single) & set(dependent))
    return float(np.mean([dependent[p] / single[p] for p in both])) if both else math.nan


def _cost_no_worse(rows_by_run) -> tuple[str, bool | None]:
    """Dependent sets no costlier: paired cost ratio (problems both solve) at most 1.01 at every N, λ = 0.5 and 0.9."""
    budgets = sorted({r["n_samples"] for r in rows_by_run["single"]})
    ratios = {(spec, n): _paired_cost_ratio(rows_by_run, spec, n) for spec in SAMPLERS for n in budgets}
    text = "; ".join(f"{spec} N = {n}: {r:.3f}" for (spec, n), r in ratios.items() if math.isfinite(r))
    finite = [r for r in ratios.values() if math.isfinite(r)]
    return f"three-state / single cost, paired: {text}", (bool(max(finite) <= 1.01) if finite else None)


def _figure(out: Path, rows_by_run, quick: bool) -> list[Path]:
    """Fig. 11: success against N, single states against three-state sets, one panel per λ."""
    fig = Figure(figsize=(9, 3.5), dpi=100)
    axes = fig.subplots(1, len(SAMPLERS))
    for ax, spec in zip(axes, SAMPLERS):
        for run, label in (("single", "single states"), ("dependent", "three-state sets")):
            success = table(rows_by_run[run], spec, "success")
            ax.plot(list(success), list(success.values()), "-o", label=label)
        ax.set_xscale("log")
        ax.set_xlabel("number of samples")
        ax.set_ylabel("success rate")
        ax.set_title(f"NarrowPassage, {spec}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(out) / "dependent_success.png"
    fig.savefig(path)
    return [path]


DEPENDENT_SETS = Experiment(
    name="dependent-sets", figure="Fig. 11",
    summary="NarrowPassage: single-state against three-state dependent sample sets (same data), λ = 0.5 and 0.9, FMT*.",
    runs=(Run("single", ENV_ID, SAMPLERS, BUDGETS, "fmt", "narrow_passage_single", quick_budgets=(50, 100)),
          Run("dependent", ENV_ID, SAMPLERS, BUDGETS, "fmt", "narrow_passage_dependent", quick_budgets=(50, 100))),
    claims=(Claim("at 100 samples and λ = 0.9, dependent sets raise success from 82% to 93%", _success_at_100),
            Claim("dependent sets cost no more than single states", _cost_no_worse)),
    figures=_figure,
    notes=("Costs are compared problem by problem (each run normalizes by its own best cost, so normalized costs "
           "of the two runs are not comparable).",),
)

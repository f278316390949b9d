"""The dependent-sets experiment (the paper's Fig. 11): three states drawn jointly against one, on NarrowPassage.

Both models learn from the same demonstrations (``scripts/make_dependent.sh``): one decodes single
states (``narrow_passage_single``), the other three states of a plan at once
(``narrow_passage_dependent``, ``lsd train --dependent 3``), so the comparison isolates the sets.

The sets' phases: the shipped v0 model learned from three *consecutive* plan states (50 per plan,
1/49 of the plan apart: almost one state three times). From now on the recipe is :data:`PHASES`
``"spread"``: ``lsd generate --dependent 3 --phases spread`` stores each plan's states at the phases
1/6, 1/2 and 5/6 (:func:`lsd.demonstrations.spread_phases`), the paper's dispersed sets.
``claims.md`` says which phases each model's data has (its ``data_manifest.json``).

On v1 (``--env-version v1``, the non-trivial ``lsd/NarrowPassage-v1``) the runs use the pair trained that
way on NarrowPassage-v1 problems, ``narrow_passage_single_v1`` and ``narrow_passage_dependent_v1``
(:func:`lsd.experiments.base.versioned_model`; ``scripts/make_dependent.sh`` has both recipes), at the
budgets :data:`V1_BUDGETS` on :data:`V1_PROBLEMS` held-out problems.

Example:
    >>> from lsd.experiments.dependent import DEPENDENT_SETS
    >>> [run.name for run in DEPENDENT_SETS.runs], DEPENDENT_SETS.runs[1].model
    (['single', 'dependent'], 'narrow_passage_dependent')
"""

from __future__ import annotations

import json
from pathlib import Path

from matplotlib.figure import Figure

from lsd.experiments.base import Claim, Experiment, Run, all_of, evaluation, straddle, table, to_quality_text
from lsd.measures import SOLVED_90, at_least, at_most
from lsd.shipped import MODELS, shipped_model_dir
from planners.errors import ModelFileError

__all__ = ["DEPENDENT_SETS"]

ENV_ID = "lsd/NarrowPassage-v0"
BUDGETS = (50, 100, 200, 500, 1000)
#: the budgets on v1: without 1000 (the v1 run had to fit a machine shared by eight; the claim reads N = 100)
V1_BUDGETS = BUDGETS[:-1]
#: held-out problems per run on v1 (100 did not fit either)
V1_PROBLEMS = 50
SAMPLERS = ("learned:0.5", "learned:0.9")
#: the phases of the dependent sets' demonstrations from now on (``lsd generate --phases``)
PHASES = "spread"
#: the paper's gain at N = 100, λ = 0.9 (82% -> 93%), read as at least this many points
GAIN = 0.05
#: "no costlier": paired cost dependent / single at most this at every N
NO_COSTLIER = 1.01


def _success_at_100(rows_by_run) -> tuple[str, bool | None]:
    """Success at N = 100, λ = 0.9: dependent sets above single states by at least 5 points (the paper: 82% -> 93%),
    the difference paired by problem; samples-to-quality (90% solved) single / dependent beside it."""
    ev = evaluation(rows_by_run, ["single", "dependent"])
    budgets = ev.budgets["single/learned:0.9"]
    n = 100 if ev.has("single/learned:0.9", 100) else int(budgets[0])
    single, dependent = ev.solved("single/learned:0.9", n), ev.solved("dependent/learned:0.9", n)
    gain = ev.difference("dependent/learned:0.9", "single/learned:0.9", n)
    stq = to_quality_text(ev, "single/learned:0.9", "dependent/learned:0.9", SOLVED_90)[0]
    text = (f"solved at N = {n}, λ = 0.9: single states {single.text(percent=True)}, three-state sets "
            f"{dependent.text(percent=True)}, difference {gain.text(2)}{straddle(gain, GAIN)}; λ = 0.5: "
            f"{ev.solved('single/learned:0.5', n).text(percent=True)} and "
            f"{ev.solved('dependent/learned:0.5', n).text(percent=True)}; {stq}")
    return text, at_least(gain, GAIN) if n == 100 else None


def _cost_no_worse(rows_by_run) -> tuple[str, bool | None]:
    """Dependent sets no costlier: paired cost dependent / single at most 1.01 at every N, λ = 0.5 and 0.9."""
    ev = evaluation(rows_by_run, ["single", "dependent"])
    ests = {(spec, int(n)): ev.paired_cost(f"dependent/{spec}", f"single/{spec}", int(n))
            for spec in SAMPLERS for n in ev.budgets[f"single/{spec}"] if ev.has(f"dependent/{spec}", int(n))}
    text = "; ".join(f"{spec} N = {n}: {e.text(3)}" for (spec, n), e in ests.items() if e.count)
    return (f"paired cost three-state / single: {text}",
            all_of(at_most(e, NO_COSTLIER) for e in ests.values() if e.count))


def data_phases(model: str) -> str:
    """The phases of the states a shipped model learned from: its data manifest's ``phases`` (``"even"`` where
    the manifest predates the setting: ``states_per_problem`` states evenly along the plan, ends included)."""
    try:
        settings = json.loads((shipped_model_dir(model) / "data_manifest.json").read_text()).get("settings", {})
    except (OSError, ValueError, ModelFileError):
        return "unknown (no data manifest)"
    return f"{settings.get('phases', 'even')}, {settings.get('states_per_problem')} states per plan"


def _figure(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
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
    runs=(Run("single", ENV_ID, SAMPLERS, BUDGETS, "fmt", "narrow_passage_single", quick_budgets=(50, 100),
              budgets_by_version={"v1": V1_BUDGETS}, problems_by_version={"v1": V1_PROBLEMS}),
          Run("dependent", ENV_ID, SAMPLERS, BUDGETS, "fmt", "narrow_passage_dependent", quick_budgets=(50, 100),
              budgets_by_version={"v1": V1_BUDGETS}, problems_by_version={"v1": V1_PROBLEMS})),
    claims=(Claim("at 100 samples and λ = 0.9, dependent sets raise success from 82% to 93%", _success_at_100),
            Claim("dependent sets cost no more than single states", _cost_no_worse)),
    figures=_figure,
    notes=("Costs are compared problem by problem (paired cost); within 5% is not read here.",
           "Demonstration phases: " + "; ".join(f"`{m}`: {data_phases(m)}" for m in
                                                ("narrow_passage_single", "narrow_passage_dependent"))
           + f" (the recipe from now on: `lsd generate --dependent 3 --phases {PHASES}`); on v1: "
           + "; ".join(f"`{m}`: {data_phases(m)}" for m in ("narrow_passage_single_v1", "narrow_passage_dependent_v1")
                       if m in MODELS) + ".",
           "On v1 (`--env-version v1`) the pair learned from 200 NarrowPassage-v1 problems only (seeds 0–199, 9600 "
           "states; v0: 2000 problems), 500 Adam steps each (v0: 6000; more overfit these data), and the runs stop at "
           "N = 500 on 50 held-out problems (seeds 100000–100049; v0: 100): the v1 recipe had to fit a machine "
           "shared by eight (`scripts/make_dependent.sh`), and the intervals are wider for it.",),
)

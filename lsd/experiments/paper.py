"""The paper's experiments on the systems that have shipped models: Figs. 3, 6–7 and 10.

Each :class:`~lsd.experiments.base.Experiment` names its evaluations, the claims of
the paper it checks and how we measure them; the thresholds for "holds" are the
paper's own words made numbers (written beside each measure).
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from lsd.experiments.base import EVALUATION_SEED, Claim, Experiment, Run, first_budget, median_time, number, table
from lsd.shipped import shipped_model_dir
from lsd_envs.render import draw_problem
from planners.registry import planner_class
from wrappers.samplers import make_sampler

__all__ = ["GEOMETRIC", "LAMBDA_SWEEP", "NARROW_PASSAGE"]

GEO_BUDGETS = (50, 100, 200, 500, 1000, 2000)
NP_BUDGETS = (50, 100, 200, 500, 1000, 2000)
LAMBDAS = (0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)


# ------------------------------------------------------------------ Fig. 3: geometric
def _near_best_immediately(rows_by_run) -> tuple[str, bool | None]:
    """Learned (FMT*) within 5% of the best at the first budget where it solves >= 90%: "almost immediately"."""
    rows = rows_by_run["fmt"]
    success, cost = table(rows, "learned:0.5", "success"), table(rows, "learned:0.5", "cost")
    for n in sorted(success):
        if success[n] >= 0.9:
            return (f"FMT\\* learned:0.5 at N = {n} (first N with ≥ 90% solved): normalized cost {number(cost[n])}; "
                    f"uniform {number(table(rows, 'uniform', 'cost')[n])}, hybrid {number(table(rows, 'hybrid', 'cost')[n])}",
                    cost[n] <= 1.05)
    return "learned:0.5 never solves 90% of the problems", False


def _bit_at_least_as_good(rows_by_run) -> tuple[str, bool | None]:
    """BIT* learned no worse than BIT* uniform in mean normalized cost at every budget both solve >= 90% at."""
    rows = rows_by_run["bit"]
    lc, uc = table(rows, "learned:0.5", "cost"), table(rows, "uniform", "cost")
    ls, us = table(rows, "learned:0.5", "success"), table(rows, "uniform", "success")
    ns = [n for n in sorted(lc) if ls[n] >= 0.9 and us[n] >= 0.9]
    if not ns:
        return "BIT\\* solves fewer than 90% at every budget", None
    gaps = {n: lc[n] - uc[n] for n in ns}
    text = "; ".join(f"N = {n}: {number(lc[n])} vs {number(uc[n])}" for n in ns)
    return f"BIT\\* learned vs uniform normalized cost — {text}", all(g <= 0.005 for g in gaps.values())


def _geometric_trees(out: Path, rows_by_run, quick: bool) -> list[Path]:
    """Fig. 3's trees: FMT* with uniform, hybrid and learned samples on one problem, edges coloured by cost-to-come."""
    env = gym.make("lsd/Geometric2D-v0")
    env.reset(seed=EVALUATION_SEED)
    base = env.unwrapped
    problem = base.problem
    model = shipped_model_dir("geometric2d")
    fig = Figure(figsize=(12, 4.2), dpi=100)
    axes = fig.subplots(1, 3)
    n = 200 if quick else 1000
    for ax, spec in zip(axes, ("uniform", "hybrid", "learned:0.5")):
        sampler = make_sampler(spec, problem, seed=0, model=model, conditioning=base.conditioning_vector())
        result = planner_class("fmt")(problem, sampler, seed=0).solve(n_samples=n)
        nodes, parent, ctc = result.info["nodes"], result.info["parent"], result.info["cost_to_come"]
        child = np.flatnonzero(parent >= 0)
        outcome = f"cost {result.cost:.3f}" if result.success else "not solved"
        draw_problem(ax, problem, path=result.path, title=f"{spec}, N = {n}: {outcome}")
        segments = np.stack([nodes[parent[child], :2], nodes[child, :2]], axis=1)
        lines = LineCollection(segments, cmap="viridis", linewidths=0.7)
        lines.set_array(np.asarray(ctc)[child])
        ax.add_collection(lines)
    fig.colorbar(lines, ax=list(axes), label="cost-to-come", shrink=0.8)
    path = out / "trees.png"
    fig.savefig(path)
    return [path]


GEOMETRIC = Experiment(
    name="geometric", figure="Fig. 3",
    summary="Geometric2D: FMT* and BIT* with uniform, hybrid and learned samples, against samples and time.",
    runs=(Run("fmt", "lsd/Geometric2D-v0", ("uniform", "hybrid", "learned:0.5"), GEO_BUDGETS, "fmt",
              "geometric2d"),
          Run("bit", "lsd/Geometric2D-v0", ("uniform", "hybrid", "learned:0.5"), GEO_BUDGETS, "bit",
              "geometric2d")),
    claims=(Claim("learned sampling is within 5% of the best solution almost immediately (FMT\\*)",
                  _near_best_immediately),
            Claim("with BIT\\* the gap is smaller, but learned sampling is at least as good", _bit_at_least_as_good)),
    figures=_geometric_trees,
)


# ------------------------------------------------------------------ Figs. 6–7: narrow passage
def _order_of_magnitude(rows_by_run) -> tuple[str, bool | None]:
    """Samples each needs for the same success: the smallest N at which uniform and learned:0.5 solve >= 90%;
    the claim holds at a ratio >= 5 ("about an order of magnitude")."""
    rows = rows_by_run["fmt"]
    us, ls = table(rows, "uniform", "success"), table(rows, "learned:0.5", "success")

    nu, nl = first_budget(us, 0.9), first_budget(ls, 0.9)
    top = max(us)
    text = (f"≥ 90% solved: uniform from N = {nu}, learned:0.5 from N = {nl}; at N = {top} uniform solves "
            f"{us[top]:.0%}, which learned:0.5 reaches from N = {first_budget(ls, us[top])} and uniform itself from "
            f"N = {first_budget(us, us[top])}")
    if nu is None or nl is None:
        return text, None if nu is None else False
    ratio = nu / nl
    return f"{text} ({ratio:.1f}× fewer samples for 90%)", ratio >= 5


def _cost_converges(rows_by_run) -> tuple[str, bool | None]:
    """Learned:0.5 normalized cost within 10% of the best at N = 200 ("almost immediately")."""
    rows = rows_by_run["fmt"]
    lc, uc = table(rows, "learned:0.5", "cost"), table(rows, "uniform", "cost")
    n = 200 if 200 in lc else min(lc)
    return (f"normalized cost at N = {n}: learned:0.5 {number(lc[n])}, learned:0.9 "
            f"{number(table(rows, 'learned:0.9', 'cost')[n])}, uniform {number(uc[n])}", lc[n] <= 1.10)


def _learned_distributions(out: Path, rows_by_run, quick: bool) -> list[Path]:
    """Fig. 7: learned samples (x–y) for several held-out problems."""
    model = shipped_model_dir("narrow_passage")
    env = gym.make("lsd/NarrowPassage-v0")
    count = 2 if quick else 4
    fig = Figure(figsize=(4 * count, 4.2), dpi=100)
    axes = fig.subplots(1, count, squeeze=False)[0]
    for i, ax in enumerate(axes):
        env.reset(seed=EVALUATION_SEED + i)
        base = env.unwrapped
        sampler = make_sampler("learned:1", base.problem, seed=0, model=model, conditioning=base.conditioning_vector())
        draw_problem(ax, base.problem, samples=sampler.sample(300), sample_color="tab:red",
                     title=f"problem {EVALUATION_SEED + i}: 300 learned samples")
    fig.tight_layout()
    path = out / "learned_distributions.png"
    fig.savefig(path)
    return [path]


NARROW_PASSAGE = Experiment(
    name="narrow-passage", figure="Figs. 6–7",
    summary="NarrowPassage (6-D double integrator): learned λ = 0.5 and 0.9 against uniform, FMT*.",
    runs=(Run("fmt", "lsd/NarrowPassage-v0", ("uniform", "learned:0.5", "learned:0.9"), NP_BUDGETS, "fmt",
              "narrow_passage"),),
    claims=(Claim("about an order of magnitude fewer samples for the same success rate", _order_of_magnitude),
            Claim("the learned cost converges almost immediately", _cost_converges)),
    figures=_learned_distributions,
)


# ------------------------------------------------------------------ Fig. 10: λ sweep
def _label(lam: float) -> str:
    return f"learned:{lam:g}"


def _alike(rows_by_run, run: str = "fmt") -> tuple[str, bool | None]:
    """λ >= 0.25 converge alike: their mean normalized costs at the largest N within 3% of each other."""
    rows = rows_by_run[run]
    top = max(r["n_samples"] for r in rows)
    costs = {lam: table(rows, _label(lam), "cost")[top] for lam in LAMBDAS if lam >= 0.25}
    finite = [c for c in costs.values() if math.isfinite(c)]
    spread = max(finite) - min(finite) if finite else math.nan
    text = ", ".join(f"λ = {lam:g}: {number(c)}" for lam, c in costs.items())
    return f"normalized cost at N = {top}: {text} (spread {number(spread)})", bool(spread <= 0.03) if finite else None


def _high_lambda_fails(rows_by_run, run: str = "fmt") -> tuple[str, bool | None]:
    """λ >= 0.75 keep failing on a few problems: success below 100% at the largest N while λ = 0.5 is at 100%."""
    rows = rows_by_run[run]
    top = max(r["n_samples"] for r in rows)
    success = {lam: table(rows, _label(lam), "success")[top] for lam in LAMBDAS}
    text = ", ".join(f"λ = {lam:g}: {s:.0%}" for lam, s in success.items())
    return f"success at N = {top}: {text}", bool(min(success[0.9], success[1.0]) < 1.0 <= success[0.5] + 1e-9)


def _runtime_rises(rows_by_run, run: str = "fmt") -> tuple[str, bool | None]:
    """Runtime rises quickly above 0.5: median time at the largest N for λ = 0.9 at least 1.5x that of λ = 0.5."""
    rows = rows_by_run[run]
    top = max(r["n_samples"] for r in rows)
    times = {lam: median_time(rows, _label(lam), top) for lam in LAMBDAS}
    text = ", ".join(f"λ = {lam:g}: {1e3 * t:.0f} ms" for lam, t in times.items())
    return f"median planning time at N = {top}: {text}", bool(times[0.9] >= 1.5 * times[0.5])


def _lambda_figure(out: Path, rows_by_run, quick: bool) -> list[Path]:
    """Fig. 10: success, cost and time at the largest N against λ, one line per system."""
    fig = Figure(figsize=(10, 3.5), dpi=100)
    axes = fig.subplots(1, 3)
    lams = list(LAMBDAS)
    for run, label in (("fmt", "NarrowPassage"), ("spacecraft", "Spacecraft")):
        rows = rows_by_run.get(run)
        if not rows:
            continue
        top = max(r["n_samples"] for r in rows)
        for ax, what in zip(axes, ("success", "cost")):
            ax.plot(lams, [table(rows, _label(lam), what)[top] for lam in lams], "-o", label=f"{label}, N = {top}")
        axes[2].plot(lams, [1e3 * median_time(rows, _label(lam), top) for lam in lams], "-o", label=f"{label}, N = {top}")
    for ax, ylabel in zip(axes, ("success rate", "normalized cost (solved)", "median planning time (ms)")):
        ax.set_xlabel("λ")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = out / "lambda.png"
    fig.savefig(path)
    return [path]


def _on(measure, run: str):
    """``measure`` on the rows of ``run``."""
    return lambda rows_by_run: measure(rows_by_run, run)


LAMBDA_SWEEP = Experiment(
    name="lambda-sweep", figure="Fig. 10",
    summary="The learned fraction λ ∈ {0, …, 1} on NarrowPassage (run fmt) and on the spacecraft (run spacecraft), FMT*.",
    runs=(Run("fmt", "lsd/NarrowPassage-v0", tuple(_label(lam) for lam in LAMBDAS), (100, 200, 500, 1000, 2000),
              "fmt", "narrow_passage", problems=30, quick_budgets=(100, 300)),
          Run("spacecraft", "lsd/Spacecraft-v0", tuple(_label(lam) for lam in LAMBDAS), (100, 200, 500, 1000),
              "fmt", "spacecraft", problems=30, quick_budgets=(50, 100))),
    claims=(Claim("λ ≥ 0.25 converge alike (NarrowPassage)", _alike),
            Claim("λ ≥ 0.75 keep failing on a few problems as N grows (NarrowPassage)", _high_lambda_fails),
            Claim("runtime rises quickly for λ above 0.5 (NarrowPassage)", _runtime_rises),
            Claim("λ ≥ 0.25 converge alike (spacecraft, the paper's system)", _on(_alike, "spacecraft")),
            Claim("λ ≥ 0.75 keep failing on a few problems as N grows (spacecraft)",
                  _on(_high_lambda_fails, "spacecraft")),
            Claim("runtime rises quickly for λ above 0.5 (spacecraft)", _on(_runtime_rises, "spacecraft"))),
    figures=_lambda_figure,
    notes=("λ = 0 is `learned:0` (all uniform, through the same mixture code path).",),
)

"""The paper's experiments on the systems that have shipped models: Figs. 3, 6–7 and 10.

Each :class:`~lsd.experiments.base.Experiment` names its evaluations, the claims of
the paper it checks and how we measure them (:mod:`lsd.measures`); the thresholds for
"holds" are the paper's own words made numbers (written beside each measure): "almost
immediately" is within 5% of the reference on at least half the problems by N = 200, "an
order of magnitude" is samples-to-quality >= 10.
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from lsd.experiments.base import (
    EVALUATION_SEED,
    Claim,
    Experiment,
    Run,
    all_of,
    evaluation,
    median_time,
    straddle,
    table,
    to_quality_text,
    versioned_env,
    versioned_model,
)
from lsd.measures import SOLVED_90, WITHIN_50, at_least, at_most
from lsd.shipped import shipped_model_dir
from lsd_envs.render import draw_problem
from planners.registry import planner_class
from wrappers.samplers import make_sampler

__all__ = ["GEOMETRIC", "LAMBDA_SWEEP", "NARROW_PASSAGE"]

GEO_BUDGETS = (50, 100, 200, 500, 1000, 2000)
NP_BUDGETS = (50, 100, 200, 500, 1000, 2000)
LAMBDAS = (0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)
#: "almost immediately": within 5% of the reference on at least half the problems by this budget
IMMEDIATE_N, IMMEDIATE_SHARE = 200, 0.5
#: "an order of magnitude": samples-to-quality at least this
ORDER_OF_MAGNITUDE = 10.0


def almost_immediately(rows_by_run, run: str, spec: str, others: tuple[str, ...]) -> tuple[str, bool | None]:
    """``spec`` within 5% of the reference on >= 50% of the problems at N = 200 (not testable without N = 200)."""
    ev = evaluation(rows_by_run, [run])
    if not ev.has(spec, IMMEDIATE_N):
        return f"no run at N = {IMMEDIATE_N}", None
    est = ev.within(spec, IMMEDIATE_N)
    rest = ", ".join(f"{o} {ev.within(o, IMMEDIATE_N).text(percent=True)}" for o in others if ev.has(o, IMMEDIATE_N))
    reach = ev.budget_to_quality(spec, WITHIN_50)[1]
    return (f"within 5% at N = {IMMEDIATE_N}: {spec} {est.text(percent=True)}{straddle(est, IMMEDIATE_SHARE)}; "
            f"{rest}; {spec} reaches within 5% on ≥ 50% at N {reach}", at_least(est, IMMEDIATE_SHARE))


def order_of_magnitude(rows_by_run, run: str, spec: str, extra: tuple[str, ...] = ()) -> tuple[str, bool | None]:
    """Samples-to-quality of ``spec`` against uniform for 90% solved at least 10; the within-5% quality and the
    ``extra`` specs reported beside it."""
    ev = evaluation(rows_by_run, [run])
    text, est = to_quality_text(ev, "uniform", spec, SOLVED_90)
    more = [to_quality_text(ev, "uniform", spec, WITHIN_50)[0]]
    more += [to_quality_text(ev, "uniform", e, SOLVED_90)[0] for e in extra]
    return f"{text}{straddle(est, ORDER_OF_MAGNITUDE)}; " + "; ".join(more), at_least(est, ORDER_OF_MAGNITUDE)


# ------------------------------------------------------------------ Fig. 3: geometric
def _near_best_immediately(rows_by_run) -> tuple[str, bool | None]:
    """Learned:0.5 (FMT*) within 5% of the reference on >= 50% of the problems by N = 200."""
    text, verdict = almost_immediately(rows_by_run, "fmt", "learned:0.5", ("uniform", "hybrid"))
    return f"FMT\\* {text}", verdict


#: "at least as good": BIT*'s paired cost learned / uniform at most this at every N
AS_GOOD = 1.005


def _bit_at_least_as_good(rows_by_run) -> tuple[str, bool | None]:
    """BIT* learned:0.5 at least as good as uniform (paired cost <= 1.005 at every N) with a smaller gap than
    FMT*'s (BIT*'s paired cost nearer 1 than FMT*'s at most budgets)."""
    bit, fmt = evaluation(rows_by_run, ["bit"]), evaluation(rows_by_run, ["fmt"])
    ns = [int(n) for n in bit.budgets["learned:0.5"] if bit.has("uniform", n)]
    parts, good, smaller = [], [], 0
    for n in ns:
        b = bit.paired_cost("learned:0.5", "uniform", n)
        line = f"N = {n}: BIT\\* {b.text(3)}"
        if fmt.has("learned:0.5", n) and fmt.has("uniform", n):
            f = fmt.paired_cost("learned:0.5", "uniform", n)
            smaller += abs(math.log(b.value)) <= abs(math.log(f.value)) if b.count and f.count else 0
            line += f", FMT\\* {f.text(3)}"
        parts.append(line)
        good.append(at_most(b, AS_GOOD))
    verdict = all_of(good)
    if verdict is True:
        verdict = smaller > len(ns) / 2
    return (f"paired cost learned:0.5 / uniform — {'; '.join(parts)}; BIT\\*'s gap smaller than FMT\\*'s at "
            f"{smaller} of {len(ns)} budgets", verdict)


def _geometric_trees(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
    """Fig. 3's trees: FMT* with uniform, hybrid and learned samples on one problem, edges coloured by cost-to-come."""
    env = gym.make(versioned_env("lsd/Geometric2D-v0", env_version))
    env.reset(seed=EVALUATION_SEED)
    base = env.unwrapped
    problem = base.problem
    model = shipped_model_dir(versioned_model("geometric2d", env_version))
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
    """Samples-to-quality (90% solved) of learned:0.5 against uniform at least 10 ("an order of magnitude")."""
    return order_of_magnitude(rows_by_run, "fmt", "learned:0.5", ("learned:0.9",))


def _cost_converges(rows_by_run) -> tuple[str, bool | None]:
    """Learned:0.5 within 5% of the reference on >= 50% of the problems by N = 200 ("almost immediately")."""
    return almost_immediately(rows_by_run, "fmt", "learned:0.5", ("learned:0.9", "uniform"))


def _learned_distributions(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
    """Fig. 7: learned samples (x–y) for several held-out problems."""
    model = shipped_model_dir(versioned_model("narrow_passage", env_version))
    env = gym.make(versioned_env("lsd/NarrowPassage-v0", env_version))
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
    claims=(Claim("about an order of magnitude fewer samples for the same success rate (samples-to-quality ≥ 10)",
                  _order_of_magnitude),
            Claim("the learned cost converges almost immediately", _cost_converges)),
    figures=_learned_distributions,
)


# ------------------------------------------------------------------ Fig. 10: λ sweep
#: the λ sweep's budgets on v1 (``--env-version v1``): up to 500 (the v1 run had to fit a machine shared by eight)
LAMBDA_V1_BUDGETS = (100, 200, 500)


def _label(lam: float) -> str:
    return f"learned:{lam:g}"


#: "converge alike": paired cost against λ = 0.5 at the largest N within this factor
ALIKE = 1.03
#: "runtime rises quickly": median planning time of λ = 0.9 over λ = 0.5 at the largest N at least this
RISES = 1.5


def _alike(rows_by_run, run: str = "fmt") -> tuple[str, bool | None]:
    """λ >= 0.25 converge alike: paired cost of each against λ = 0.5 at the largest N within a factor 1.03."""
    ev = evaluation(rows_by_run, [run])
    top = max(r["n_samples"] for r in rows_by_run[run])
    ests = {lam: ev.paired_cost(_label(lam), _label(0.5), top) for lam in LAMBDAS if lam >= 0.25 and lam != 0.5}
    text = ", ".join(f"λ = {lam:g}: {e.text(3)}" for lam, e in ests.items())
    verdict = all_of(at_most(e, ALIKE) if at_least(e, 1 / ALIKE) is not False else False for e in ests.values())
    return f"paired cost against λ = 0.5 at N = {top}: {text}", verdict


def _high_lambda_fails(rows_by_run, run: str = "fmt") -> tuple[str, bool | None]:
    """λ >= 0.75 keep failing on a few problems: λ = 0.9 or 1 solves fewer than all at the largest N while
    λ = 0.5 solves all."""
    ev = evaluation(rows_by_run, [run])
    top = max(r["n_samples"] for r in rows_by_run[run])
    solved = {lam: ev.solved(_label(lam), top) for lam in LAMBDAS}
    text = ", ".join(f"λ = {lam:g}: {e.text(percent=True)}" for lam, e in solved.items())
    gap = ev.difference(_label(0.5), _label(1.0), top)
    return (f"solved at N = {top}: {text}; λ = 0.5 minus λ = 1: {gap.text(2)}",
            bool(min(solved[0.9].value, solved[1.0].value) < 1.0 <= solved[0.5].value + 1e-9))


def _runtime_rises(rows_by_run, run: str = "fmt") -> tuple[str, bool | None]:
    """Runtime rises quickly above 0.5: median time at the largest N for λ = 0.9 at least 1.5x that of λ = 0.5."""
    rows = rows_by_run[run]
    ev = evaluation(rows_by_run, [run])
    top = max(r["n_samples"] for r in rows)
    times = {lam: median_time(rows, _label(lam), top) for lam in LAMBDAS}
    ratio = ev.median_time_ratio(_label(0.9), _label(0.5), top)
    text = ", ".join(f"λ = {lam:g}: {1e3 * t:.0f} ms" for lam, t in times.items())
    return (f"median planning time at N = {top}: {text}; λ = 0.9 / λ = 0.5: {ratio.text(2)}{straddle(ratio, RISES)}",
            at_least(ratio, RISES))


def _lambda_figure(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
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
              "fmt", "narrow_passage", problems=30, quick_budgets=(100, 300),
              budgets_by_version={"v1": LAMBDA_V1_BUDGETS}),
          Run("spacecraft", "lsd/Spacecraft-v0", tuple(_label(lam) for lam in LAMBDAS), (100, 200, 500, 1000),
              "fmt", "spacecraft", problems=30, quick_budgets=(50, 100), budgets_by_version={"v1": LAMBDA_V1_BUDGETS})),
    claims=(Claim("λ ≥ 0.25 converge alike (NarrowPassage)", _alike),
            Claim("λ ≥ 0.75 keep failing on a few problems as N grows (NarrowPassage)", _high_lambda_fails),
            Claim("runtime rises quickly for λ above 0.5 (NarrowPassage)", _runtime_rises),
            Claim("λ ≥ 0.25 converge alike (spacecraft, the paper's system)", _on(_alike, "spacecraft")),
            Claim("λ ≥ 0.75 keep failing on a few problems as N grows (spacecraft)",
                  _on(_high_lambda_fails, "spacecraft")),
            Claim("runtime rises quickly for λ above 0.5 (spacecraft)", _on(_runtime_rises, "spacecraft"))),
    figures=_lambda_figure,
    notes=("λ = 0 is `learned:0` (all uniform, through the same mixture code path).",
           "On v1 (`--env-version v1`, the v0 models: their conditioning is v1's) the runs stop at N = 500 (v0: 2000 "
           "and 1000): the v1 run had to fit a machine shared by eight, so 'the largest N' of the claims is 500.",),
)

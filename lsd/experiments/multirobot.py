"""The iterative-retraining experiment (the paper's Figs. 14–15): three robots in their joint space, round by round.

Round 0's model learns from uniform-sampling FMT* plans; each later round plans its demonstrations with
the previous round's ``learned:0.5`` mixture on the same training seeds and retrains
(``scripts/make_multirobot3.sh``). The four models ship: round 0 as ``multirobot3`` (the one ``lsd demo``
uses, chosen on validation seeds), rounds 1–3 as ``multirobot3_round1``–``multirobot3_round3`` for this
experiment; each is evaluated on the same held-out problems beside
uniform (to N = 5000, the paper's figure) and hybrid sampling. Costs are normalized across all runs (by
the best any run found for a problem), so the rounds compare with each other and with uniform.

Example:
    >>> from lsd.experiments.multirobot import ITERATIVE_RETRAINING, ROUND_MODELS
    >>> [run.name for run in ITERATIVE_RETRAINING.runs]
    ['uniform', 'uniform-5000', 'round0', 'round1', 'round2', 'round3']
    >>> ROUND_MODELS[0]
    'multirobot3'
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
from matplotlib.figure import Figure

from lsd.experiments.base import EVALUATION_SEED, Claim, Experiment, Run, number, table
from lsd.shipped import shipped_model_dir
from lsd_envs.render import draw_scene
from wrappers.samplers import make_sampler

__all__ = ["ITERATIVE_RETRAINING", "ROUND_MODELS", "across_runs", "rounds_figure"]

ENV_ID = "lsd/MultiRobot3-v0"
BUDGETS = (100, 200, 500, 1000, 2000)
#: the shipped model of each round, round 0 first (round 0 is the shipped ``multirobot3``)
ROUND_MODELS = ("multirobot3", "multirobot3_round1", "multirobot3_round2", "multirobot3_round3")
ROUNDS = tuple(f"round{i}" for i in range(len(ROUND_MODELS)))
LEARNED = ("learned:0.5", "learned:0.9")
#: the budget the round-by-round claim reads (small: where sample placement matters most)
CLAIM_N = 200


def across_runs(rows_by_run) -> dict[tuple[str, str, int], tuple[float, float]]:
    """(run, sampler, N) -> (success rate, mean normalized cost of the solved runs).

    The experiment's one cost group (``cost_groups``) has already divided every run's costs by the best any run
    found for the problem, so these compare across rounds and against uniform.
    """
    out = {}
    for run, rows in rows_by_run.items():
        for sampler in dict.fromkeys(r["sampler"] for r in rows):
            success, cost = table(rows, sampler, "success"), table(rows, sampler, "cost")
            out.update({(run, sampler, n): (success[n], cost[n]) for n in success})
    return out


def _uniform_far(rows_by_run) -> tuple[str, bool | None]:
    """Uniform at its largest N still above 1.5 normalized cost (the paper: after 5000 samples)."""
    stats = across_runs(rows_by_run)
    top = max(n for (run, _, n) in stats if run == "uniform-5000")
    success, cost = stats[("uniform-5000", "uniform", top)]
    return f"uniform at N = {top}: normalized cost {number(cost)} ({success:.0%} solved)", bool(cost > 1.5)


def _rounds_improve(rows_by_run) -> tuple[str, bool | None]:
    """Retraining improves sampling: the last round's learned:0.5 at least 5% cheaper than round 0's at N = 200,
    solving no fewer problems (within 2 points)."""
    stats = across_runs(rows_by_run)
    n = CLAIM_N if ("round0", "learned:0.5", CLAIM_N) in stats else min(k[2] for k in stats if k[0] == "round0")
    per_round = [stats[(r, "learned:0.5", n)] for r in ROUNDS]
    text = "; ".join(f"{r}: {number(c)} ({s:.0%})" for r, (s, c) in zip(ROUNDS, per_round))
    (s0, c0), (s3, c3) = per_round[0], per_round[-1]
    if not (math.isfinite(c0) and math.isfinite(c3)):
        return f"learned:0.5 at N = {n} — {text}", None
    return (f"learned:0.5 at N = {n}, normalized cost (solved): {text}; last round / round 0: {c3 / c0:.3f}",
            bool(c3 <= 0.95 * c0 and s3 >= s0 - 0.02))


def _beats_uniform(rows_by_run) -> tuple[str, bool | None]:
    """After retraining, learned sampling beats uniform: the last round's learned:0.5 solves at least as many problems
    as uniform and is cheaper, at every N both are run at."""
    stats = across_runs(rows_by_run)
    ns = sorted(k[2] for k in stats if k[0] == ROUNDS[-1] and k[1] == "learned:0.5" and ("uniform", "uniform", k[2]) in stats)
    parts, ok = [], True
    for n in ns:
        (ls, lc), (us, uc) = stats[(ROUNDS[-1], "learned:0.5", n)], stats[("uniform", "uniform", n)]
        parts.append(f"N = {n}: {ls:.0%} / {number(lc)} vs {us:.0%} / {number(uc)}")
        ok = ok and ls >= us and lc < uc
    return f"{ROUNDS[-1]} learned:0.5 vs uniform (solved / normalized cost) — " + "; ".join(parts), bool(ok)


def _distributions(out: Path, seed: int, n_samples: int) -> Path:
    """Fig. 14: each round's learned samples (λ = 1) on one held-out problem, robots in their colours, and the
    straight line from each robot's start to its goal."""
    env = gym.make(ENV_ID)
    env.reset(seed=int(seed))
    base = env.unwrapped
    problem = base.problem
    fig = Figure(figsize=(4 * len(ROUND_MODELS), 4.2), dpi=100)
    axes = fig.subplots(1, len(ROUND_MODELS))
    start, goal = problem.start.reshape(-1, 2), problem.goal.center.reshape(-1, 2)
    for i, (ax, name) in enumerate(zip(axes, ROUND_MODELS)):
        sampler = make_sampler("learned:1", problem, seed=0, model=str(shipped_model_dir(name)),
                               conditioning=base.conditioning_vector())
        draw_scene(ax, problem, samples=sampler.sample(n_samples),
                   title=f"round {i}" + (" (uniform-sampling data)" if i == 0 else f" (data from round {i - 1})"))
        for s, g in zip(start, goal):
            ax.plot([s[0], g[0]], [s[1], g[1]], "k--", lw=0.8, zorder=6)
    fig.tight_layout()
    path = Path(out) / "learned_distributions.png"
    fig.savefig(path)
    return path


def rounds_figure(rows_by_run) -> Figure:
    """Fig. 15: success and normalized cost (common divisor) against N, each round's learned:0.5 and uniform.

    ``rows_by_run``: the experiment's rows by run name (its ``results.csv`` split on ``run``); drawn without
    pyplot, so a notebook can show it from the committed results.
    """
    stats = across_runs(rows_by_run)
    fig = Figure(figsize=(10, 3.8), dpi=100)
    ax_s, ax_c = fig.subplots(1, 2)
    series = [(run, "learned:0.5", run) for run in ROUNDS] + [("uniform", "uniform", "uniform"),
                                                             ("uniform", "hybrid", "hybrid")]
    for run, sampler, label in series:
        ns = sorted(k[2] for k in stats if k[0] == run and k[1] == sampler)
        if run == "uniform" and sampler == "uniform":
            ns_top = sorted(k[2] for k in stats if k[0] == "uniform-5000")
        else:
            ns_top = []
        pts = [(n, *stats[(run, sampler, n)]) for n in ns] + [(n, *stats[("uniform-5000", "uniform", n)]) for n in ns_top]
        style = "--o" if run == "uniform" else "-o"
        ax_s.plot([p[0] for p in pts], [p[1] for p in pts], style, label=label)
        ax_c.plot([p[0] for p in pts], [p[2] for p in pts], style, label=label)
    for ax, ylabel in ((ax_s, "success rate"), (ax_c, "normalized cost (solved, all runs' best)")):
        ax.set_xscale("log")
        ax.set_xlabel("number of samples")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    ax_c.legend(fontsize=8)
    fig.suptitle("MultiRobot3: learned:0.5 by retraining round against uniform and hybrid", fontsize=10)
    fig.tight_layout()
    return fig


def _convergence(out: Path, rows_by_run) -> Path:
    path = Path(out) / "rounds_convergence.png"
    rounds_figure(rows_by_run).savefig(path)
    return path


def _figures(out: Path, rows_by_run, quick: bool) -> list[Path]:
    return [_distributions(out, EVALUATION_SEED, 150 if quick else 600), _convergence(out, rows_by_run)]


ITERATIVE_RETRAINING = Experiment(
    name="iterative-retraining", figure="Figs. 14–15",
    summary="MultiRobot3 (three discs, 6-D): the learned sampler after each of four rounds of iterative retraining "
            "against uniform and hybrid, FMT*.",
    runs=(Run("uniform", ENV_ID, ("uniform", "hybrid"), BUDGETS, quick_budgets=(50, 100)),
          Run("uniform-5000", ENV_ID, ("uniform",), (5000,), quick_budgets=(300,)),
          *(Run(name, ENV_ID, LEARNED, BUDGETS, model=model, quick_budgets=(50, 100))
            for name, model in zip(ROUNDS, ROUND_MODELS))),
    claims=(Claim("uniform sampling's best trajectory is still above 1.5 normalized cost after 5000 samples",
                  _uniform_far),
            Claim("iteratively regenerating the training data with the learned sampler dramatically improves "
                  "sample complexity", _rounds_improve),
            Claim("after retraining, learned sampling outperforms uniform sampling", _beats_uniform)),
    figures=_figures,
    cost_groups=(("uniform", "uniform-5000", *ROUNDS),),
    notes=("Normalized costs (claims, figure and `results.csv`) divide by the best any run found for the problem "
           "(all rounds and uniform together).",
           "The demonstrations' own cost by round (`python benchmarks/demo_rounds.py data/mr3_r0 data/mr3_r1 "
           "data/mr3_r2 data/mr3_r3`, the datasets of `scripts/make_multirobot3.sh`, not part of the repository) is "
           "in benchmarks/RESULTS.md section 8.",
           "The shipped `multirobot3` is round 0: on validation seeds 50000–50049 (learned:0.5, N = 200 and 1000) "
           "it solved the most problems and had the lowest mean cost of the four rounds (benchmarks/RESULTS.md "
           "section 8); no evaluation seed was used to choose it."),
)

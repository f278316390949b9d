"""The iterative-retraining experiment (the paper's Figs. 14–15): three robots in their joint space, round by round.

Round 0's model learns from uniform-sampling FMT* plans; each later round plans its demonstrations with
the previous round's ``learned:0.5`` mixture on the same training seeds and retrains
(``scripts/make_multirobot3.sh``). The four models ship: round 0 as ``multirobot3`` (the one ``lsd demo``
uses, chosen on validation seeds), rounds 1–3 as ``multirobot3_round1``–``multirobot3_round3`` for this
experiment; each is evaluated on the same held-out problems beside
uniform (to N = 5000, the paper's figure) and hybrid sampling. Costs are normalized across all runs (by
the best any run found for a problem), so the rounds compare with each other and with uniform.

On v1 (``for_version(ITERATIVE_RETRAINING, "v1")``) two rounds ship, ``multirobot3_round0_v1`` and
``multirobot3_round1_v1`` (round 1 trained on the union of both rounds' data; ``scripts/make_multirobot3_v1.sh``),
and the v1 form runs those two rounds only (``ROUNDS_BY_VERSION``); the claims read its last round.

Example:
    >>> from lsd.experiments.multirobot import ITERATIVE_RETRAINING, ROUND_MODELS, ROUND_MODELS_BY_VERSION, ROUNDS_BY_VERSION
    >>> [run.name for run in ITERATIVE_RETRAINING.runs]
    ['uniform', 'uniform-5000', 'round0', 'round1', 'round2', 'round3']
    >>> ROUND_MODELS[0]
    'multirobot3'
    >>> ROUNDS_BY_VERSION["v1"], ROUND_MODELS_BY_VERSION["v1"]
    (('round0', 'round1'), ('multirobot3_round0_v1', 'multirobot3_round1_v1'))
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
from matplotlib.figure import Figure

from lsd.experiments.base import (
    EVALUATION_SEED,
    Claim,
    Experiment,
    Run,
    all_of,
    reference_kind,
    straddle,
    table,
    to_quality_text,
    versioned_env,
)
from lsd.measures import SOLVED_90, WITHIN_50, Evaluation, at_least, at_most
from lsd.shipped import shipped_model_dir
from lsd_envs.render import draw_scene
from wrappers.samplers import make_sampler

__all__ = ["ITERATIVE_RETRAINING", "ROUNDS_BY_VERSION", "ROUND_MODELS", "ROUND_MODELS_BY_VERSION", "across_runs",
           "rounds_figure"]

ENV_ID = "lsd/MultiRobot3-v0"
BUDGETS = (100, 200, 500, 1000, 2000)
#: the shipped model of each round, round 0 first (round 0 is the shipped ``multirobot3``)
ROUND_MODELS = ("multirobot3", "multirobot3_round1", "multirobot3_round2", "multirobot3_round3")
ROUNDS = tuple(f"round{i}" for i in range(len(ROUND_MODELS)))
#: the shipped model of each round by env version (v1: two rounds; ``multirobot3_v1``, the one chosen on validation
#: seeds, is round 1's model, shipped as ``multirobot3_round1_v1`` too)
ROUND_MODELS_BY_VERSION = {"v0": ROUND_MODELS, "v1": ("multirobot3_round0_v1", "multirobot3_round1_v1")}
#: the rounds run on each env version
ROUNDS_BY_VERSION = {v: ROUNDS[:len(models)] for v, models in ROUND_MODELS_BY_VERSION.items()}
#: held-out problems of the v1 runs (v0: 100)
V1_PROBLEMS = 50
LEARNED = ("learned:0.5", "learned:0.9")
#: "above 1.5 normalized cost after 5000 samples"
FAR_N, FAR = 5000, 1.5
#: "dramatically improves sample complexity": samples-to-quality of the last round against round 0 at least this
DRAMATIC = 2.0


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


def _rounds(rows_by_run) -> tuple[str, ...]:
    """The rounds that were run (every round on v0; those of ``ROUNDS_BY_VERSION`` elsewhere), round 0 first."""
    return tuple(r for r in ROUNDS if r in rows_by_run)


def _evaluation(rows_by_run, reference: str | None = None) -> Evaluation:
    """Every round's samplers and uniform (its budgets and N = 5000 as one series ``uniform``), hybrid: one
    reference per problem, the best any run found (or the independent reference the rows were normalized by)."""
    rows = {**rows_by_run, "uniform+": rows_by_run["uniform"] + rows_by_run["uniform-5000"]}
    if reference is None:
        reference = reference_kind([r for rs in rows_by_run.values() for r in rs])
    series = {"uniform": ("uniform+", "uniform"), "hybrid": ("uniform", "hybrid")}
    series.update({f"{r}/{s}": (r, s) for r in _rounds(rows_by_run) for s in LEARNED})
    return Evaluation(rows, series, reference=reference)


def _uniform_far(rows_by_run) -> tuple[str, bool | None]:
    """Uniform at N = 5000 still above 1.5 normalized cost: the geometric mean of cost / reference over the
    problems it solves. Not testable against the best any run found, which includes uniform at 5000 itself
    (on every problem where it is the best it reads 1 by construction): it needs an independent reference."""
    ev = _evaluation(rows_by_run)
    n = FAR_N if ev.has("uniform", FAR_N) else int(ev.budgets["uniform"][-1])
    ratio = ev.reference_ratio("uniform", n)
    last = f"{_rounds(rows_by_run)[-1]}/learned:0.5"
    paired = ev.paired_cost("uniform", last, n, int(ev.budgets[last][-1]))
    text = (f"uniform at N = {n}: cost / best found {ratio.text(3)} ({ev.solved('uniform', n).text(percent=True)} "
            f"solved); paired cost against {last} at N = {int(ev.budgets[last][-1])}: {paired.text(3)}")
    if ev.reference == "best":
        return f"{text} — the reference includes the run judged", None
    return text, bool(ratio.value > FAR)


def _rounds_improve(rows_by_run) -> tuple[str, bool | None]:
    """Retraining dramatically improves sample complexity: samples-to-quality (within 5% on half the problems) of
    the last round's learned:0.5 against round 0's at least 2; 90% solved beside it."""
    ev = _evaluation(rows_by_run)
    rounds = _rounds(rows_by_run)
    first, last = f"{rounds[0]}/learned:0.5", f"{rounds[-1]}/learned:0.5"
    text, est = to_quality_text(ev, first, last, WITHIN_50)
    solved = to_quality_text(ev, first, last, SOLVED_90)[0]
    return f"{text}{straddle(est, DRAMATIC)}; {solved}", at_least(est, DRAMATIC)


def _beats_uniform(rows_by_run) -> tuple[str, bool | None]:
    """After retraining, learned sampling beats uniform: samples-to-quality of the last round's learned:0.5 against
    uniform above 1 for both qualities (where the budgets can tell), and its paired cost against uniform below 1 at
    every N both are run at."""
    ev = _evaluation(rows_by_run)
    last = f"{_rounds(rows_by_run)[-1]}/learned:0.5"
    qualities = [to_quality_text(ev, "uniform", last, q) for q in (WITHIN_50, SOLVED_90)]
    ns = [int(n) for n in ev.budgets[last] if ev.has("uniform", n)]
    paired = {n: ev.paired_cost(last, "uniform", n) for n in ns}
    by_quality = [at_least(e, 1.0 + 1e-9) for _, e in qualities]
    verdict = all_of([*(v for v in by_quality if v is not None),  # a quality both reach at the first budget: no say
                      *(at_most(e, 1.0 - 1e-9) for e in paired.values())])
    return (f"{'; '.join(t for t, _ in qualities)}; paired cost {last} / uniform — "
            + "; ".join(f"N = {n}: {e.text(3)}" for n, e in paired.items()), verdict)


def _distributions(out: Path, seed: int, n_samples: int, env_version: str = "v0") -> Path:
    """Fig. 14: each round's learned samples (λ = 1) on one held-out problem, robots in their colours, and the
    straight line from each robot's start to its goal."""
    env = gym.make(versioned_env(ENV_ID, env_version))
    env.reset(seed=int(seed))
    base = env.unwrapped
    problem = base.problem
    models = ROUND_MODELS_BY_VERSION[env_version]
    fig = Figure(figsize=(4 * len(models), 4.2), dpi=100)
    axes = fig.subplots(1, len(models))
    start, goal = problem.start.reshape(-1, 2), problem.goal.center.reshape(-1, 2)
    for i, (ax, name) in enumerate(zip(axes, models)):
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
    series = [(run, "learned:0.5", run) for run in _rounds(rows_by_run)] + [("uniform", "uniform", "uniform"),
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


def _figures(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
    return [_distributions(out, EVALUATION_SEED, 150 if quick else 600, env_version), _convergence(out, rows_by_run)]


ITERATIVE_RETRAINING = Experiment(
    name="iterative-retraining", figure="Figs. 14–15",
    summary="MultiRobot3 (three discs, 6-D): the learned sampler after each round of iterative retraining (four "
            "on v0, two on v1) against uniform and hybrid, FMT*.",
    runs=(Run("uniform", ENV_ID, ("uniform", "hybrid"), BUDGETS, quick_budgets=(50, 100),
              problems_by_version={"v1": V1_PROBLEMS}),
          Run("uniform-5000", ENV_ID, ("uniform",), (5000,), quick_budgets=(300,), problems_by_version={"v1": V1_PROBLEMS}),
          *(Run(name, ENV_ID, LEARNED, BUDGETS, model=model, quick_budgets=(50, 100),
                problems_by_version={"v1": V1_PROBLEMS},
                versions=tuple(v for v, rounds in ROUNDS_BY_VERSION.items() if name in rounds),
                models_by_version={v: models[i] for v, models in ROUND_MODELS_BY_VERSION.items()
                                   if v != "v0" and i < len(models)})
            for i, (name, model) in enumerate(zip(ROUNDS, ROUND_MODELS)))),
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
    notes_by_version={"v1": (
        "On v1 (`--env-version v1`): two rounds (v0: four) on 50 held-out problems (seeds 100000–100049; v0: 100). "
        "Round 0 (`multirobot3_round0_v1`) learned from 2000 non-trivial MultiRobot3-v1 problems (seeds 0–1999, one uniform "
        "FMT\\* run at N = 500; the issue asks for 5000), round 1 (`multirobot3_round1_v1`) from their union with 500 "
        "demonstrations planned with round 0's learned:0.5 on seeds 0–499 (`scripts/make_multirobot3_v1.sh`): the "
        "recipe had to fit a machine shared by eight, and the intervals are wider for the 50 problems.",
        "The demonstrations' own cost by round (`python benchmarks/demo_rounds.py data/mr3v1_r0 data/mr3v1_r1`, on "
        "seeds 0–499) is in benchmarks/RESULTS.md section 26.",
        "`multirobot3_v1` is round 1 (the same files as `multirobot3_round1_v1`): on validation seeds "
        "50000–50049 (learned:0.5, N = 200 and 1000) both rounds solved all 50; at N = 200 round 1 was within 5% of "
        "the best of uniform and both rounds on 50 against round 0's 45 (uniform 0), mean cost 1.485 against 1.498 "
        "(paired 0.992), and the two tie at N = 1000 (benchmarks/RESULTS.md section 26); no evaluation seed was "
        "used to choose it.")},
)

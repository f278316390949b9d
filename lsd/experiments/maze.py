"""The maze-generalization experiment (the paper's Fig. 13): train on one maze complexity, test on each.

Four models learn from demonstrations of one complexity each: ``maze_low``, ``maze_medium``,
``maze_high`` and ``maze_mixed`` (the paper's *All*: ``lsd/MazeMixed-v0`` draws the complexity per
problem with equal probability), the same number of problems each (``scripts/make_mazes.sh``).
Each is tested with FMT* and ``learned:0.5`` (the paper's λ; Fig. 13 states none) on held-out
problems of every complexity, against uniform sampling (*Rand.*): a model samples on a maze of
another complexity because the mazes are one env family
(:data:`lsd_envs.registration.ENV_FAMILIES`). The five runs on one test complexity share one
cost reference per problem (``cost_groups``), so their normalized costs compare across columns.
The paper's two 3 × 5 tables: success rate at 500 samples and normalized cost at 4000 samples, rows
the test complexity, columns the training complexity, drawn as ``maze_generalization.png`` (no per-run
convergence figures: each run has a few budgets). Success is read at N = 100 and 200 as well
(:data:`SUCCESS_NS`: at 500, uniform already solves almost every v0 maze), and ``claims.md`` gives
the tables of :mod:`lsd.measures`: solved at each of those budgets, within 5% of the reference at 4000
and the paired cost against uniform at 4000, with 95% bootstrap intervals. On v1 (the ``-v1`` mazes, whose
queries need the maze) the models are the ``_v1`` ones (``maze_low_v1``, ..., trained on -v1 problems;
``maze_mixed_v1`` on the three complexities' data together, ``scripts/make_mazes_v1.sh``), the runs stop at
:data:`V1_BUDGETS`, cost is read at N = 500, and each run has :data:`V1_PROBLEMS` held-out problems.

Example:
    >>> from lsd.experiments.maze import MAZE_GENERALIZATION, run_name
    >>> len(MAZE_GENERALIZATION.runs), run_name("high", "low")
    (15, 'high-from-low')
    >>> run = MAZE_GENERALIZATION.runs[2]
    >>> run.env_id, run.model, run.samplers, run.budgets
    ('lsd/MazeLow-v0', 'maze_medium', ('learned:0.5',), (100, 200, 500, 4000))
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from lsd.experiments.base import Claim, Experiment, Run, all_of, evaluation, table
from lsd.measures import Evaluation, at_least, at_most

__all__ = ["MAZE_GENERALIZATION", "TRAIN", "TEST", "grids", "run_name"]

#: test complexities (the tables' rows) and their env ids
TEST = {"low": "lsd/MazeLow-v0", "medium": "lsd/MazeMedium-v0", "high": "lsd/MazeHigh-v0"}
#: training complexities (the tables' learned columns): complexity -> (shipped model, column label)
TRAIN = {"low": ("maze_low", "Low"), "medium": ("maze_medium", "Medium"), "high": ("maze_high", "High"),
         "mixed": ("maze_mixed", "All")}
UNIFORM = "uniform"
LEARNED = "learned:0.5"
SUCCESS_N, COST_N = 500, 4000
#: the budgets success is read at (the paper's 500, and two where the v0 mazes still separate the samplers)
SUCCESS_NS = (100, 200, SUCCESS_N)
BUDGETS = (*SUCCESS_NS, COST_N)
QUICK_BUDGETS = (100, 200)
#: the budgets on v1 (``--env-version v1``): success at each, cost at the largest (N = 4000, or 1000, on 1500 runs
#: of 100 problems did not fit a shared machine's budget)
V1_BUDGETS = SUCCESS_NS
#: held-out problems per run on v1
V1_PROBLEMS = 100
#: "nearly the best": within this many points of success rate, and a paired cost at most this against every other
#: model
NEAR_SUCCESS, NEAR_COST = 0.03, 1.02


def run_name(test: str, train: str) -> str:
    """The run testing on ``test`` with the model of ``train`` (or ``"uniform"``)."""
    return f"{test}-uniform" if train == UNIFORM else f"{test}-from-{train}"


def _runs() -> tuple[Run, ...]:
    runs = []
    for test, env_id in TEST.items():
        v1 = {"budgets_by_version": {"v1": V1_BUDGETS}, "problems_by_version": {"v1": V1_PROBLEMS}}
        runs.append(Run(run_name(test, UNIFORM), env_id, (UNIFORM,), BUDGETS, "fmt", quick_budgets=QUICK_BUDGETS, **v1))
        runs += [Run(run_name(test, train), env_id, (LEARNED,), BUDGETS, "fmt", model, quick_budgets=QUICK_BUDGETS, **v1)
                 for train, (model, _) in TRAIN.items()]
    return tuple(runs)


def _columns() -> list[str]:
    return [*TRAIN, UNIFORM]


def grids(rows_by_run) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """The two tables, shape (3 test, 5 columns: the four models then uniform): success rate at N = 500 (else the
    smallest budget) and mean normalized cost (solved runs) at N = 4000 (else the largest), with those budgets
    ``(n_success, n_cost)``."""
    budgets = sorted({r["n_samples"] for rows in rows_by_run.values() for r in rows})
    n_success = SUCCESS_N if SUCCESS_N in budgets else budgets[0]
    n_cost = COST_N if COST_N in budgets else budgets[-1]
    success = np.full((len(TEST), len(_columns())), math.nan)
    cost = np.full_like(success, math.nan)
    for i, test in enumerate(TEST):
        for j, train in enumerate(_columns()):
            rows = rows_by_run[run_name(test, train)]
            spec = UNIFORM if train == UNIFORM else LEARNED
            success[i, j] = table(rows, spec, "success").get(n_success, math.nan)
            cost[i, j] = table(rows, spec, "cost").get(n_cost, math.nan)
    return success, cost, (n_success, n_cost)


def _labels() -> list[str]:
    return [label for _, label in TRAIN.values()] + ["Rand."]


def _series(test: str, train: str) -> str:
    return f"{run_name(test, train)}/{UNIFORM if train == UNIFORM else LEARNED}"


def _evaluation(rows_by_run, test: str) -> Evaluation:
    """The five runs on one test complexity: one reference per problem, the best any of them found."""
    return evaluation(rows_by_run, [run_name(test, train) for train in _columns()])


def _budgets(ev: Evaluation, label: str, wanted) -> list[int]:
    return [n for n in wanted if ev.has(label, n)]


def _cost_n(ev: Evaluation, label: str) -> int:
    """The budget cost is read at for ``label``: N = 4000 where it ran, else its largest (v1: 500)."""
    return COST_N if ev.has(label, COST_N) else int(max(ev.budgets[label]))


def _every_model_beats_uniform(rows_by_run) -> tuple[str, bool | None]:
    """All 12 model/test cells: solved at N = 100, 200 and 500 no lower than uniform's (both may be 100%) and
    paired cost against uniform at 4000 below 1."""
    s_ok, c_ok, verdicts, worst_s, worst_c = 0, 0, [], None, None
    for test in TEST:
        ev = _evaluation(rows_by_run, test)
        for train in TRAIN:
            a, u = _series(test, train), _series(test, UNIFORM)
            diffs = [ev.difference(a, u, n) for n in _budgets(ev, a, SUCCESS_NS)]
            cell_s = all_of(at_least(d, -1e-9) for d in diffs)
            n_cost = _cost_n(ev, a)
            paired = ev.paired_cost(a, u, n_cost) if ev.has(u, n_cost) else None
            cell_c = at_most(paired, 1.0 - 1e-9) if paired is not None else None
            s_ok += cell_s is True
            c_ok += cell_c is True
            verdicts += [cell_s, cell_c]
            if diffs:
                d = min(diffs, key=lambda e: e.value)
                worst_s = min(worst_s or (d, test, train), (d, test, train), key=lambda t: t[0].value)
            if paired is not None and paired.count:
                worst_c = max(worst_c or (paired, test, train), (paired, test, train), key=lambda t: t[0].value)
    text = f"solved ≥ uniform's at every N of {list(SUCCESS_NS)} run in {s_ok}/12 cells"
    if worst_s:
        text += f" (smallest difference {worst_s[0].text(2)}, {worst_s[1]} from {worst_s[2]})"
    n_cost = _cost_n(_evaluation(rows_by_run, next(iter(TEST))), _series(next(iter(TEST)), UNIFORM))
    text += f"; paired cost against uniform at N = {n_cost} below 1 in {c_ok}/12"
    if worst_c:
        text += f" (largest {worst_c[0].text(3)}, {worst_c[1]} from {worst_c[2]})"
    return text, all_of(verdicts)


def _same_complexity_best(rows_by_run) -> tuple[str, bool | None]:
    """On each test complexity the model trained on it is best or nearly among the four models: solved at 500
    within 3 points of the best model's, and paired cost at 4000 (v1: 500) against each other model at most
    1.02."""
    parts, verdicts = [], []
    for test in TEST:
        ev = _evaluation(rows_by_run, test)
        own = _series(test, test)
        others = [_series(test, t) for t in TRAIN if t != test]
        n = SUCCESS_N if ev.has(own, SUCCESS_N) else int(ev.budgets[own][-1])
        best = max(others, key=lambda o: ev.solved(o, n).value)
        ds = ev.difference(own, best, n)
        verdicts.append(at_least(ds, -NEAR_SUCCESS))
        line = f"{test}: solved at N = {n} {ds.text(2)} from the best other model"
        n_cost = _cost_n(ev, own)
        paired = [ev.paired_cost(own, o, n_cost) for o in others]
        worst = max(paired, key=lambda e: e.value)
        verdicts += [at_most(e, NEAR_COST) for e in paired]
        line += f", paired cost against the others at N = {n_cost} at most {worst.text(3)}"
        parts.append(line)
    return "same-complexity model — " + "; ".join(parts), all_of(verdicts)


def _low_to_high_weakest(rows_by_run) -> tuple[str, bool | None]:
    """On high-complexity problems the low-trained model is the weakest of the four models: solved at 500 no
    higher than any other's (ties count) and paired cost at 4000 (v1: 500) against each other model at least
    1."""
    ev = _evaluation(rows_by_run, "high")
    low = _series("high", "low")
    others = [_series("high", t) for t in TRAIN if t != "low"]
    n = SUCCESS_N if ev.has(low, SUCCESS_N) else int(ev.budgets[low][-1])
    diffs = [ev.difference(low, o, n) for o in others]
    verdicts = [at_most(d, 1e-9) for d in diffs]
    text = (f"high test problems, solved at N = {n}, low model minus Medium/High/All: "
            + ", ".join(d.text(2) for d in diffs))
    n_cost = _cost_n(ev, low)
    paired = [ev.paired_cost(low, o, n_cost) for o in others]
    verdicts += [at_least(e, 1.0) for e in paired]
    text += f"; paired cost low / Medium/High/All at N = {n_cost}: " + ", ".join(e.text(3) for e in paired)
    return text, all_of(verdicts)


def _markdown(rows_by_run) -> str:
    """Fig. 13's tables in Markdown with 95% intervals: solved at each budget of :data:`SUCCESS_NS` run, within 5%
    of the reference at 4000, and the paired cost against uniform at 4000 (the two at the largest budget run
    where 4000 was not: 500 on v1)."""
    evs = {test: _evaluation(rows_by_run, test) for test in TEST}
    first = next(iter(TEST))
    ran = [int(n) for n in evs[first].budgets[_series(first, UNIFORM)]]
    tables = [(f"Solved at {n} samples", n, lambda ev, test, train, n=n: ev.solved(_series(test, train), n)
               .text(percent=True)) for n in SUCCESS_NS if n in ran]
    n_cost = _cost_n(evs[first], _series(first, UNIFORM))
    tables += [(f"Within 5% of the reference at {n_cost} samples", n_cost,
                lambda ev, test, train: ev.within(_series(test, train), n_cost).text(percent=True)),
               (f"Paired cost against uniform at {n_cost} samples", n_cost,
                lambda ev, test, train: ev.paired_cost(_series(test, train), _series(test, UNIFORM), n_cost)
                .text(3))]
    out = []
    for title, n, cell in tables:
        out += [f"**{title}** (rows: test complexity; columns: training complexity, Rand. = uniform; 95% intervals)",
                "", "| test \\ train | " + " | ".join(_labels()) + " |", "|---" * (len(_labels()) + 1) + "|"]
        for test, ev in evs.items():
            cells = [cell(ev, test, train) if ev.has(_series(test, train), n) else "—" for train in _columns()]
            out.append(f"| {test} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def draw_tables(success, cost, budgets, fig: Figure | None = None) -> Figure:
    """Fig. 13: the two tables as annotated grids (rows test complexity, columns training complexity).

    Args:
        success, cost: arrays (3, 5), as :func:`grids` returns them.
        budgets: ``(n_success, n_cost)`` for the titles.
        fig: draw on this figure (a new one by default).
    """
    fig = fig or Figure(figsize=(11, 3.6), dpi=100)
    axes = fig.subplots(1, 2)
    for ax, grid, title, fmt, cmap in ((axes[0], success, f"Success rate at {budgets[0]} samples", "{:.2f}",
                                        "Greens"),
                                       (axes[1], cost, f"Normalized cost at {budgets[1]} samples", "{:.3f}",
                                        "Reds")):
        image = ax.imshow(grid, cmap=cmap, aspect="auto")
        for (i, j), v in np.ndenumerate(grid):
            dark = math.isfinite(v) and image.norm(v) > 0.6  # white on the dark end of the colour map
            ax.text(j, i, "—" if not math.isfinite(v) else fmt.format(v), ha="center", va="center", fontsize=10,
                    color="white" if dark else "black")
        ax.set_xticks(range(grid.shape[1]), _labels())
        ax.set_yticks(range(grid.shape[0]), [t.capitalize() for t in TEST])
        ax.set_xlabel("training complexity")
        ax.set_ylabel("test complexity")
        ax.set_title(title)
    fig.tight_layout()
    return fig


def _figure(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
    success, cost, budgets = grids(rows_by_run)
    path = Path(out) / "maze_generalization.png"
    draw_tables(success, cost, budgets).savefig(path)
    return [path]


MAZE_GENERALIZATION = Experiment(
    name="maze-generalization", figure="Fig. 13",
    summary="Mazes: models trained on low, medium, high and mixed complexity, each tested on every complexity "
            "against uniform, FMT* with learned:0.5.",
    runs=_runs(),
    claims=(Claim("every learned model outperforms uniform sampling on every test complexity, in success rate "
                  "and normalized cost", _every_model_beats_uniform),
            Claim("training on the test complexity gives the best (or nearly the best) performance",
                  _same_complexity_best),
            Claim("training on low and testing on high complexity is the weakest", _low_to_high_weakest)),
    figures=_figure,
    cost_groups=tuple(tuple(run_name(test, train) for train in _columns()) for test in TEST),
    tables=_markdown,
    convergence=False,  # two budgets per run: the figure is the two tables (maze_generalization.png)
    notes=("The five runs on one test complexity share one reference per problem: the best cost any of them "
           "found (within 5%, and `normalized_cost` in results.csv and the figure's mean over solved problems).",
           "Each model was trained on 600 problems (seeds 0–599 of its own env; mixed: lsd/MazeMixed-v0), "
           "demonstrations the best of 2 uniform FMT\\* runs at N = 1000: scripts/make_mazes.sh."),
    notes_by_version={"v1": (
        "The five runs on one test complexity share one reference per problem: the env's independent reference "
        "file (`--references`), or else the best cost any of them found.",
        "On v1 (`--env-version v1`) the models are `maze_low_v1`, `maze_medium_v1`, `maze_high_v1` and "
        "`maze_mixed_v1`: each learned from 2000 non-trivial problems of its own -v1 maze (seeds 0–1999, one "
        "uniform FMT\\* run at N = 1000), `maze_mixed_v1` from the union of the three complexities' 6000 (a model "
        "of lsd/MazeMixed-v1, whose problems are the three with equal probability); the recipe (a grid CNN, "
        "256-256, dropout 0.3, β 4e-3, early stopping on the held-out problems) was chosen on MazeHigh-v1's "
        "validation seeds 50000–50049 (`scripts/make_mazes_v1.sh`, benchmarks/RESULTS.md section 35).",
        f"On v1 the runs stop at N = 500 (budgets 100, 200, 500; N = 4000 takes about 6 s a plan) on {V1_PROBLEMS} "
        "held-out problems each; within 5% and the paired costs are read at N = 500 instead of 4000, an early "
        "reading of cost.")},
)

"""The maze-generalization experiment (the paper's Fig. 13): train on one maze complexity, test on each.

Four models learn from demonstrations of one complexity each: ``maze_low``, ``maze_medium``,
``maze_high`` and ``maze_mixed`` (the paper's *All*: ``lsd/MazeMixed-v0`` draws the complexity per
problem with equal probability), the same number of problems each (``scripts/make_mazes.sh``).
Each is tested with FMT* and ``learned:0.5`` (the paper's λ; Fig. 13 states none) on held-out
problems of every complexity, against uniform sampling (*Rand.*): a model samples on a maze of
another complexity because the mazes are one env family
(:data:`lsd_envs.registration.ENV_FAMILIES`). The five runs on one test complexity share one
cost reference per problem (``cost_groups``), so their normalized costs compare across columns.
The two 3 × 5 tables: success rate at 500 samples and normalized cost at 4000 samples, rows the
test complexity, columns the training complexity, drawn as ``maze_generalization.png`` (no per-run
convergence figures: each run has two budgets) and written into ``claims.md``.

Example:
    >>> from lsd.experiments.maze import MAZE_GENERALIZATION, run_name
    >>> len(MAZE_GENERALIZATION.runs), run_name("high", "low")
    (15, 'high-from-low')
    >>> run = MAZE_GENERALIZATION.runs[2]
    >>> run.env_id, run.model, run.samplers, run.budgets
    ('lsd/MazeLow-v0', 'maze_medium', ('learned:0.5',), (500, 4000))
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from lsd.experiments.base import Claim, Experiment, Run, number, table

__all__ = ["MAZE_GENERALIZATION", "TRAIN", "TEST", "grids", "run_name"]

#: test complexities (the tables' rows) and their env ids
TEST = {"low": "lsd/MazeLow-v0", "medium": "lsd/MazeMedium-v0", "high": "lsd/MazeHigh-v0"}
#: training complexities (the tables' learned columns): complexity -> (shipped model, column label)
TRAIN = {"low": ("maze_low", "Low"), "medium": ("maze_medium", "Medium"), "high": ("maze_high", "High"),
         "mixed": ("maze_mixed", "All")}
UNIFORM = "uniform"
LEARNED = "learned:0.5"
SUCCESS_N, COST_N = 500, 4000
BUDGETS = (SUCCESS_N, COST_N)
QUICK_BUDGETS = (50, 200)
#: "nearly the best": within this many points of success rate, or this much normalized cost, of the best model
NEAR_SUCCESS, NEAR_COST = 0.03, 0.02


def run_name(test: str, train: str) -> str:
    """The run testing on ``test`` with the model of ``train`` (or ``"uniform"``)."""
    return f"{test}-uniform" if train == UNIFORM else f"{test}-from-{train}"


def _runs() -> tuple[Run, ...]:
    runs = []
    for test, env_id in TEST.items():
        runs.append(Run(run_name(test, UNIFORM), env_id, (UNIFORM,), BUDGETS, "fmt", quick_budgets=QUICK_BUDGETS))
        runs += [Run(run_name(test, train), env_id, (LEARNED,), BUDGETS, "fmt", model, quick_budgets=QUICK_BUDGETS)
                 for train, (model, _) in TRAIN.items()]
    return tuple(runs)


def _columns() -> list[str]:
    return [*TRAIN, UNIFORM]


def grids(rows_by_run) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """The two tables, shape (3 test, 5 columns: the four models then uniform): success rate at the smaller
    budget and mean normalized cost (solved runs) at the larger, with those budgets ``(n_success, n_cost)``."""
    budgets = sorted({r["n_samples"] for rows in rows_by_run.values() for r in rows})
    n_success, n_cost = (SUCCESS_N, COST_N) if set(BUDGETS) <= set(budgets) else (budgets[0], budgets[-1])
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


def _every_model_beats_uniform(rows_by_run) -> tuple[str, bool | None]:
    """All 12 model/test cells: success at 500 no lower than uniform's (both may be 100%) and normalized cost
    at 4000 strictly lower than uniform's."""
    success, cost, (ns, nc) = grids(rows_by_run)
    s_ok = success[:, :-1] >= success[:, -1:] - 1e-9
    c_ok = cost[:, :-1] < cost[:, -1:]
    margin_s = np.min(success[:, :-1] - success[:, -1:])
    margin_c = np.min(cost[:, -1:] - cost[:, :-1])
    text = (f"success at N = {ns} ≥ uniform's in {int(s_ok.sum())}/12 cells (smallest margin {margin_s:+.2f}); "
            f"normalized cost at N = {nc} below uniform's in {int(c_ok.sum())}/12 (smallest margin "
            f"{number(margin_c)})")
    if not np.isfinite(cost).all():
        return text, None
    return text, bool(s_ok.all() and c_ok.all())


def _same_complexity_best(rows_by_run) -> tuple[str, bool | None]:
    """On each test complexity the model trained on it is best or nearly among the four models: success at 500
    within 3 points of the best model's, and normalized cost at 4000 within 0.02 of the best model's."""
    success, cost, _ = grids(rows_by_run)
    parts, ok = [], True
    for i, test in enumerate(TEST):
        j = list(TRAIN).index(test)
        ds, dc = success[i, j] - np.max(success[i, :-1]), cost[i, j] - np.min(cost[i, :-1])
        ok &= bool(ds >= -NEAR_SUCCESS - 1e-9 and dc <= NEAR_COST + 1e-9)
        parts.append(f"{test}: {ds:+.2f} success, {number(dc)} cost from the best model")
    if not np.isfinite(cost).all():
        return "; ".join(parts), None
    return "same-complexity model — " + "; ".join(parts), ok


def _low_to_high_weakest(rows_by_run) -> tuple[str, bool | None]:
    """On high-complexity problems the low-trained model is the weakest of the four models: the lowest success
    at 500 (ties count) and the highest normalized cost at 4000."""
    success, cost, (ns, nc) = grids(rows_by_run)
    i, j = list(TEST).index("high"), list(TRAIN).index("low")
    row_s, row_c = success[i, :-1], cost[i, :-1]
    text = (f"high test problems, models Low/Medium/High/All: success at N = {ns} "
            + "/".join(f"{v:.2f}" for v in row_s) + f", normalized cost at N = {nc} "
            + "/".join(number(v) for v in row_c))
    if not np.isfinite(row_c).all():
        return text, None
    return text, bool(row_s[j] <= row_s.min() + 1e-9 and row_c[j] >= row_c.max() - 1e-12)


def _markdown(rows_by_run) -> str:
    """The two 3 × 5 tables of Fig. 13 in Markdown."""
    success, cost, (ns, nc) = grids(rows_by_run)
    out = []
    for title, grid, fmt in ((f"Success rate at {ns} samples", success, "{:.2f}"),
                             (f"Normalized cost at {nc} samples (solved problems)", cost, "{:.3f}")):
        out += [f"**{title}** (rows: test complexity; columns: training complexity, Rand. = uniform)", "",
                "| test \\ train | " + " | ".join(_labels()) + " |", "|---" * (len(_labels()) + 1) + "|"]
        out += [f"| {test} | " + " | ".join("—" if not math.isfinite(v) else fmt.format(v) for v in grid[i]) + " |"
                for i, test in enumerate(TEST)]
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


def _figure(out: Path, rows_by_run, quick: bool) -> list[Path]:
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
    notes=("Normalized cost: cost / the best cost any of the five runs on that test complexity found for the "
           "problem (the runs of one row share a reference); the mean is over solved problems.",
           "Each model was trained on 600 problems (seeds 0–599 of its own env; mixed: lsd/MazeMixed-v0), "
           "demonstrations the best of 2 uniform FMT\\* runs at N = 1000: scripts/make_mazes.sh."),
)

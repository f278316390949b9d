"""The frame of a paper experiment: evaluation runs, figures and claims, run by :func:`run_experiment`.

An :class:`Experiment` is data: the ``lsd evaluate`` runs it needs (:class:`Run`: env,
planner, samplers, budgets, held-out problems, a shipped model), the paper's claims it
checks (:class:`Claim`: the claim in words and a measure on the rows) and the figures
it draws. :func:`run_experiment` runs each evaluation through :func:`lsd.evaluate.run_evaluation`
(so on the one job runner: parallel, resumable per problem, clean Ctrl-C) into
``OUT/runs/<run>/``, then writes ``OUT/results.csv`` (the ``lsd evaluate`` columns plus
``run``), the figures and ``OUT/claims.md`` (claim, our figure on held-out problems,
the verdict, the exact commands and model hashes). ``quick=True`` shrinks problems and
budgets only: the same code path, small enough for the test suite.

Example:
    >>> from lsd.experiments import EXPERIMENTS
    >>> geometric = EXPERIMENTS["geometric"]
    >>> [(run.name, run.planner, run.samplers) for run in geometric.runs][0]
    ('fmt', 'fmt', ('uniform', 'hybrid', 'learned:0.5'))
    >>> geometric.runs[0].config(Path("out"), quick=True, workers=1).budgets
    [50, 200]

    (``tests/lsd/test_experiments.py`` runs every quick form through ``lsd experiment``.)
"""

from __future__ import annotations

import csv
import io
import json
import math
import shlex
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lsd.evaluate import EvalConfig, run_evaluation
from lsd.outputs import check_output_dir
from lsd.plots import plot_convergence
from lsd.results import COLUMNS, add_normalized_cost
from lsd.shipped import MODELS, shipped_model_dir
from planners.core.files import atomic_write_bytes
from planners.errors import InvalidInput

__all__ = ["Claim", "Experiment", "Run", "run_experiment", "write_index"]

#: held-out problems of every experiment: seeds never used for training (0..9999) or model selection (50000+)
EVALUATION_SEED = 100_000


@dataclass(frozen=True)
class Run:
    """One ``lsd evaluate`` run of an experiment.

    Attributes:
        name: the run's name (a folder under ``OUT/runs``).
        env_id: the env.
        samplers: sampler specs.
        budgets: sample budgets N (full run).
        planner: a planner name.
        model: a shipped model's name (:data:`lsd.shipped.MODELS`), or None.
        problems: held-out problems (full run).
        quick_budgets: budgets of the quick form.
        quick_problems: problems of the quick form.
    """

    name: str
    env_id: str
    samplers: tuple[str, ...]
    budgets: tuple[int, ...]
    planner: str = "fmt"
    model: str | None = None
    problems: int = 100
    quick_budgets: tuple[int, ...] = (50, 200)
    quick_problems: int = 2

    def config(self, out: Path, quick: bool, workers: int) -> EvalConfig:
        model = None if self.model is None else str(shipped_model_dir(self.model))
        return EvalConfig(env_id=self.env_id, samplers=list(self.samplers),
                          budgets=list(self.quick_budgets if quick else self.budgets),
                          problems=self.quick_problems if quick else self.problems, planner=self.planner,
                          first_seed=EVALUATION_SEED, model=model, workers=workers, out=str(out / "runs" / self.name),
                          plots=False)  # the experiment draws convergence-<run>.png itself

    def command(self, config: EvalConfig) -> str:
        args = ["lsd", "evaluate", "--env", config.env_id, "--planner", config.planner, "--samplers",
                ",".join(config.samplers), "--samples", ",".join(map(str, config.budgets)), "--problems",
                str(config.problems), "--first-seed", str(config.first_seed), "--out", config.out]
        if self.model is not None:
            args += ["--model", f"lsd/models/{self.model}"]  # the shipped model, from a checkout's root
        return shlex.join(args)


@dataclass(frozen=True)
class Claim:
    """A claim of the paper and how we measure it.

    Attributes:
        text: the paper's claim, in words.
        measure: rows by run name -> (our figure in words, verdict: True, False or None when
            the rows cannot decide it).
    """

    text: str
    measure: Callable[[dict[str, list[dict]]], tuple[str, bool | None]]


@dataclass(frozen=True)
class Experiment:
    """A paper experiment: its runs, claims and extra figures.

    Attributes:
        name: the ``lsd experiment`` name.
        figure: the paper's figure numbers.
        summary: one line for ``lsd experiment list``.
        runs: the evaluations.
        claims: the claims checked.
        figures: extra figures: ``(out, rows by run, quick) -> [written paths]``.
        notes: lines added below the commands in ``claims.md``.
        cost_groups: groups of runs on the same env and held-out problems whose ``normalized_cost`` shares one
            reference, the best cost any run of the group found for the problem (``results.csv`` then compares
            across those runs); a run in no group is normalized by its own best, as ``lsd evaluate`` does.
        tables: extra Markdown for ``claims.md`` below the claims (tables of the paper's figure), from the rows.
        convergence: draw ``convergence-<run>.png`` for each run (off where the paper's figure is a table over
            many runs of two budgets each, as in the maze experiment).
    """

    name: str
    figure: str
    summary: str
    runs: tuple[Run, ...]
    claims: tuple[Claim, ...] = ()
    figures: Callable[[Path, dict[str, list[dict]], bool], list[Path]] | None = None
    notes: tuple[str, ...] = field(default=())
    cost_groups: tuple[tuple[str, ...], ...] = ()
    tables: Callable[[dict[str, list[dict]]], str] | None = None
    convergence: bool = True


def _write_rows(path: Path, rows_by_run: dict[str, list[dict]]) -> None:
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=[*COLUMNS, "run"])
    writer.writeheader()
    for run, rows in rows_by_run.items():
        for row in rows:
            writer.writerow({**{k: row.get(k, "") for k in COLUMNS}, "run": run})
    atomic_write_bytes(path, buf.getvalue().encode())


def _model_hash(model: str | None) -> str:
    if model is None:
        return "—"
    config = json.loads((shipped_model_dir(model) / "config.json").read_text())
    return f"`{model}` (sha256 {config['tensors']['sha256'][:16]}…)"


def _verdict(value: bool | None) -> str:
    return {True: "holds", False: "does not hold", None: "undecided"}[value]


def run_experiment(experiment: Experiment, out, *, quick: bool = False, workers: int = 1,
                   progress: bool = True, overwrite: bool = False) -> dict:
    """Run (or resume) ``experiment`` into ``out``; see the module docstring.

    A run whose folder holds another evaluation (other settings, or a model retrained since) is refused unless
    ``overwrite``, which discards that run's finished problems and starts it again.

    Returns:
        ``{"rows": rows by run, "claims": [(claim, figure, verdict)], "figures": [paths]}``.
    """
    if not isinstance(experiment, Experiment):
        raise InvalidInput("experiment", "an Experiment (see lsd.experiments.EXPERIMENTS)", experiment)
    out = check_output_dir(out, "out")
    out.mkdir(parents=True, exist_ok=True)
    rows_by_run: dict[str, list[dict]] = {}
    commands = []
    for run in experiment.runs:
        if run.model is not None and run.model not in MODELS:
            raise InvalidInput("model", f"a shipped model ({sorted(MODELS)})", run.model)
        config = run.config(out, quick, workers)
        commands.append((run, run.command(config)))
        rows_by_run[run.name] = run_evaluation(config, progress=progress, overwrite=overwrite)
    for group in experiment.cost_groups:
        add_normalized_cost([row for name in group for row in rows_by_run[name]])
    _write_rows(out / "results.csv", rows_by_run)
    figures = []
    for name, rows in rows_by_run.items() if experiment.convergence else ():
        path = out / f"convergence-{name}.png"
        plot_convergence(rows, path, title=f"{experiment.name}: {name}")
        figures.append(path)
    if experiment.figures is not None:
        figures += experiment.figures(out, rows_by_run, quick)
    claims = [(claim, *claim.measure(rows_by_run)) for claim in experiment.claims]
    (out / "claims.md").write_text(claims_markdown(experiment, claims, commands, quick, rows_by_run))
    return {"rows": rows_by_run, "claims": [(c.text, fig, ok) for c, fig, ok in claims], "figures": figures}


def claims_markdown(experiment: Experiment, claims, commands, quick: bool, rows_by_run=None) -> str:
    """The claims table with the commands that produced the rows and the models' hashes."""
    problems = sorted({(r.env_id, r.quick_problems if quick else r.problems) for r, _ in commands})
    lines = [f"# {experiment.name} (paper {experiment.figure})", "", experiment.summary, "",
             "Held-out problems: " + "; ".join(f"{env} seeds {EVALUATION_SEED}–{EVALUATION_SEED + n - 1}"
                                               for env, n in problems)
             + (" — **quick form** (a smoke run, not a measurement)" if quick else ""), "",
             "| claim (paper) | measured here | verdict |", "|---|---|---|"]
    for claim, figure, verdict in claims:
        lines.append(f"| {claim.text} | {figure} | {_verdict(verdict)} |")
    if experiment.tables is not None:
        lines += ["", experiment.tables(rows_by_run).rstrip("\n")]
    lines += ["", "Commands (one per run; `lsd experiment` runs them all):", ""]
    for run, command in commands:
        lines.append(f"- `{run.name}`: `{command}` — model {_model_hash(run.model)}")
    lines += [f"- {note}" for note in experiment.notes]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ measures the experiments share
def table(rows: list[dict], sampler: str, value: str) -> dict[int, float]:
    """Per budget, ``success`` rate or mean ``normalized_cost`` (solved runs) of one sampler."""
    out: dict[int, float] = {}
    for n in sorted({r["n_samples"] for r in rows if r["sampler"] == sampler}):
        rs = [r for r in rows if r["sampler"] == sampler and r["n_samples"] == n]
        if value == "success":
            out[n] = float(np.mean([r["success"] for r in rs]))
        else:
            costs = [r["normalized_cost"] for r in rs if r["success"] and math.isfinite(r["normalized_cost"])]
            out[n] = float(np.mean(costs)) if costs else math.nan
    return out


def first_budget(success: dict[int, float], level: float) -> int | None:
    """The smallest budget N whose success rate reaches ``level`` (None if none does)."""
    return next((n for n in sorted(success) if success[n] >= level - 1e-9), None)


def number(value: float, digits: int = 3) -> str:
    """A measured figure for a claims table: ``digits`` decimals, or an em dash when not finite."""
    return "—" if not math.isfinite(value) else f"{value:.{digits}f}"


def median_time(rows: list[dict], sampler: str, n: int) -> float:
    """Median ``time_s`` of one sampler at budget ``n``."""
    times = [r["time_s"] for r in rows if r["sampler"] == sampler and r["n_samples"] == n]
    return float(np.median(times)) if times else math.nan


def write_index(root, experiments) -> Path:
    """``root/README.md``: every experiment's claims table (from its ``claims.md`` under ``root``), on one page."""
    root = Path(root)
    parts = ["# The paper's experiments: claims and what we measured", "",
             "Each section is the `claims.md` of `lsd experiment NAME --out docs/experiments/NAME`; every number in it",
             "comes from that folder's `results.csv` (held-out problems only, seeds 100000+).", ""]
    for experiment in experiments:
        path = root / experiment.name / "claims.md"
        if not path.is_file():
            parts += [f"## {experiment.name} (paper {experiment.figure})", "", "Not run yet.", ""]
            continue
        text = path.read_text().splitlines()
        parts += ["#" + text[0]] + text[1:] + [""]
        parts += ["Figures: " + ", ".join(f"[{p.name}]({experiment.name}/{p.name})"
                                           for p in sorted((root / experiment.name).glob("*.png"))), ""]
    out = root / "README.md"
    atomic_write_bytes(out, "\n".join(parts).encode())
    return out

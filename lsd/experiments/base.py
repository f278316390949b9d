"""The frame of a paper experiment: evaluation runs, figures and claims, run by :func:`run_experiment`.

An :class:`Experiment` is data: the ``lsd evaluate`` runs it needs (:class:`Run`: env,
planner, samplers, budgets, held-out problems, a shipped model), the paper's claims it
checks (:class:`Claim`: the claim in words and a measure on the rows) and the figures
it draws. :func:`run_experiment` runs each evaluation through :func:`lsd.evaluate.run_evaluation`
(so on the one job runner: parallel, resumable per problem, clean Ctrl-C) into
``OUT/runs/<run>/``, then writes ``OUT/results.csv`` (the ``lsd evaluate`` columns plus
``run``), the figures and ``OUT/claims.md`` (claim, our figure on held-out problems,
the verdict, the exact commands and model hashes). ``quick=True`` shrinks problems and
budgets only: the same code path, small enough for the test suite. ``claims_only=True`` reads
``OUT/results.csv`` back instead of running anything and writes ``claims.md`` again (the claims of
committed results, re-measured).

Claims are measured with :mod:`lsd.measures` (paired cost, within 5%, samples- and
time-to-quality, each with a 95% bootstrap interval over problems); a verdict is "holds",
"does not hold" or "not testable at these budgets". Beside every table ``claims.md`` prints the
**trivial share** of the problems: those whose start connects straight to a goal state
(:func:`lsd_envs.nontrivial.direct_connection_free`), which every sampler solves with that one edge.

**Env versions.** :func:`for_version` maps an experiment onto other ids of its envs
(``"v1"``: ``lsd/Geometric2D-v0`` -> ``lsd/Geometric2D-v1``, the non-trivial problem families) and
its models onto ``NAME_v1`` where such a model ships (the v0 model otherwise); :func:`run_experiment`
refuses, before any work, an id not registered and a model that cannot sample for its run's env
(:func:`wrappers.samplers.check_model_dir`: another env family, or conditioning of another size).

**The RL arm.** Every env of the runs that has a shipped RL policy (:mod:`lsd.experiments.rl_arm`) adds
an RL run (``rl``) to ``results.csv``: one rollout row per held-out problem for ``rl:<algo>`` and for
``controller:straight``, and ``claims.md`` a three-way table (learned vs uniform vs RL on the same
problems). ``rl_only=True`` makes those rows alone for the ``results.csv`` already in ``OUT`` (the
planner rows are kept byte for byte) and writes ``claims.md`` again.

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
import functools
import io
import json
import math
import re
import shlex
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from lsd.evaluate import EvalConfig, run_evaluation
from lsd.experiments.rl_arm import check_rl_arm, rl_arm_rows, rl_policy_name, rl_run_names, three_way_table
from lsd.measures import RESAMPLES, SEED, Estimate, Evaluation, Quality
from lsd.outputs import check_output_dir
from lsd.plots import plot_convergence
from lsd.reference import load_reference, reference_digest, reference_summary
from lsd.results import COLUMNS, add_normalized_cost, read_results
from lsd.shipped import MODELS, shipped_model_dir
from lsd_envs.nontrivial import direct_connection_free
from lsd_envs.registration import ENVS, make_env
from planners.core.files import atomic_write_bytes
from planners.errors import DatasetError, InvalidInput, ModelFileError
from wrappers.samplers import check_model_dir

__all__ = ["ENV_VERSIONS", "Claim", "Experiment", "Run", "for_version", "run_experiment", "write_index"]

#: the env versions an experiment runs on: its own ids (v0) and their non-trivial problem families (v1)
ENV_VERSIONS = ("v0", "v1")
#: how claims.md writes a verdict
VERDICTS = {True: "holds", False: "does not hold", None: "not testable at these budgets"}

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
        budgets_by_version: budgets of the full run on other env versions (:func:`for_version`), where they
            differ from ``budgets``.
        problems_by_version: problems of the full run on other env versions, where they differ from ``problems``.
        versions: the env versions the run belongs to (None: every one); :func:`for_version` drops it elsewhere.
        models_by_version: the shipped model on other env versions, where it is not ``MODEL_version``.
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
    budgets_by_version: dict[str, tuple[int, ...]] = field(default_factory=dict)
    problems_by_version: dict[str, int] = field(default_factory=dict)
    versions: tuple[str, ...] | None = None
    models_by_version: dict[str, str] = field(default_factory=dict)

    def config(self, out: Path, quick: bool, workers: int, references: Path | None = None) -> EvalConfig:
        model = None if self.model is None else str(shipped_model_dir(self.model))
        reference = None if references is None else str(reference_file(references, self.env_id))
        return EvalConfig(env_id=self.env_id, samplers=list(self.samplers),
                          budgets=list(self.quick_budgets if quick else self.budgets),
                          problems=self.quick_problems if quick else self.problems, planner=self.planner,
                          first_seed=EVALUATION_SEED, model=model, workers=workers, out=str(out / "runs" / self.name),
                          plots=False,  # the experiment draws convergence-<run>.png itself
                          reference=reference)

    def command(self, config: EvalConfig) -> str:
        args = ["lsd", "evaluate", "--env", config.env_id, "--planner", config.planner, "--samplers",
                ",".join(config.samplers), "--samples", ",".join(map(str, config.budgets)), "--problems",
                str(config.problems), "--first-seed", str(config.first_seed), "--out", config.out]
        if config.reference is not None:
            args += ["--reference", config.reference]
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


def reference_file(references: Path, env_id: str) -> Path:
    """The reference file of ``env_id`` in the folder ``references``: ``NAME.json`` for ``lsd/NAME``.

    Raises:
        InvalidInput: on ``references`` when the file is missing (the message gives the command that makes it).
    """
    path = Path(references) / f"{env_id.split('/')[-1]}.json"
    if not path.is_file():
        raise InvalidInput("references", f"a folder holding {path.name} for {env_id} (make it with `lsd reference "
                           f"--env {env_id} --problems 100 --first-seed {EVALUATION_SEED} --out {path}`)",
                           f"{references}: no {path.name}")
    return path


def versioned_env(env_id: str, version: str) -> str:
    """``env_id`` with its version suffix replaced: ``versioned_env("lsd/Chain8-v0", "v1") == "lsd/Chain8-v1"``."""
    return re.sub(r"-v\d+$", f"-{version}", env_id)


def versioned_model(model: str | None, version: str) -> str | None:
    """The shipped model a run on ``version`` uses: ``MODEL_vN`` where it ships, ``model`` itself otherwise."""
    if model is None or version == ENV_VERSIONS[0]:
        return model
    return f"{model}_{version}" if f"{model}_{version}" in MODELS else model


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
        env_version: the version of the runs' env ids (:func:`for_version`); figures get it as ``env_version``.
        notes_by_version: ``notes`` on other env versions, where they differ.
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
    env_version: str = "v0"
    notes_by_version: dict[str, tuple[str, ...]] = field(default_factory=dict)


def for_version(experiment: Experiment, version: str) -> Experiment:
    """``experiment`` on the ``version`` ids of its envs (and ``MODEL_version`` models where they ship).

    Raises:
        InvalidInput: an unknown version.
    """
    if version not in ENV_VERSIONS:
        raise InvalidInput("env_version", f"one of {list(ENV_VERSIONS)}", version)
    if version == experiment.env_version:
        return experiment
    runs = tuple(replace(run, env_id=versioned_env(run.env_id, version),
                         model=run.models_by_version.get(version, versioned_model(run.model, version)),
                         budgets=run.budgets_by_version.get(version, run.budgets),
                         problems=run.problems_by_version.get(version, run.problems))
                 for run in experiment.runs if run.versions is None or version in run.versions)
    kept = {run.name for run in runs}
    cost_groups = tuple(tuple(name for name in group if name in kept) for group in experiment.cost_groups)
    figures = experiment.figures
    if figures is not None:
        figures = functools.partial(getattr(figures, "func", figures), env_version=version)
    return replace(experiment, runs=runs, figures=figures, env_version=version, cost_groups=cost_groups,
                   notes=experiment.notes_by_version.get(version, experiment.notes))


def unregistered_envs(experiment: Experiment) -> list[str]:
    """The env ids of ``experiment``'s runs that are not registered (yet), in run order."""
    return list(dict.fromkeys(run.env_id for run in experiment.runs if run.env_id not in ENVS))


def _check_runs(experiment: Experiment) -> None:
    """Refuse, before any work, an env id not registered and a model that cannot sample for its run's env."""
    missing = unregistered_envs(experiment)
    if missing:
        raise InvalidInput("env_version", f"an env version whose ids are all registered ({experiment.name} on "
                           f"{experiment.env_version} needs {', '.join(dict.fromkeys(r.env_id for r in experiment.runs))})",
                           f"{experiment.env_version}: not registered yet: {', '.join(missing)}")
    for env_id in rl_run_names(run.env_id for run in experiment.runs).values():
        check_rl_arm(env_id)
    checked = set()
    for run in experiment.runs:
        if run.model is None or (run.model, run.env_id) in checked:
            continue
        if run.model not in MODELS:
            raise InvalidInput("model", f"a shipped model ({sorted(MODELS)})", run.model)
        try:
            check_model_dir(shipped_model_dir(run.model), run.env_id, seed=EVALUATION_SEED)
        except ModelFileError as err:
            raise InvalidInput("env_version", f"models that can sample for the {experiment.env_version} envs (run "
                               f"{run.name!r} on {run.env_id})", f"model {run.model!r}: {err}") from None
        checked.add((run.model, run.env_id))


@functools.cache
def _env(env_id: str):
    with warnings.catch_warnings():  # gymnasium's "out of date" note on a -v0 id: these are the problems judged
        warnings.simplefilter("ignore", DeprecationWarning)
        return make_env(env_id)


@functools.cache
def problem_is_trivial(env_id: str, seed: int) -> bool:
    """Whether the problem ``env_id`` draws for ``seed`` is solved by its direct connection (one edge)."""
    env = _env(env_id)
    env.reset(seed=int(seed))
    return direct_connection_free(env.unwrapped.problem)


def trivial_share(env_id: str, rows: Sequence[dict]) -> tuple[int, int]:
    """``(trivial, problems)`` among the problems of ``rows`` (their ``trivial`` column where they carry one,
    else :func:`problem_is_trivial` of their ``seed``)."""
    flags = {}
    for r in rows:
        if r["problem"] not in flags:
            given = r.get("trivial")
            flags[r["problem"]] = bool(given) if isinstance(given, bool) else problem_is_trivial(env_id, int(r["seed"]))
    return sum(flags.values()), len(flags)


def trivial_line(experiment: Experiment, rows_by_run: dict[str, list[dict]]) -> str:
    """The trivial share of each env's problems, in one line (printed beside every table of ``claims.md``)."""
    parts = []
    for env_id in dict.fromkeys(run.env_id for run in experiment.runs):
        rows = [r for run in experiment.runs if run.env_id == env_id for r in rows_by_run.get(run.name, ())]
        if rows:
            k, n = trivial_share(env_id, rows)
            parts.append(f"{env_id} {k}/{n} ({k / n:.0%})")
    return ("Trivial share (problems whose start connects straight to a goal state: every sampler returns that "
            "one edge): " + "; ".join(parts))


def evaluation(rows_by_run: dict[str, list[dict]], runs: Sequence[str], reference: str | None = None) -> Evaluation:
    """An :class:`~lsd.measures.Evaluation` of every sampler of ``runs``: series ``"RUN/SAMPLER"``, or just
    ``"SAMPLER"`` when ``runs`` is one run. The reference (None: :func:`reference_kind` of the rows) is
    ``"column"`` when every row was normalized by an independent reference file, else ``"best"`` (the best
    any of those runs found)."""
    series = {}
    for run in runs:
        for sampler in dict.fromkeys(r["sampler"] for r in rows_by_run[run]):
            series[sampler if len(runs) == 1 else f"{run}/{sampler}"] = (run, sampler)
    if reference is None:
        reference = reference_kind([r for run in runs for r in rows_by_run[run]])
    return Evaluation(rows_by_run, series, reference=reference)


def reference_kind(rows: Sequence[dict]) -> str:
    """``"column"`` when every row's ``normalized_cost`` divides by an independent reference file (its
    ``reference`` column starts with ``file:``), else ``"best"``."""
    rows = list(rows)
    return "column" if rows and all(str(r.get("reference", "")).startswith("file:") for r in rows) else "best"


def renormalize_by_references(experiment: Experiment, out: Path, rows_by_run: dict[str, list[dict]],
                              references) -> None:
    """Normalize the rows of every run of ``experiment`` (and of its RL runs in ``rows_by_run``) by its env's
    reference file in ``references`` (:func:`reference_file`; in place, ``reference`` = ``file:<sha256 prefix>``),
    and write ``out/results.csv`` again with those rows' ``normalized_cost`` and ``reference`` replaced (every
    other field and line as it was).

    Raises:
        InvalidInput: on ``references``: a file missing, or made for other problems than the rows'.
    """
    changed = {}
    runs = {run.name: run.env_id for run in experiment.runs}
    runs.update({name: env_id for name, env_id in experiment_rl_runs(experiment).items() if name in rows_by_run})
    for name, env_id in runs.items():
        path = reference_file(references, env_id)
        rows = rows_by_run[name]
        costs = load_reference(path, env_id, sorted({int(r["seed"]) for r in rows}), field="references")
        add_normalized_cost(rows, reference=costs, reference_label="file:" + reference_digest(path)[:16])
        changed.update({(name, str(r["problem"]), r["sampler"], str(r["n_samples"])): r for r in rows})
    lines = (out / "results.csv").read_bytes().decode().splitlines(keepends=True)
    header = next(csv.reader(io.StringIO(lines[0])))
    at = {k: header.index(k) for k in ("run", "problem", "sampler", "n_samples", "normalized_cost", "reference")}
    kept = [lines[0]]
    for line in lines[1:]:
        fields = next(csv.reader(io.StringIO(line)))
        row = changed.get(tuple(fields[at[k]] for k in ("run", "problem", "sampler", "n_samples")))
        if row is None:
            kept.append(line)
            continue
        fields[at["normalized_cost"]], fields[at["reference"]] = str(row["normalized_cost"]), row["reference"]
        buf = io.StringIO(newline="")
        csv.writer(buf, lineterminator="\r\n" if line.endswith("\r\n") else "\n").writerow(fields)
        kept.append(buf.getvalue())
    atomic_write_bytes(out / "results.csv", "".join(kept).encode())


def to_quality_text(ev: Evaluation, base: str, other: str, quality: Quality, on_time: bool = False) -> tuple[str, Estimate]:
    """Samples-to-quality (or time-to-quality) of ``other`` against the baseline ``base``, in words, and its
    estimate."""
    est = ev.time_to_quality(base, other, quality) if on_time else ev.samples_to_quality(base, other, quality)
    nb, no = ev.budget_to_quality(base, quality)[1], ev.budget_to_quality(other, quality)[1]
    what = "time-to-quality" if on_time else "samples-to-quality"
    return f"{quality.label}: N({base}) {nb}, N({other}) {no}; {what} {est.text(1)}", est


def straddle(est: Estimate, threshold: float) -> str:
    """`` (interval spans THRESHOLD)`` when the estimate's interval holds ``threshold``, else nothing."""
    return f" (interval spans {threshold:g})" if est.straddles(threshold) else ""


def all_of(verdicts) -> bool | None:
    """False if any verdict is False, else None if any is None, else True (and None for no verdicts)."""
    verdicts = list(verdicts)
    if not verdicts or any(v is None for v in verdicts if v is not False):
        return False if False in verdicts else None
    return False if False in verdicts else True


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
    return VERDICTS[value]


def read_rows(path: Path, experiment: Experiment) -> dict[str, list[dict]]:
    """An experiment's ``results.csv`` split by its ``run`` column, every run of ``experiment`` present.

    Raises:
        DatasetError: an unreadable file, or one without some run's rows.
    """
    rows_by_run: dict[str, list[dict]] = {run.name: [] for run in experiment.runs}
    rl_runs = {name: [] for name in experiment_rl_runs(experiment)}
    for row in read_results(path):
        for runs in (rows_by_run, rl_runs):
            if row.get("run") in runs:
                runs[row["run"]].append(row)
    empty = [name for name, rows in rows_by_run.items() if not rows]
    if empty:
        raise DatasetError(f"{path}: expected the rows of every run of {experiment.name} "
                           f"({', '.join(rows_by_run)}), got none for {', '.join(empty)}")
    return {**rows_by_run, **{name: rows for name, rows in rl_runs.items() if rows}}


def experiment_rl_runs(experiment: Experiment) -> dict[str, str]:
    """The experiment's RL runs: name -> env id (:func:`lsd.experiments.rl_arm.rl_run_names`)."""
    return rl_run_names(run.env_id for run in experiment.runs)


def _add_rl_rows(experiment: Experiment, out: Path, rows_by_run: dict[str, list[dict]], references) -> None:
    """Roll out every RL run's actors on the problems the planner runs of its env have (in place)."""
    for name, env_id in experiment_rl_runs(experiment).items():
        planner_rows = [r for run in experiment.runs if run.env_id == env_id for r in rows_by_run.get(run.name, ())]
        problems = len({r["problem"] for r in planner_rows})
        reference = None if references is None else reference_file(references, env_id)
        rows_by_run[name] = rl_arm_rows(env_id, problems, planner_rows, first_seed=EVALUATION_SEED,
                                        reference_file=reference)


def _merge_rl_rows(path: Path, experiment: Experiment, rows_by_run: dict[str, list[dict]]) -> None:
    """Rewrite ``path`` with its lines of every other run as they are and the RL runs' rows (in its header's
    columns) after them, replacing RL rows it held: those of the RL runs' names, and any row of planner ``rl``
    under another name (an RL run renamed since, e.g. ``rl`` -> ``rl-NAME`` when a second env got a policy)."""
    lines = path.read_bytes().decode().splitlines(keepends=True)
    header = next(csv.reader(io.StringIO(lines[0])))
    rl_names = set(experiment_rl_runs(experiment))
    planner = header.index("planner") if "planner" in header else None

    def is_rl(line: str) -> bool:
        fields = next(csv.reader(io.StringIO(line)), [""])
        return fields[-1] in rl_names or (planner is not None and len(fields) > planner and fields[planner] == "rl")

    kept = [line for line in lines[1:] if not is_rl(line)]
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=header, lineterminator="\r\n" if lines[0].endswith("\r\n") else "\n")
    for name in experiment_rl_runs(experiment):
        for row in rows_by_run.get(name, ()):
            writer.writerow({**{k: row.get(k, "") for k in header if k != "run"}, "run": name})
    atomic_write_bytes(path, ("".join([lines[0], *kept]) + buf.getvalue()).encode())


def _rl_command(experiment: Experiment, out: Path, references) -> str:
    args = ["lsd", "experiment", experiment.name, "--rl-only", "--out", str(out)]
    if experiment.env_version != ENV_VERSIONS[0]:
        args += ["--env-version", experiment.env_version]
    if references is not None:
        args += ["--references", str(references)]
    return shlex.join(args)


def _rl_lines(experiment: Experiment, out: Path, references) -> list[str]:
    """The commands lines of ``claims.md`` for the RL runs (with the policy's weights sha256)."""
    from lsd.rl.shipped import shipped_policy_dir

    lines = []
    for name, env_id in experiment_rl_runs(experiment).items():
        policy = rl_policy_name(env_id)
        config = json.loads((shipped_policy_dir(policy) / "config.json").read_text())
        lines.append(f"- `{name}`: `{_rl_command(experiment, out, references)}` — rollouts on {env_id}'s problems of "
                     f"the shipped policy `{policy}` (trained on {config['env_id']}, {config['algo']}, sha256 "
                     f"{config['tensors']['sha256'][:16]}…) and of controller:straight")
    return lines


def run_experiment(experiment: Experiment, out, *, quick: bool = False, workers: int = 1,
                   progress: bool = True, overwrite: bool = False, claims_only: bool = False,
                   references=None, rl_only: bool = False) -> dict:
    """Run (or resume) ``experiment`` into ``out``; see the module docstring.

    ``references``: a folder of ``lsd reference`` files, ``NAME.json`` for each env ``lsd/NAME`` of the runs
    (:func:`reference_file`); every run is then normalized by its env's independent reference costs (not by
    the best cost the runs found, and ``cost_groups`` are not needed), and the claims measure against them.
    With ``claims_only`` the rows of ``out/results.csv`` are normalized by them again, and the file's
    ``normalized_cost`` and ``reference`` columns rewritten (:func:`renormalize_by_references`).

    A run whose folder holds another evaluation (other settings, or a model retrained since) is refused unless
    ``overwrite``, which discards that run's finished problems and starts it again. ``claims_only`` runs
    nothing: it reads ``out/results.csv`` and writes ``out/claims.md`` again (figures stay as they are).
    ``rl_only`` runs the RL arm alone: its rows replace those ``out/results.csv`` held (the other lines stay
    byte for byte), then ``claims.md`` is written again as with ``claims_only``.

    Returns:
        ``{"rows": rows by run, "claims": [(claim, figure, verdict)], "figures": [paths]}``.

    Raises:
        InvalidInput: not an experiment, an env id not registered, or a model that cannot sample for its env.
        DatasetError: ``claims_only`` without the rows of every run in ``out/results.csv``.
    """
    if not isinstance(experiment, Experiment):
        raise InvalidInput("experiment", "an Experiment (see lsd.experiments.EXPERIMENTS)", experiment)
    out = check_output_dir(out, "out")
    if rl_only:
        for env_id in experiment_rl_runs(experiment).values():
            check_rl_arm(env_id)
    elif not claims_only:
        _check_runs(experiment)
    if references is not None:
        for run in experiment.runs:
            reference_file(references, run.env_id)  # refused before any work
    if claims_only or rl_only:  # the commands that made the rows: their budgets and problem counts, as results.csv has them
        rows_by_run = read_rows(out / "results.csv", experiment)
        if claims_only and references is not None:
            renormalize_by_references(experiment, out, rows_by_run, references)
        if rl_only:
            _add_rl_rows(experiment, out, rows_by_run, references)
            _merge_rl_rows(out / "results.csv", experiment, rows_by_run)
        runs = [replace(run, **({"quick_budgets": budgets, "quick_problems": problems} if quick else
                                {"budgets": budgets, "problems": problems}))
                for run in experiment.runs
                for budgets, problems in [(tuple(sorted({r["n_samples"] for r in rows_by_run[run.name]})),
                                           len({r["problem"] for r in rows_by_run[run.name]}))]]
        commands = [(run, run.command(run.config(out, quick, workers, references))) for run in runs]
        return _write_claims(experiment, out, commands, quick, rows_by_run, [], claims_only=True,
                             references=references, rl_only=rl_only)
    commands = [(run, run.command(run.config(out, quick, workers, references))) for run in experiment.runs]
    out.mkdir(parents=True, exist_ok=True)
    rows_by_run: dict[str, list[dict]] = {}
    for run in experiment.runs:
        rows_by_run[run.name] = run_evaluation(run.config(out, quick, workers, references), progress=progress,
                                               overwrite=overwrite)
    for group in experiment.cost_groups if references is None else ():
        add_normalized_cost([row for name in group for row in rows_by_run[name]])
    _add_rl_rows(experiment, out, rows_by_run, references)
    _write_rows(out / "results.csv", rows_by_run)
    figures = []
    for name, rows in list(rows_by_run.items())[:len(experiment.runs)] if experiment.convergence else ():
        path = out / f"convergence-{name}.png"
        plot_convergence(rows, path, title=f"{experiment.name}: {name}")
        figures.append(path)
    if experiment.figures is not None:
        figures += experiment.figures(out, rows_by_run, quick)
    return _write_claims(experiment, out, commands, quick, rows_by_run, figures)


def _write_claims(experiment: Experiment, out: Path, commands, quick: bool, rows_by_run, figures,
                  claims_only: bool = False, references=None, rl_only: bool = False) -> dict:
    claims = [(claim, *claim.measure(rows_by_run)) for claim in experiment.claims]
    rl_lines = _rl_lines(experiment, out, references) if set(experiment_rl_runs(experiment)) & set(rows_by_run) else []
    text = claims_markdown(experiment, claims, commands, quick, rows_by_run, rl_lines=rl_lines)
    if claims_only:
        version = "" if experiment.env_version == "v0" else f" --env-version {experiment.env_version}"
        version += "" if references is None else f" --references {references}"
        if rl_only or rl_lines:  # rows an earlier --rl-only added stay said so
            text += "- The RL rows were added to this folder's results.csv by the `rl` command above (the planner rows as run).\n"
        text += (f"- The claims were measured again from this folder's results.csv (`lsd experiment {experiment.name} "
                 f"--claims-only{version}`); the figures are those of the run.\n")
        for env_id in dict.fromkeys(run.env_id for run in experiment.runs) if references is not None else ():
            text += f"- Reference costs of {env_id}: {reference_summary(reference_file(references, env_id))}\n"
    (out / "claims.md").write_text(text)
    return {"rows": rows_by_run, "claims": [(c.text, fig, ok) for c, fig, ok in claims], "figures": figures}


def claims_markdown(experiment: Experiment, claims, commands, quick: bool, rows_by_run=None, rl_lines=()) -> str:
    """The claims table with the commands that produced the rows and the models' hashes (``rl_lines``: the RL
    runs' command lines, their three-way tables drawn from ``rows_by_run``)."""
    problems = sorted({(r.env_id, r.quick_problems if quick else r.problems) for r, _ in commands})
    lines = [f"# {experiment.name} (paper {experiment.figure})", "", experiment.summary, "",
             "Held-out problems: " + "; ".join(f"{env} seeds {EVALUATION_SEED}–{EVALUATION_SEED + n - 1}"
                                               for env, n in problems)
             + (" — **quick form** (a smoke run, not a measurement)" if quick else ""), ""]
    trivial = [trivial_line(experiment, rows_by_run), ""] if rows_by_run else []
    lines += trivial
    if rows_by_run and reference_kind([r for rows in rows_by_run.values() for r in rows]) == "column":
        files = sorted({r["reference"] for rows in rows_by_run.values() for r in rows})
        lines += ["Reference costs: every run is normalized by its env's independent reference file (`lsd reference`; "
                  "rows' `reference` column: " + ", ".join(f"`{f}`" for f in files) + "), and *within 5%* is "
                  "measured against it, not against the best any run here found.", ""]
    lines += [f"Measures (`lsd.measures`): figures in brackets are 95% bootstrap intervals over problems "
              f"({RESAMPLES} resamples, seed {SEED}); *paired cost* is the geometric mean cost ratio on the "
              "problems both solve; *within 5%* counts every problem (unsolved ones as not within), against "
              "the best cost any run under test found unless a line says otherwise; *samples-to-quality* is "
              "N_baseline(q) / N(q), interpolated in log N on the budget grid (≥/≤: the grid cuts it off).", "",
              "| claim (paper) | measured here | verdict |", "|---|---|---|"]
    for claim, figure, verdict in claims:
        lines.append(f"| {claim.text} | {figure} | {_verdict(verdict)} |")
    if experiment.tables is not None:
        lines += ["", *trivial, experiment.tables(rows_by_run).rstrip("\n")]
    rl_table = three_way_table({run.name: run.env_id for run in experiment.runs}, experiment_rl_runs(experiment),
                               rows_by_run or {}) if rl_lines else ""
    if rl_table:
        lines += ["", rl_table]
    lines += ["", "Commands (one per run; `lsd experiment` runs them all):", ""]
    for run, command in commands:
        lines.append(f"- `{run.name}`: `{command}` — model {_model_hash(run.model)}")
    lines += list(rl_lines)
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


def _v1_models_paragraph(root: Path, experiments) -> list[str]:
    """Which models the v1 runs use, for the experiments with a v1 folder: ``_v1`` ones trained on v1 problems,
    the others the v0 models (whose conditioning v1 shares)."""
    entries = []
    for experiment in experiments:
        if not (root / experiment.name / "v1" / "claims.md").is_file():
            continue
        models = list(dict.fromkeys(run.model for run in for_version(experiment, "v1").runs if run.model))
        if models:
            entries.append(f"{experiment.name}: " + ", ".join(f"`{m}`" for m in models))
    if not entries:
        return []
    return ["**Models on v1.** A model named `…_v1` was trained on the v1 problems; the others are the v0 "
            "models, run on v1 where their conditioning is the same: " + "; ".join(entries) + ".", ""]


def write_index(root, experiments) -> Path:
    """``root/README.md``: every experiment's claims tables on one page: the v0 ones (``root/NAME/claims.md``)
    and, where they were run, the v1 ones (``root/NAME/v1/claims.md``), with a note on what v1 changes."""
    root = Path(root)
    parts = ["# The paper's experiments: claims and what we measured", "",
             "Each section is the `claims.md` of `lsd experiment NAME --out docs/experiments/NAME` (v0) or of",
             "`lsd experiment NAME --env-version v1 --out docs/experiments/NAME/v1` (v1); every number in it comes",
             "from that folder's `results.csv` (held-out problems only, seeds 100000+).", "",
             "**v0 and v1.** The v0 problems are the committed `-v0` ids, and their results stay as they were run.",
             "Many v0 problems are trivial (the start connects straight to a goal state, so every sampler returns",
             "that one edge: the *trivial share* beside each table), and the v0 spacecraft's goal state is the",
             "cheapest of 64 draws to reach from the start. The `-v1` ids reject trivial draws (redrawn from the",
             "same seed stream), draw goal states that do not depend on the start and make the worlds harder, so the",
             "v1 tables measure learned sampling where sampling matters.", "",
             "**Measures.** Every claim is now read with the measures of `lsd.measures`, each with a 95% bootstrap",
             "interval over problems: *paired cost* (cost ratio on the problems both samplers solve, where the",
             "old mean over each sampler's own solved problems made a sampler that fails the hard ones look",
             "cheaper), *within 5%* (of all problems, unsolved ones count as not within), *samples-to-quality* and",
             "*time-to-quality* (the budget or median time each sampler needs for 90% solved or for within 5% on",
             "half the problems, interpolated in log N). The v0 claims were re-measured from the committed",
             "`results.csv` (`lsd experiment NAME --claims-only --out docs/experiments/NAME`).", ""]
    parts += _v1_models_paragraph(root, experiments)
    for experiment in experiments:
        for version, folder in (("v0", root / experiment.name), ("v1", root / experiment.name / "v1")):
            path = folder / "claims.md"
            if not path.is_file():
                if version == "v0":
                    parts += [f"## {experiment.name} (paper {experiment.figure})", "", "Not run yet.", ""]
                continue
            text = path.read_text().splitlines()
            title = "#" + text[0] + ("" if version == "v0" else " — v1")
            parts += [title] + text[1:] + [""]
            rel = folder.relative_to(root).as_posix()
            pngs = sorted(folder.glob("*.png"))
            if pngs:
                parts += ["Figures: " + ", ".join(f"[{p.name}]({rel}/{p.name})" for p in pngs), ""]
    out = root / "README.md"
    atomic_write_bytes(out, "\n".join(parts).encode())
    return out

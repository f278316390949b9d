"""``lsd evaluate``: learned vs uniform vs hybrid sampling on the same seeded problems, on the one job runner.

Every sampler runs on every problem at every sample budget with the same
planner; each run is one row of a tidy table (:mod:`lsd.results`). Sample
generation (the CVAE's decoding included) happens inside the planner's ``solve``
and so is part of ``time_s``, as in the paper; model loading, training and
kernel compilation are not.

Work is split by problem: each finished problem's rows are written atomically
to ``OUT/parts/<index>.csv``, so an interrupted evaluation (Ctrl-C, SIGTERM)
resumes without redoing or losing finished problems; ``results.csv`` is
assembled at the end with ``normalized_cost`` (over the best cost found here, or
with ``reference`` over an independent reference file's, :mod:`lsd.reference`). Sampler specs are those of
:mod:`wrappers.samplers` (``uniform``, ``hybrid``, ``learned:λ[:decay]``).

Example:
    >>> import tempfile
    >>> from lsd.evaluate import EvalConfig, run_evaluation
    >>> with tempfile.TemporaryDirectory() as out:
    ...     rows = run_evaluation(EvalConfig(env_id="lsd/Geometric2D-v0", samplers=["uniform", "hybrid"],
    ...                                      budgets=[100, 300], problems=2, out=out), progress=False)
    >>> len(rows), rows[0]["sampler"], rows[0]["n_samples"], rows[-1]["sampler"]
    (8, 'uniform', 100, 'hybrid')
"""

from __future__ import annotations

import json
import math
from contextlib import closing
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lsd.directory_lock import DirectoryLock
from lsd.jobs import JobInterrupted, JobRunner
from lsd.outputs import check_output_dir
from lsd.plots import plot_convergence
from lsd.reference import load_reference, problem_sha256, reference_digest
from lsd.results import ResultRow, add_normalized_cost, read_results, summary_markdown, write_results
from lsd.rl.evaluation import check_rl, rl_digests, rl_rows
from lsd.sampling import policy_folders, sampler_for_env
from lsd.seeding import evaluation_run_seed
from lsd_envs.registration import ENVS, make_env
from lsd_envs.worlds.problem_io import write_json_atomic
from planners.core.validation import parse_json, positive_int, seed_int
from planners.errors import DatasetError, InvalidInput, MemoryLimitExceeded, ProblemFileError
from planners.registry import PLANNERS, check_planner_options, planner_class
from planners.result import Status
from planners.samplers import MixtureSampler
from wrappers.learned_sampler import LearnedSampler
from wrappers.ood_guard import GuardedMixture
from wrappers.samplers import SamplerSpec, cached_model, check_model_dir, set_decoder_threads

__all__ = ["EvalConfig", "evaluate_problem", "read_problem_file", "run_evaluation"]


@dataclass
class EvalConfig:
    """What to evaluate, validated on construction.

    Attributes:
        env_id: registered environment id.
        samplers: sampler specs (see :mod:`wrappers.samplers`).
        budgets: sample budgets N.
        problems: number of problems (seeds first_seed, first_seed + 1, ...).
        planner: a name of :data:`planners.registry.PLANNERS`.
        first_seed: seed of the first problem.
        problem_file: JSONL file of problems in the env's JSON schema (instead of seeds).
        model: model directory (needed by learned samplers).
        workers: parallel worker processes.
        out: output directory.
        time_limit: optional per-run time limit in seconds.
        env_kwargs: keyword arguments of ``gym.make``.
        torch_threads: torch threads per process for the decoder (default 1: small
            batches decode ~50x faster on one thread than on two busy ones; parallelism
            comes from ``workers``).
        rl: RL policy folders and reference controllers (``controller:straight``,
            ``controller:random``): one rollout row per problem each (:mod:`lsd.rl.evaluation`);
            ``rl-rollouts:λ`` rolls out the first policy folder.
        plots: write ``convergence.png`` (how the results are shown, not part of the record).
        planner_kwargs: keyword arguments of the planner's constructor (``{"informed": True}`` for
            RRT*, ``{"core_reach": 0.6}`` for FMT*, ...); part of the record when not empty.
        reference: a reference file of ``lsd reference`` for these problems: ``normalized_cost`` is then
            cost / its reference cost (else cost / the best cost any run here found); its sha256 is recorded
            (``eval_config.json``'s ``reference``). Its runs have seeds of their own
            (:func:`lsd.reference.reference_run_seed`), never those of the runs judged.
    """

    env_id: str
    samplers: list[str]
    budgets: list[int]
    problems: int = 100
    planner: str = "fmt"
    first_seed: int = 0
    problem_file: str | None = None
    model: str | None = None
    workers: int = 1
    out: str = "eval"
    time_limit: float | None = None
    env_kwargs: dict = field(default_factory=dict)
    torch_threads: int = 1
    rl: list[str] = field(default_factory=list)
    plots: bool = True
    planner_kwargs: dict = field(default_factory=dict)
    reference: str | None = None

    def __post_init__(self) -> None:
        if self.env_id not in ENVS:
            raise InvalidInput("env_id", f"one of {sorted(ENVS)}", self.env_id)
        if not isinstance(self.samplers, (list, tuple)):
            raise InvalidInput("samplers", "a list of sampler specs", self.samplers)
        self._specs = tuple(SamplerSpec.parse(s, field="samplers") for s in self.samplers)  # parsed once
        self.samplers = [str(s) for s in self._specs]
        if not self._specs:
            raise InvalidInput("samplers", "at least one sampler", self.samplers)
        if len(set(self.samplers)) != len(self._specs):
            raise InvalidInput("samplers", "distinct samplers", self.samplers)
        self.rl = list(self.rl)
        for spec in self._specs:  # what each sampler needs, against what this evaluation has
            spec.require({"policy": "rl"}, model=self.model, policy=policy_folders(self.rl))
        self.budgets = list(self.budgets)
        if not self.budgets or any(isinstance(b, bool) or not isinstance(b, (int, np.integer)) or b < 1
                                   for b in self.budgets):
            raise InvalidInput("budgets", "positive integers", self.budgets)
        if self.planner not in PLANNERS:
            raise InvalidInput("planner", f"one of {sorted(PLANNERS)}", self.planner)
        positive_int(self.problems, "problems")
        seed_int(self.first_seed, "first_seed", count=1 if self.problem_file else self.problems)
        positive_int(self.workers, "workers")
        positive_int(self.torch_threads, "torch_threads")
        if self.time_limit is not None and not (isinstance(self.time_limit, (int, float))
                                                and math.isfinite(self.time_limit) and self.time_limit > 0):
            raise InvalidInput("time_limit", "a positive number of seconds", self.time_limit)
        if not isinstance(self.env_kwargs, dict):
            raise InvalidInput("env_kwargs", "a dict of keyword arguments", self.env_kwargs)
        self.planner_kwargs = check_planner_options(self.planner, self.planner_kwargs)
        if self.reference is not None:
            self.reference = str(self.reference)
            if not Path(self.reference).is_file():
                raise InvalidInput("reference", "a reference file of lsd reference", self.reference)
        check_output_dir(self.out, "out")

    def sampler_specs(self) -> tuple[SamplerSpec, ...]:
        """The parsed :attr:`samplers` (parsed once, on construction)."""
        return self._specs

    def record(self) -> dict:
        """What defines the evaluation's runs (``eval_config.json``): everything but where and how fast, and the
        reference (which normalizes the runs at the end; the file's digest is recorded beside)."""
        return {k: v for k, v in asdict(self).items()
                if k not in ("workers", "out", "torch_threads", "plots", "reference")
                and not (k in ("rl", "planner_kwargs") and not v)}


def read_problem_file(path) -> list[dict]:
    """Problems of a JSONL file (one JSON object per line)."""
    out = []
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except OSError as err:
        raise ProblemFileError("file", "a readable JSONL file", f"{type(err).__name__}: {err.strerror}", str(path)) from None
    except UnicodeDecodeError as err:
        raise ProblemFileError("file", "UTF-8 text", f"byte {err.object[err.start]:#04x} at offset {err.start}",
                               str(path)) from None
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        out.append(parse_json(line, f"line {i}", "a JSON object", path=str(path)))
    if not out:
        raise ProblemFileError("file", "at least one problem", "an empty file", str(path))
    return out


@dataclass(frozen=True)
class EvalTask:
    """One problem's work: every sampler at every budget (the unit a worker runs)."""

    index: int
    seed: int
    env_id: str
    samplers: tuple[SamplerSpec, ...]
    budgets: tuple[int, ...]
    planner: str
    model: str | None = None
    time_limit: float | None = None
    env_kwargs: dict = field(default_factory=dict)
    rl: tuple[str, ...] = ()
    planner_kwargs: dict = field(default_factory=dict)
    problem_json: dict | None = None


def _rejection_rate(sampler) -> float:
    """The learned part's rejection rate of a λ-mixture (NaN for samplers without a model)."""
    if isinstance(sampler, MixtureSampler) and isinstance(sampler.primary, LearnedSampler):
        return float(sampler.primary.rejection_rate)
    return math.nan


def _guard_fields(sampler, spec: SamplerSpec) -> dict:
    """``lambda_used`` and ``ood`` of a row: what the out-of-distribution guard decided (the spec's λ and no
    finding for an unguarded mixture of a learned sampler; NaN and empty for other samplers)."""
    if isinstance(sampler, GuardedMixture):
        report = sampler.report or {}
        return {"lambda_used": float(report.get("lambda_used", sampler.base_lam)), "ood": report.get("ood", "")}
    if isinstance(sampler, MixtureSampler) and isinstance(sampler.primary, LearnedSampler):
        return {"lambda_used": float(spec.lam), "ood": ""}
    return {"lambda_used": math.nan, "ood": ""}


def evaluate_problem(task: EvalTask) -> list[dict]:
    """All samplers x budgets on one problem; returns its rows (normalized_cost left empty)."""
    env = make_env(task.env_id, **task.env_kwargs)
    if task.problem_json is not None:
        env.reset(seed=task.index, options={"problem": task.problem_json})
    else:
        env.reset(seed=task.seed)
    problem = env.unwrapped.problem
    model = cached_model(task.model)[0] if task.model else None
    cls = planner_class(task.planner)
    rows = []
    for spec in task.samplers:
        for j, n in enumerate(task.budgets):
            seed = evaluation_run_seed(task.seed, j)
            sampler = sampler_for_env(spec, env, seed, model=model, rl=task.rl)
            # a sampler that gives up here (a model drawing almost nothing valid) is this run's outcome, not the job's end
            result = cls(problem, sampler, seed=seed, **task.planner_kwargs).solve_or_exhausted(
                n_samples=n, time_limit=task.time_limit)
            exhausted = result.status == Status.SAMPLER_EXHAUSTED
            guard = _guard_fields(sampler, spec)
            if isinstance(sampler, GuardedMixture) and sampler.report is not None:
                result.info["guard"] = sampler.report  # the result says what the guard decided
            rows.append(ResultRow(
                problem=task.index, sampler=str(spec), n_samples=int(n), success=bool(result.success),
                cost=float(result.cost) if result.success else math.nan, time_s=float(result.time_s),
                collision_checks=int(result.collision_checks), planner=task.planner, seed=int(task.seed),
                status=result.status.value, n_used=int(result.n_used),
                rejection_rate=result.info["rejection_rate"] if exhausted else _rejection_rate(sampler),
                **guard).as_dict())
    if task.rl:
        rows.extend(rl_rows(list(task.rl), task.env_id, seed=task.seed, index=task.index,
                            problem=env.unwrapped.problem_dict()))
    env.close()
    return rows


def make_planner(config: EvalConfig, problem):
    """The evaluation's planner on ``problem`` with ``config.planner_kwargs`` (their names were checked on
    construction; the planner's own checks name bad values)."""
    return planner_class(config.planner)(problem, **config.planner_kwargs)


def check_memory(config: EvalConfig, problems: list[dict] | None = None) -> None:
    """Refuse, before any work, a largest budget whose planner runs cannot fit in memory (on the first problem).

    Raises:
        MemoryLimitExceeded: naming ``budgets`` (``--samples``), the estimate and the limit.
    """
    env = make_env(config.env_id, **config.env_kwargs)
    try:
        if problems:
            env.reset(seed=0, options={"problem": problems[0]})
        else:
            env.reset(seed=config.first_seed)
        planner = make_planner(config, env.unwrapped.problem)
        try:
            planner.check_memory(max(config.budgets))
        except MemoryLimitExceeded as err:
            raise MemoryLimitExceeded("budgets", err.got, err.estimate, err.limit, err.source) from None
    finally:
        env.close()


def _part(parts: Path, index: int) -> Path:
    return parts / f"{index:06d}.csv"


def _part_done(parts: Path, index: int) -> bool:
    """Whether problem ``index`` is finished: its part file exists and is not empty (an empty one is redone)."""
    path = _part(parts, index)
    if path.is_file() and path.stat().st_size == 0:
        path.unlink()
    return path.is_file()


def _read_record(path: Path):
    try:
        return parse_json(path.read_text(encoding="utf-8"), "file")
    except (OSError, UnicodeDecodeError, InvalidInput) as err:
        raise DatasetError(f"{path}: expected the JSON record of an earlier evaluation, got {type(err).__name__}: "
                           f"{err} (delete it, or pass --overwrite to start again)") from None


def _load_reference(config: EvalConfig, problems: list[dict] | None, count: int) -> tuple[dict[int, float], dict]:
    """The reference costs by seed and what the record says of the file, checked against these problems."""
    seeds = [config.first_seed + i for i in range(count)]
    hashes = None
    if problems is not None:  # the file's problems, hashed as the env holds them
        env = make_env(config.env_id, **config.env_kwargs)
        hashes = {}
        for i, p in enumerate(problems):
            env.reset(seed=i, options={"problem": p})
            hashes[seeds[i]] = problem_sha256(env.unwrapped.problem_dict())
        env.close()
    costs = load_reference(config.reference, config.env_id, seeds, env_kwargs=config.env_kwargs,
                           problem_hashes=hashes, field="reference")
    return costs, {"file": config.reference, "sha256": reference_digest(config.reference)}


def run_evaluation(config: EvalConfig, progress: bool = True, overwrite: bool = False) -> list[dict]:
    """Run (or resume) an evaluation; writes ``results.csv``, ``summary.md`` and plots to ``config.out``.

    Raises:
        InvalidInput: ``out`` holds another evaluation (without ``overwrite``).
        ModelFileError: the model is missing, corrupt or for another env.
        JobInterrupted: SIGINT or SIGTERM; the message says what was kept.
    """
    specs = config.sampler_specs()
    out = check_output_dir(config.out, "out")
    parts = out / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    with DirectoryLock(out, "lsd evaluate"):
        return _evaluate(config, specs, out, parts, progress, overwrite)


def _evaluate(config: EvalConfig, specs, out: Path, parts: Path, progress: bool, overwrite: bool) -> list[dict]:
    record = config.record()
    if config.model:
        # the weights' digest, so a resumed evaluation never mixes rows of a model retrained in place
        model_config = check_model_dir(config.model, config.env_id, config.env_kwargs, config.first_seed)
        record["model_sha256"] = model_config["tensors"]["sha256"]
    if config.rl:
        check_rl(config.rl, config.env_id)
        record["rl_sha256"] = rl_digests(config.rl)
    cfg_path = out / "eval_config.json"
    if cfg_path.exists() and not overwrite:
        previous = _read_record(cfg_path)
        if isinstance(previous, dict):
            previous.pop("reference", None)  # a resume may normalize by another reference
        if previous != json.loads(json.dumps(record)):
            changed = sorted(k for k in set(previous) | set(record) if previous.get(k) != record.get(k))
            raise InvalidInput("out", f"a fresh directory or one holding the same evaluation (see {cfg_path}: "
                               f"{', '.join(changed)} differ; pass --overwrite to start again)", str(out))
    elif overwrite:
        for p in parts.glob("*.csv"):
            p.unlink()
    problems = read_problem_file(config.problem_file) if config.problem_file else None
    if problems is not None:  # problem i of the file has seed first_seed + i
        seed_int(config.first_seed, "first_seed", count=len(problems))
    count = len(problems) if problems is not None else config.problems
    reference = _load_reference(config, problems, count) if config.reference else None
    check_memory(config, problems)
    write_json_atomic(cfg_path, record if reference is None else {**record, "reference": reference[1]})
    tasks = [EvalTask(index=i, seed=config.first_seed + i, env_id=config.env_id, samplers=tuple(specs),
                      budgets=tuple(int(b) for b in config.budgets), planner=config.planner, model=config.model,
                      time_limit=config.time_limit, env_kwargs=config.env_kwargs, rl=tuple(config.rl),
                      planner_kwargs=config.planner_kwargs,
                      problem_json=problems[i] if problems is not None else None)
             for i in range(count) if not _part_done(parts, i)]
    runner = JobRunner(workers=config.workers, progress=progress, desc=f"evaluate {config.env_id}",
                       start_method="spawn", initializer=set_decoder_threads, initargs=(config.torch_threads,))
    try:
        with closing(runner.map(evaluate_problem, tasks, total=count, initial=count - len(tasks))) as results:
            for task, rows in zip(tasks, results):
                write_results(_part(parts, task.index), rows)
    except JobInterrupted as stop:
        kept = sum(_part(parts, i).is_file() for i in range(count))
        stop.detail = f"kept {kept} of {count} problems in {parts}; run the same command again to resume"
        raise
    rows = []
    for i in range(count):
        try:
            rows.extend(read_results(_part(parts, i)))
        except DatasetError as err:
            raise DatasetError(f"{err}; delete it and run the same command again to recompute that problem") from None
    add_normalized_cost(rows, reference=reference[0] if reference is not None else None,
                        reference_label="file:" + reference[1]["sha256"][:16] if reference is not None else "file")
    write_results(out / "results.csv", rows)
    (out / "summary.md").write_text(summary_markdown(rows, config))
    if config.plots:
        plot_convergence(rows, out / "convergence.png",
                         title=f"{config.env_id}, {config.planner.upper()}*, {count} problems")
    return rows

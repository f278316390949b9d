"""``lsd reference``: independent reference costs of seeded problems, to normalize evaluations by.

For problem ``i`` (``env.reset(seed=first_seed + i)``) the reference cost is

* the **exact optimum** where one is known: ``method: "exact-visibility"`` for the
  2-D box worlds (:func:`planners.core.visibility.exact_box_path`: the shortest
  path among the boxes, to within 1e-7), ``method: "exact-straight"`` for a
  straight-line problem whose start sees its goal ball's nearest point;
* otherwise the **cheapest of long reference runs** (``method: "best-of-runs"``):
  every sampler (by default ``uniform`` and, where a model is given or the env has
  a shipped one, ``learned:0.5``) with the planner (FMT*) at ``samples`` (default
  10,000, the paper's budget), ``runs`` times each with seeds of their own.

The reference runs' seeds, :func:`reference_run_seed`, lie in [2⁶², 2⁶³); those of
``lsd evaluate``, ``1000 · seed + budget index``, lie below 2⁶² for every problem
seed under 4.6·10¹⁵: a reference never includes a run it judges.

**The file** is one JSON object: ``format`` (``"lsd-reference"``), ``format_version``,
``env_id``, ``env_kwargs``, ``first_seed``, ``problems``, ``settings`` (planner,
samples, runs, samplers, ``model_sha256``), ``model`` (its folder), ``command``, ``software`` (versions),
and ``entries``, one per problem in seed order: ``seed``, ``problem_sha256`` (the
sha256 of the problem's JSON, keys sorted, no spaces), ``reference_cost`` (null where
nothing solved it), ``method`` and ``runs`` (``sampler``, ``seed``, ``cost``; null
when unsolved; empty for exact methods).

**Resume.** Each finished problem is written atomically to ``FILE.parts/<index>.json``
(beside ``settings.json``); Ctrl-C or SIGTERM keeps them and the same command
resumes without repeating them; the file itself is written atomically at the end,
and the parts folder removed. The same command on a finished file returns it; other
settings against an existing file or parts are refused unless ``overwrite``.

Example:
    >>> import tempfile, os
    >>> from lsd.reference import ReferenceConfig, load_reference, run_reference
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = os.path.join(d, "ref.json")
    ...     doc = run_reference(ReferenceConfig("lsd/Geometric2D-v1", problems=2, out=path, samples=300, runs=1),
    ...                         progress=False)
    ...     costs = load_reference(path, "lsd/Geometric2D-v1", [0, 1])
    >>> [e["method"] for e in doc["entries"]], sorted(costs)
    (['exact-visibility', 'exact-visibility'], [0, 1])
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lsd.dataset_format import sha256_file, software_versions
from lsd.directory_lock import DirectoryLock
from lsd.jobs import JobInterrupted, JobRunner
from lsd.outputs import check_output_file
from lsd.sampling import sampler_for_env
from lsd.shipped import SHIPPED, shipped_model_dir
from lsd_envs.registration import ENVS, make_env
from planners.core.connection import StraightLine
from planners.core.files import write_json_atomic
from planners.core.goal import BallGoal
from planners.core.validation import parse_json, positive_int, seed_int
from planners.core.visibility import exact_box_path, is_planar_box_world
from planners.errors import InvalidInput
from planners.registry import PLANNERS, check_planner_options, planner_class
from wrappers.samplers import SamplerSpec, cached_model, check_model_dir, set_decoder_threads

__all__ = ["FORMAT", "ReferenceConfig", "load_reference", "problem_sha256", "read_reference", "reference_problem",
           "reference_digest", "reference_run_seed", "reference_summary", "run_reference"]

FORMAT = "lsd-reference"
FORMAT_VERSION = 1
#: the reference runs' seeds are SeedSequence([seed, run, _STREAM]) draws moved into [2**62, 2**63)
_STREAM = 0x5EF
_HIGH = 1 << 62


def reference_run_seed(seed: int, run: int) -> int:
    """Seed of reference run ``run`` on the problem of seed ``seed``, in [2⁶², 2⁶³) (no evaluation seed is there).

    Example:
        >>> from lsd.reference import reference_run_seed
        >>> s = reference_run_seed(7, 0)
        >>> 2**62 <= s < 2**63, s != reference_run_seed(7, 1)
        (True, True)
    """
    words = np.random.SeedSequence([int(seed), int(run), _STREAM]).generate_state(2, np.uint32)
    return _HIGH | ((int(words[0]) << 30) ^ int(words[1]))


def problem_sha256(problem_json: dict) -> str:
    """The sha256 of a problem's JSON object (keys sorted, no spaces): what identifies it in a reference file."""
    text = json.dumps(problem_json, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _shipped_model(env_id: str) -> str | None:
    name = next((n for n, e in SHIPPED.items() if e == env_id), None)
    return str(shipped_model_dir(name)) if name else None


@dataclass
class ReferenceConfig:
    """What to compute, validated on construction.

    Attributes:
        env_id: a registered lsd env id.
        problems: M, problems of seeds ``first_seed .. first_seed + M - 1``.
        out: the reference file (JSON) to write.
        first_seed: S, the first problem's seed.
        samples: N_ref, the samples of each reference run.
        runs: R, runs per sampler and problem.
        samplers: sampler specs (default ``uniform``, plus ``learned:0.5`` when there is a model).
        model: model folder for learned samplers (default: the env's shipped model, if any).
        planner: a name of :data:`planners.registry.PLANNERS` (default ``fmt``).
        planner_kwargs: its constructor options.
        env_kwargs: keyword arguments of ``gym.make``.
        exact: use an exact optimum where one is known (else always run the planner).
        workers: parallel worker processes.
        command: the command line that made the file (recorded as given).
    """

    env_id: str
    problems: int
    out: str
    first_seed: int = 0
    samples: int = 10_000
    runs: int = 3
    samplers: list[str] | None = None
    model: str | None = None
    planner: str = "fmt"
    planner_kwargs: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    exact: bool = True
    workers: int = 1
    command: str = ""

    def __post_init__(self) -> None:
        if self.env_id not in ENVS:
            raise InvalidInput("env_id", f"one of {sorted(ENVS)}", self.env_id)
        positive_int(self.problems, "problems")
        seed_int(self.first_seed, "first_seed", count=self.problems)
        positive_int(self.samples, "samples")
        positive_int(self.runs, "runs")
        positive_int(self.workers, "workers")
        if self.planner not in PLANNERS:
            raise InvalidInput("planner", f"one of {sorted(PLANNERS)}", self.planner)
        self.planner_kwargs = check_planner_options(self.planner, self.planner_kwargs)
        if not isinstance(self.env_kwargs, dict):
            raise InvalidInput("env_kwargs", "a dict of keyword arguments", self.env_kwargs)
        if self.model is None and self.samplers is None:
            self.model = _shipped_model(self.env_id)
        if self.samplers is None:
            self.samplers = ["uniform"] + (["learned:0.5"] if self.model else [])
        specs = [SamplerSpec.parse(s, field="samplers") for s in self.samplers]
        if not specs or len({str(s) for s in specs}) != len(specs):
            raise InvalidInput("samplers", "one or more distinct sampler specs", self.samplers)
        for spec in specs:
            spec.require({"policy": "rl"}, model=self.model, policy=[])
        self.samplers = [str(s) for s in specs]
        if self.model is not None and not any("model" in s.needs for s in specs):
            raise InvalidInput("model", f"to be left out for samplers {self.samplers} (none uses a model)", self.model)
        check_output_file(self.out, "out")

    @property
    def parts(self) -> Path:
        """The folder of finished problems (``FILE.parts``)."""
        out = Path(self.out)
        return out.parent / f"{out.name}.parts"

    def settings(self, model_sha256: str | None) -> dict:
        """What defines the file's content (a resume must match it)."""
        return {"env_id": self.env_id, "env_kwargs": self.env_kwargs, "first_seed": int(self.first_seed),
                "problems": int(self.problems), "planner": self.planner, "planner_kwargs": self.planner_kwargs,
                "samples": int(self.samples), "runs": int(self.runs), "samplers": list(self.samplers),
                "model_sha256": model_sha256, "exact": bool(self.exact)}


def _exact(problem) -> tuple[str, float, np.ndarray] | None:
    """``(method, cost, path)`` of a problem whose optimum is known exactly, else None."""
    if is_planar_box_world(problem):
        route = exact_box_path(problem)
        return "exact-visibility", route.cost, route.path
    goal = problem.goal
    if isinstance(problem.connection, StraightLine) and isinstance(goal, BallGoal) and goal.dims.size == problem.dim:
        gap = float(np.linalg.norm(problem.start - goal.center))
        if gap <= goal.radius:
            return "exact-straight", 0.0, problem.start[None]
        end = goal.center + (problem.start - goal.center) * goal.radius * (1 - 1e-12) / gap
        path = np.stack([problem.start, end])
        if problem.is_valid(end[None])[0] and problem.check_motions(path[:1], path[1:])[0]:
            return "exact-straight", float(np.linalg.norm(end - problem.start)), path
    return None


def reference_problem(task: dict) -> dict:
    """One problem's entry of the reference file (the unit a worker runs)."""
    env = make_env(task["env_id"], **task["env_kwargs"])
    env.reset(seed=task["seed"])
    base = env.unwrapped
    problem = base.problem
    entry = {"seed": int(task["seed"]), "problem_sha256": problem_sha256(base.problem_dict())}
    exact = _exact(problem) if task["exact"] else None
    if exact is not None:
        method, cost, path = exact
        # the optimum's path is rechecked by the problem's own checks: a real path, ending in the goal
        if math.isfinite(cost) and not (problem.check_motions(path[:-1], path[1:]).all()
                                        and problem.goal.contains(path[-1:])[0]):
            raise RuntimeError(f"seed {task['seed']}: the {method} path fails the problem's motion or goal check")
        entry.update(reference_cost=cost if math.isfinite(cost) else None, method=method, runs=[])
        env.close()
        return entry
    model = cached_model(task["model"])[0] if task["model"] else None
    cls = planner_class(task["planner"])
    runs = []
    for spec in task["samplers"]:
        for r in range(task["runs"]):
            seed = reference_run_seed(task["seed"], r)
            sampler = sampler_for_env(spec, env, seed, model=model)
            result = cls(problem, sampler, seed=seed, **task["planner_kwargs"]).solve_or_exhausted(
                n_samples=task["samples"])
            runs.append({"sampler": spec, "seed": seed, "cost": float(result.cost) if result.success else None})
    solved = [r["cost"] for r in runs if r["cost"] is not None]
    entry.update(reference_cost=min(solved) if solved else None, method="best-of-runs", runs=runs)
    env.close()
    return entry


def _part(parts: Path, index: int) -> Path:
    return parts / f"{index:06d}.json"


def _read_json(path: Path, field: str, expected: str):
    try:
        return parse_json(path.read_text(encoding="utf-8"), field, expected)
    except (OSError, UnicodeDecodeError) as err:
        raise InvalidInput(field, expected, f"{path}: {type(err).__name__}: {err}") from None


def run_reference(config: ReferenceConfig, progress: bool = True, overwrite: bool = False) -> dict:
    """Compute (or resume) the reference costs ``config`` describes; writes and returns the file's object.

    Raises:
        InvalidInput: finished parts of other settings (without ``overwrite``).
        ModelFileError: the model is missing, corrupt or for another env.
        JobInterrupted: SIGINT or SIGTERM; the message says what was kept.
    """
    model_sha = None
    if config.model is not None:
        meta = check_model_dir(config.model, config.env_id, config.env_kwargs, config.first_seed)
        model_sha = meta["tensors"]["sha256"]
    settings = config.settings(model_sha)
    env = make_env(config.env_id, **config.env_kwargs)
    env.reset(seed=config.first_seed)
    planner_class(config.planner)(env.unwrapped.problem).check_memory(config.samples)
    env.close()
    out = Path(config.out)
    if out.exists() and not overwrite:  # a finished file: the same settings are done, others are not replaced
        try:
            done = read_reference(out, "out")
        except InvalidInput:
            raise InvalidInput("out", "a new path or a reference file of the same settings (pass --overwrite to "
                               "replace it)", f"{out} (not a reference file)") from None
        if done.get("settings") == json.loads(json.dumps(settings)) and len(done["entries"]) == config.problems:
            return done
        raise InvalidInput("out", "a new path or a reference file of the same settings (pass --overwrite to "
                           "replace it)", f"{out} (made with other settings)")
    parts = config.parts
    if overwrite and parts.exists():
        shutil.rmtree(parts)
    parts.mkdir(parents=True, exist_ok=True)
    with DirectoryLock(parts, "lsd reference"):
        doc = _run(config, settings, parts, progress)
    shutil.rmtree(parts, ignore_errors=True)  # every entry is in the file now
    return doc


def _run(config: ReferenceConfig, settings: dict, parts: Path, progress: bool) -> dict:
    settings_path = parts / "settings.json"
    if settings_path.exists():
        previous = _read_json(settings_path, "out", "the settings of an earlier lsd reference (or --overwrite)")
        if previous != json.loads(json.dumps(settings)):
            changed = sorted(k for k in set(previous) | set(settings) if previous.get(k) != settings.get(k))
            raise InvalidInput("out", f"a new file or one being made with the same settings ({settings_path}: "
                               f"{', '.join(changed)} differ; pass --overwrite to start again)", config.out)
    write_json_atomic(settings_path, settings)
    count = config.problems
    tasks = [{"env_id": config.env_id, "env_kwargs": config.env_kwargs, "seed": config.first_seed + i,
              "index": i, "exact": config.exact, "samplers": config.samplers, "runs": config.runs,
              "samples": config.samples, "planner": config.planner, "planner_kwargs": config.planner_kwargs,
              "model": config.model}
             for i in range(count) if not _part(parts, i).is_file()]
    runner = JobRunner(workers=config.workers, progress=progress, desc=f"reference {config.env_id}",
                       start_method="spawn" if config.model else None, initializer=set_decoder_threads,
                       initargs=(1 if config.model else None,))
    try:
        with closing(runner.map(reference_problem, tasks, total=count, initial=count - len(tasks))) as results:
            for task, entry in zip(tasks, results):
                write_json_atomic(_part(parts, task["index"]), entry)
    except JobInterrupted as stop:
        kept = sum(_part(parts, i).is_file() for i in range(count))
        stop.detail = f"kept {kept} of {count} problems in {parts}; run the same command again to resume"
        raise
    entries = [_read_json(_part(parts, i), "out", "a finished problem's JSON") for i in range(count)]
    doc = {"format": FORMAT, "format_version": FORMAT_VERSION, "env_id": config.env_id,
           "env_kwargs": config.env_kwargs, "first_seed": int(config.first_seed), "problems": count,
           "settings": settings, "model": config.model, "command": config.command, "software": software_versions(),
           "run_seeds": "run r of a problem of seed s: SeedSequence([s, r, 0x5EF]) moved into [2**62, 2**63), "
                        "disjoint from lsd evaluate's 1000 * s + budget index",
           "entries": entries}
    write_json_atomic(config.out, doc)
    return doc


def read_reference(path, field: str = "reference") -> dict:
    """A reference file's object, its structure checked.

    Raises:
        InvalidInput: naming ``field``: unreadable, not JSON, or not a reference file.
    """
    path = Path(path)
    expected = f"a reference file of lsd reference (JSON, format {FORMAT!r})"
    doc = _read_json(path, field, expected)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InvalidInput(field, expected, f"{path} (format {doc.get('format') if isinstance(doc, dict) else None!r})")
    if doc.get("format_version") != FORMAT_VERSION:
        raise InvalidInput(field, f"format_version {FORMAT_VERSION}", f"{path} ({doc.get('format_version')!r})")
    entries = doc.get("entries")
    ok = isinstance(entries, list) and all(
        isinstance(e, dict) and isinstance(e.get("seed"), int) and isinstance(e.get("problem_sha256"), str)
        and (e.get("reference_cost") is None or (isinstance(e["reference_cost"], (int, float))
                                                 and math.isfinite(e["reference_cost"])
                                                 and e["reference_cost"] >= 0))
        for e in entries)
    if not ok or not isinstance(doc.get("env_id"), str):
        raise InvalidInput(field, expected + " with env_id and entries of seed, problem_sha256, reference_cost",
                           str(path))
    return doc


def load_reference(path, env_id: str, seeds, *, env_kwargs: dict | None = None, problem_hashes: dict | None = None,
                   field: str = "reference") -> dict[int, float]:
    """Seed -> reference cost (NaN where nothing solved the problem) for ``seeds`` of ``env_id``, from a reference
    file, refused when it was made for other problems.

    Args:
        path: the file ``lsd reference`` wrote.
        env_id: the env the costs must be for.
        seeds: the problem seeds needed (every one must be in the file).
        env_kwargs: the env's ``gym.make`` keyword arguments (must equal the file's; default none).
        problem_hashes: seed -> :func:`problem_sha256` of the problems being judged; default: drawn here with
            ``env.reset(seed=seed)``. Every one must equal the file's.
        field: the parameter named in errors (``--reference`` at the command line).

    Raises:
        InvalidInput: naming ``field``: not a reference file, another env or env_kwargs, a seed missing, or a
            problem hash that differs.
    """
    doc = read_reference(path, field)
    kwargs = dict(env_kwargs or {})
    if doc["env_id"] != env_id or doc.get("env_kwargs", {}) != json.loads(json.dumps(kwargs)):
        raise InvalidInput(field, f"a reference file for {env_id} with env_kwargs {kwargs}",
                           f"{path} (made for {doc['env_id']} with env_kwargs {doc.get('env_kwargs', {})})")
    by_seed = {e["seed"]: e for e in doc["entries"]}
    seeds = [int(s) for s in seeds]
    missing = [s for s in seeds if s not in by_seed]
    if missing:
        raise InvalidInput(field, f"a reference file holding every seed judged ({len(seeds)} from {min(seeds)})",
                           f"{path} (lacks {len(missing)} of them, e.g. seed {missing[0]})")
    if problem_hashes is None:
        env = make_env(env_id, **kwargs)
        problem_hashes = {}
        for s in seeds:
            env.reset(seed=s)
            problem_hashes[s] = problem_sha256(env.unwrapped.problem_dict())
        env.close()
    wrong = [s for s in seeds if by_seed[s]["problem_sha256"] != problem_hashes[s]]
    if wrong:
        raise InvalidInput(field, "a reference file made for the same problems (problem_sha256 of every seed)",
                           f"{path} (other problems for {len(wrong)} of {len(seeds)} seeds, e.g. seed {wrong[0]})")
    return {s: math.nan if by_seed[s]["reference_cost"] is None else float(by_seed[s]["reference_cost"])
            for s in seeds}


def reference_digest(path) -> str:
    """The sha256 of a reference file (what an evaluation records)."""
    return sha256_file(Path(path))


def reference_summary(path, field: str = "reference") -> str:
    """One line of Markdown on how a reference file was made: its name and hash, the problems, the methods
    (with the planner, N_ref, R and samplers of the reference runs), the unsolved count and its command.

    Example:
        >>> import tempfile, os
        >>> from lsd.reference import ReferenceConfig, reference_summary, run_reference
        >>> with tempfile.TemporaryDirectory() as d:
        ...     path = os.path.join(d, "Geometric2D-v1.json")
        ...     _ = run_reference(ReferenceConfig("lsd/Geometric2D-v1", problems=2, out=path), progress=False)
        ...     line = reference_summary(path)
        >>> line.split("…): ")[1]  # after the name and the file's sha256
        'lsd/Geometric2D-v1 seeds 0–1: exact-visibility 2; unsolved 0'
    """
    doc = read_reference(path, field)
    entries, settings = doc["entries"], doc.get("settings", {})
    methods = {m: sum(e.get("method") == m for e in entries) for m in dict.fromkeys(e.get("method") for e in entries)}
    parts = []
    for method, count in methods.items():
        if method == "best-of-runs":
            parts.append(f"best-of-runs {count} ({str(settings.get('planner', '?')).upper()}*, N_ref = "
                         f"{settings.get('samples')}, R = {settings.get('runs')}, samplers "
                         f"{', '.join(settings.get('samplers') or [])})")
        else:
            parts.append(f"{method} {count}")
    seeds = [e["seed"] for e in entries]
    unsolved = sum(e["reference_cost"] is None for e in entries)
    command = f" — `{doc['command']}`" if doc.get("command") else ""
    return (f"`{Path(path).name}` (sha256 {reference_digest(path)[:16]}…): {doc['env_id']} seeds "
            f"{min(seeds)}–{max(seeds)}: {'; '.join(parts)}; unsolved {unsolved}{command}")

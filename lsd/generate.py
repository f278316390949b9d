"""``lsd generate``: a demonstration dataset made (or resumed) from seeded problems, on the one job runner.

Problem ``i`` is ``env.reset(seed=first_seed + i)``, solved by
:func:`lsd.demonstrations.solve_demonstration`; every ``shard_size`` consecutive
problems make a shard of :mod:`lsd.dataset_format`, written as soon as its
problems are done.

**Resume.** Rerunning with the same settings skips the shards the manifest
lists (re-computing one whose file is missing or fails its hash, with a
warning) and computes the rest; the result equals an uninterrupted run, byte
for byte. Different settings against an existing dataset raise
:class:`DatasetError` unless ``overwrite=True``.

**Sources.** ``source="planner"`` (default) plans each problem as above;
``source="drivers"`` (lane-change envs) drives it with the scripted drivers of
:mod:`lsd.drivers` (episode seed = problem seed): an accepted episode is a
solved problem whose ``K`` states lie at the placed phases of its duration and
whose path is its 10 Hz states; a rejected one is an unsolved problem. The
manifest's ``drivers`` holds the parameter ranges, the rejections counted by
reason and the acceptance rate, and each shard entry's ``drivers`` every
episode's parameters and outcome. ``source="highd"`` (lane-change envs) reads the
user's own highD copy (``highd_dir``) into demonstrations with :mod:`lsd.highd`
(problem ``first_seed + i`` is accepted pair ``i``; never into a package folder).

**Parallelism and stopping.** Problems go to :class:`lsd.jobs.JobRunner`: local
worker processes (``workers``) or a Dask cluster (``scheduler``: an address or a
``distributed.Client``; its workers need this package installed). Ctrl-C or
SIGTERM stops every worker within seconds and keeps every shard written; the
problems in flight are computed again on resume. One writer per folder: a second
``lsd generate`` on the same folder is refused while the first runs.

Example:
    >>> import tempfile
    >>> from lsd.generate import GenerateConfig, run_generate
    >>> with tempfile.TemporaryDirectory() as out:
    ...     config = GenerateConfig(out, "lsd/Geometric2D-v0", 3, n_samples=300, runs=1, states_per_problem=5)
    ...     manifest = run_generate(config, progress=False)
    >>> manifest["complete"], manifest["counts"]["rows"]
    (True, 15)
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lsd.dataset_format import (
    FORMAT_VERSION,
    MANIFEST,
    SHARD_RE,
    TEMP_RE,
    new_manifest,
    read_manifest,
    sha256_file,
    write_manifest,
    write_shard,
)
from lsd.demonstrations import (
    BOTTLENECK_CANDIDATES,
    DEFAULT_RUNS,
    DEFAULT_SAMPLES,
    DEFAULT_STATES,
    PHASES,
    placed_phases,
    solve_demonstration,
)
from lsd.directory_lock import DirectoryLock
from lsd.jobs import JobInterrupted, JobRunner
from lsd.outputs import check_output_dir
from lsd_envs.registration import ENVS, make_env
from planners.core.validation import positive_int, seed_int
from planners.errors import DatasetError, InvalidInput
from planners.registry import PLANNERS, check_planner_options, planner_class
from wrappers.samplers import SamplerSpec, check_model_dir, set_decoder_threads

__all__ = ["DEFAULT_SHARD_SIZE", "SOURCES", "GenerateConfig", "generate_dataset", "run_generate"]

DEFAULT_SHARD_SIZE = 100
#: where demonstrations come from: planned (``planner``), the scripted lane-change drivers (``drivers``) or the
#: user's highD copy (``highd``)
SOURCES = ("planner", "drivers", "highd")
#: settings that define a dataset's content (a resume must match them all)
_SETTING_KEYS = ("env_id", "env_kwargs", "first_seed", "n_problems", "planner", "n_samples", "runs",
                 "states_per_problem", "shard_size", "store_paths", "sampler", "model_sha256", "planner_kwargs",
                 "dependent", "phases", "source", "highd_sha256")
#: what a manifest written before a setting existed means by it
_SETTING_DEFAULTS = {"sampler": "uniform", "model_sha256": None, "planner_kwargs": {}, "dependent": 1,
                     "phases": "even", "source": "planner", "highd_sha256": None}


@dataclass
class GenerateConfig:
    """What to generate, validated on construction.

    Attributes:
        out: dataset folder (created if needed).
        env_id: a registered lsd env id.
        n_problems: M, the number of problems (seeds ``first_seed .. first_seed + M − 1``).
        first_seed: S, the first problem seed.
        planner: a name of :data:`planners.registry.PLANNERS` (``fmt`` by default).
        n_samples: N, the planner's samples per run.
        runs: R, runs per problem (the cheapest solution is kept).
        states_per_problem: K, states stored per solved problem.
        shard_size: problems per shard (the unit of resumption).
        env_kwargs: keyword arguments for ``gym.make`` (recorded in the manifest).
        store_paths: keep each solution's waypoints in the shards.
        workers: local worker processes (1: in this process; None: ``os.cpu_count()``).
        scheduler: a Dask scheduler address or ``distributed.Client``; replaces ``workers``.
        overwrite: discard what ``out`` holds (manifest and shards) and start afresh.
        sampler: the planner's sampler spec: ``uniform`` (default), ``hybrid`` or
            ``learned:λ`` — *bootstrapped* demonstrations, planned with an earlier
            model's λ-mixture (whose uniform share keeps FMT*'s guarantees); the
            manifest records the model's sha256.
        model: the model folder a learned sampler needs (``lsd train --out``).
        dependent: states per dependent sample set (``lsd train --dependent``), recorded in the manifest.
        phases: where the states lie along each plan: ``"even"`` (ends included), ``"spread"`` (sets of
            ``dependent`` states, one in each ``dependent``-th of the plan:
            :func:`lsd.demonstrations.spread_phases`; ``states_per_problem`` a multiple of ``dependent``) or
            ``"bottleneck"`` (bottleneck targets: the ``states_per_problem`` least-clearance states of
            :data:`~lsd.demonstrations.BOTTLENECK_CANDIDATES` times as many even ones; planned sources only).
        source: ``"planner"`` (default), ``"drivers"`` or ``"highd"`` (module docstring; lane-change envs only,
            no sampler, model or planner options, one run).
        highd_dir: the highD folder ``source="highd"`` reads (``n_problems`` None: every accepted pair).
    """

    out: str | os.PathLike
    env_id: str
    n_problems: int
    first_seed: int = 0
    planner: str = "fmt"
    n_samples: int = DEFAULT_SAMPLES
    runs: int = DEFAULT_RUNS
    states_per_problem: int = DEFAULT_STATES
    shard_size: int = DEFAULT_SHARD_SIZE
    env_kwargs: dict = field(default_factory=dict)
    store_paths: bool = True
    workers: int | None = 1
    scheduler: Any = None
    overwrite: bool = False
    sampler: str = "uniform"
    model: str | os.PathLike | None = None
    planner_kwargs: dict = field(default_factory=dict)
    dependent: int = 1
    phases: str = "even"
    source: str = "planner"
    highd_dir: str | os.PathLike | None = None

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise InvalidInput("source", f"one of {list(SOURCES)}", self.source)
        if self.env_id not in ENVS:
            raise InvalidInput("env_id", f"one of {sorted(ENVS)}", self.env_id)
        if (self.source == "highd") != (self.highd_dir is not None):
            raise InvalidInput("highd_dir", "a highD folder exactly when source is 'highd'", self.highd_dir)
        if not (self.source == "highd" and self.n_problems is None):
            positive_int(self.n_problems, "n_problems")
        seed_int(self.first_seed, "first_seed", count=self.n_problems or 1)
        if self.planner not in PLANNERS:
            raise InvalidInput("planner", f"one of {sorted(PLANNERS)}", self.planner)
        for name in ("n_samples", "runs", "states_per_problem", "shard_size", "dependent"):
            positive_int(getattr(self, name), name)
        if self.phases not in PHASES:
            raise InvalidInput("phases", f"one of {list(PHASES)}", self.phases)
        placed_phases(self.states_per_problem, self.phases, self.dependent)  # spread: a whole number of sets
        if self.env_kwargs is None:
            self.env_kwargs = {}
        if not isinstance(self.env_kwargs, dict):
            raise InvalidInput("env_kwargs", "a dict of keyword arguments", self.env_kwargs)
        try:
            json.dumps(self.env_kwargs, allow_nan=False)
        except (TypeError, ValueError):
            raise InvalidInput("env_kwargs", "JSON-serialisable values", self.env_kwargs) from None
        self.env_kwargs = dict(self.env_kwargs)
        if self.scheduler is not None and self.workers not in (None, 1):
            raise InvalidInput("workers", "to be left out when a Dask scheduler is given", self.workers)
        if self.scheduler is not None:
            self.workers = 1
        else:
            self.workers = positive_int(os.cpu_count() or 1 if self.workers is None else self.workers, "workers")
        spec = SamplerSpec.parse(self.sampler, field="sampler")
        self.sampler = spec.text
        if "model" not in spec.needs and self.model is not None:
            raise InvalidInput("model", f"to be left out for sampler {spec.text!r} (it uses no model)", str(self.model))
        if "policy" in spec.needs:  # demonstrations are planned here; no RL policy is part of a dataset's recipe
            raise InvalidInput("sampler", "a sampler lsd generate can build (uniform, hybrid or learned:λ with "
                               "--model; rl-rollouts needs an RL policy, which a dataset's recipe has none of)",
                               spec.text)
        spec.require(model=self.model)
        self.planner_kwargs = check_planner_options(self.planner, self.planner_kwargs)
        if self.model is not None:
            self.model = str(self.model)
        if self.source in ("drivers", "highd"):
            if self.phases == "bottleneck":
                raise InvalidInput("phases", f"even or spread for source '{self.source}' (bottleneck targets are "
                                   "chosen along planned solutions)", self.phases)
            if not ENVS[self.env_id].entry_point_text.startswith("lsd_envs.envs.lane_change:"):
                raise InvalidInput("env_id", f"a lane-change env for source '{self.source}' (its demonstrations are "
                                   "two cars changing lanes)", self.env_id)
            for name, default in (("sampler", "uniform"), ("model", None), ("planner_kwargs", {}), ("runs", 1)):
                if getattr(self, name) != default and not (name == "runs" and self.runs == DEFAULT_RUNS):
                    raise InvalidInput(name, f"to be left out for source '{self.source}' (no planner runs)",
                                       getattr(self, name))
            self.runs = 1
        if self.source == "highd":
            from lsd.highd import check_out_of_package

            check_out_of_package(self.out)
            self.highd_dir = str(self.highd_dir)
        check_output_dir(self.out, "out")

    def record(self, model_sha256: str | None) -> dict:
        """The settings that define the dataset's content (the manifest's ``settings``)."""
        settings = {"format_version": FORMAT_VERSION, "env_id": self.env_id, "env_kwargs": self.env_kwargs,
                    "first_seed": int(self.first_seed), "n_problems": int(self.n_problems), "planner": self.planner,
                    "n_samples": int(self.n_samples), "runs": int(self.runs),
                    "states_per_problem": int(self.states_per_problem), "shard_size": int(self.shard_size),
                    "store_paths": bool(self.store_paths)}
        if self.sampler != "uniform":  # uniform datasets keep the settings (and digest) they always had
            settings.update(sampler=self.sampler, model_sha256=model_sha256)
        if self.planner_kwargs:  # likewise datasets planned with the planner's defaults
            settings["planner_kwargs"] = self.planner_kwargs
        if self.dependent != 1 or self.phases != "even":  # and datasets of single states, evenly placed
            settings.update(dependent=int(self.dependent), phases=self.phases)
        if self.source != "planner":
            settings.update(source=self.source, planner=None, n_samples=None, runs=1)
        return settings


def generate_dataset(out, env_id: str, n_problems: int, *, progress: bool = True,
                     on_shard: Callable[[dict], None] | None = None, **settings) -> dict:
    """``run_generate(GenerateConfig(out, env_id, n_problems, **settings))``: the keyword form."""
    return run_generate(GenerateConfig(out, env_id, n_problems, **settings), progress=progress, on_shard=on_shard)


def _solve_task(task: dict) -> dict:
    return solve_demonstration(**task)


def _drive_task(task: dict) -> dict:
    from lsd.drivers import driver_record

    return driver_record(**task)


def _drivers_summary(manifest: dict) -> dict:
    """The manifest's ``drivers``: parameter ranges, rejections by reason, acceptance, red-leads share."""
    from lsd.drivers import PARAMETER_RANGES, REASONS

    episodes = [e for s in manifest["shards"] for e in s.get("drivers", [])]
    rejected = {r: 0 for r in REASONS}
    for e in episodes:
        if not e["accepted"]:
            key = e["reason"].split(" (")[0]
            rejected[key] = rejected.get(key, 0) + 1
    accepted = [e for e in episodes if e["accepted"]]
    return {"module": "lsd.drivers", "episode_seed": "the problem's seed (SeedSequence([seed]))",
            "parameter_ranges": {k: list(v) for k, v in PARAMETER_RANGES.items()},
            "episodes": len(episodes), "accepted": len(accepted), "rejected": rejected,
            "acceptance": round(len(accepted) / len(episodes), 6) if episodes else None,
            "red_leads_share": round(sum(e["red_leads"] for e in accepted) / len(accepted), 6) if accepted else None}


def run_generate(config: GenerateConfig, *, progress: bool = True,
                 on_shard: Callable[[dict], None] | None = None) -> dict:
    """Make (or resume) the dataset ``config`` describes; see the module docstring.

    Args:
        config: what to generate.
        progress: show the progress bar (problems/s, ETA) on stderr.
        on_shard: called with each shard's manifest entry once it is recorded.

    Returns:
        The manifest (as written to ``out/manifest.json``).

    Raises:
        InvalidInput: a bad model for the env.
        DatasetError: ``out`` holds a dataset with other settings (and not ``overwrite``),
            or an unreadable manifest.
        JobInterrupted: SIGINT or SIGTERM; the message says what was kept.
    """
    if config.source == "highd":
        from lsd.highd import generate_highd

        return generate_highd(config, progress=progress, on_shard=on_shard)
    model_sha = None
    if config.model is not None:
        model_sha = check_model_dir(config.model, config.env_id, config.env_kwargs, config.first_seed)["tensors"]["sha256"]
    # the first problem checks the env and its kwargs here (not in a worker), refuses work that cannot fit
    # before anything is written, and tells the shapes
    env = make_env(config.env_id, **config.env_kwargs)
    env.reset(seed=int(config.first_seed))
    if config.source == "planner":
        planner_class(config.planner)(env.unwrapped.problem).check_memory(config.n_samples)
    directory = Path(config.out)
    directory.mkdir(parents=True, exist_ok=True)
    with DirectoryLock(directory, "lsd generate"):
        return _generate(config, directory, config.record(model_sha), env.unwrapped, progress, on_shard)


def _start(config: GenerateConfig, directory: Path, settings: dict) -> dict | None:
    """The manifest to resume (None: start afresh); clears what a fresh start or a killed run left."""
    settings_full = {**_SETTING_DEFAULTS, **settings}
    try:
        manifest = read_manifest(directory)
    except DatasetError:
        if not config.overwrite:
            raise
        manifest = None
    if manifest is not None and not config.overwrite:
        old = manifest.get("settings", {})
        before = {k: old.get(k, _SETTING_DEFAULTS.get(k)) for k in _SETTING_KEYS}
        diff = [k for k in _SETTING_KEYS if before[k] != settings_full[k]]
        if diff:
            detail = "; ".join(f"{k}: {before[k]!r} there, {settings_full[k]!r} now" for k in diff)
            raise DatasetError(f"{directory / MANIFEST}: holds a dataset made with other settings ({detail}); "
                               "pass --overwrite (overwrite=True) to replace it, or choose another folder")
    if config.overwrite:
        manifest = None
    elif manifest is None:
        orphans = sorted(f.name for f in directory.iterdir() if SHARD_RE.match(f.name))
        if orphans:
            raise DatasetError(f"{directory}: holds {len(orphans)} shard files ({orphans[0]}, ...) but no {MANIFEST}, so "
                               "their settings are unknown; pass --overwrite (overwrite=True) to replace them, or "
                               "choose another folder")
    for f in directory.iterdir():
        if TEMP_RE.match(f.name) or (manifest is None and (SHARD_RE.match(f.name) or f.name == MANIFEST)):
            f.unlink()
    return manifest


def _finished_shards(directory: Path, manifest: dict) -> dict[int, dict]:
    """The shards the manifest lists whose files are intact; drops the others from it."""
    done: dict[int, dict] = {}
    for entry in manifest["shards"]:
        path = directory / entry["file"]
        if path.is_file() and sha256_file(path) == entry["sha256"]:
            done[entry["index"]] = entry
        else:
            warnings.warn(f"{path}: listed in the manifest but missing or failing its sha256; computing it again",
                          stacklevel=3)
    if len(done) != len(manifest["shards"]):
        manifest["shards"] = list(done.values())
        write_manifest(directory, manifest)
    return done


def _generate(config: GenerateConfig, directory: Path, settings: dict, first, progress: bool, on_shard) -> dict:
    """The body of :func:`run_generate`, ``directory`` locked; ``first`` is the unwrapped env on the first problem."""
    manifest = _start(config, directory, settings)
    d = first.problem.dim
    y_dim = int(np.asarray(first.conditioning_vector()).size)
    n_shards = -(-config.n_problems // config.shard_size)
    if manifest is None:
        manifest = new_manifest(settings, first, n_shards)
        if settings.get("phases") == "bottleneck":
            manifest["recipe"] += (f"; phases bottleneck: instead, the {config.states_per_problem} least-clearance "
                                   f"(lsd.clearance) of {BOTTLENECK_CANDIDATES * config.states_per_problem} states "
                                   "spread so, in phase order")
        elif "phases" in settings:
            k = settings["dependent"]
            manifest["recipe"] += (f"; dependent sets of {k} states, phases {settings['phases']}"
                                   + (f": set j of S at (i + (j + 1/2) / S) / {k}, i < {k} (S = "
                                      f"{config.states_per_problem // k})" if settings["phases"] == "spread" else ""))
        if config.source == "drivers":
            placement = (f"dependent sets of {settings['dependent']} states, phases {settings['phases']}"
                         if "phases" in settings else "even phases, ends included")
            manifest["recipe"] = ("scripted IDM/MOBIL lane-change drivers (lsd.drivers), episode seed = problem "
                                  "seed, accepted when every 20 Hz step passes the motion check and the joint goal "
                                  f"is reached in 20 s; {config.states_per_problem} states of each accepted episode "
                                  f"at fractions of its duration ({placement}), exact on its constant-jerk steps")
    if config.source == "drivers":
        manifest["drivers"] = _drivers_summary(manifest)
    write_manifest(directory, manifest)
    done = _finished_shards(directory, manifest)

    def shard_seeds(i: int) -> range:
        lo = config.first_seed + i * config.shard_size
        return range(lo, min(lo + config.shard_size, config.first_seed + config.n_problems))

    pending = [i for i in range(n_shards) if i not in done]
    if config.source == "drivers":
        fn = _drive_task
        tasks = [{"env_id": config.env_id, "env_kwargs": config.env_kwargs, "seed": s,
                  "states_per_problem": config.states_per_problem, "phases": config.phases,
                  "dependent": config.dependent, "store_paths": config.store_paths}
                 for i in pending for s in shard_seeds(i)]
    else:
        fn = _solve_task
        tasks = [{"env_id": config.env_id, "env_kwargs": config.env_kwargs, "seed": s, "planner": config.planner,
                  "n_samples": config.n_samples, "runs": config.runs,
                  "states_per_problem": config.states_per_problem, "sampler": config.sampler, "model": config.model,
                  "planner_kwargs": config.planner_kwargs,
                  **({"phases": config.phases, "dependent": config.dependent} if "phases" in settings else {})}
                 for i in pending for s in shard_seeds(i)]
    if not tasks:
        return manifest
    runner = JobRunner(workers=config.workers, scheduler=config.scheduler, progress=progress,
                       desc=f"generate {config.env_id}", initializer=set_decoder_threads,
                       initargs=(1 if config.model is not None else None,))
    records: list[dict] = []
    solved = [0]

    def postfix(rec: dict) -> dict:
        solved[0] += rec["solved"]
        return {"solved": solved[0]}

    try:
        with closing(runner.map(fn, tasks, total=config.n_problems,
                                initial=config.n_problems - len(tasks), postfix=postfix)) as results:
            for rec in results:
                records.append(rec)
                i = (rec["seed"] - config.first_seed) // config.shard_size
                if len(records) < len(shard_seeds(i)):
                    continue
                entry = write_shard(directory, i, records, d, y_dim, config.runs, config.store_paths)
                if config.source == "drivers":
                    entry["drivers"] = [r["driver"] for r in records]
                records = []
                manifest["shards"].append(entry)
                if config.source == "drivers":
                    manifest["drivers"] = _drivers_summary(manifest)
                write_manifest(directory, manifest)
                if on_shard is not None:
                    on_shard(entry)
    except JobInterrupted as stop:
        c = manifest["counts"]
        stop.detail = (f"kept {c['shards_done']} of {c['shards_total']} shards ({c['problems_done']} problems) in "
                       f"{directory}; run the same command again to resume")
        raise
    return manifest

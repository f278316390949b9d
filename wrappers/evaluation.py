"""Learned vs uniform vs hybrid sampling on the same seeded problems: the engine of ``lsd evaluate``.

Every sampler runs on every problem at every sample budget with the same
planner; each run is one row of a tidy table (:data:`COLUMNS`). Sample generation
(the CVAE's decoding included) happens inside the planner's ``solve`` and so is
part of ``time_s``, as in the paper; model loading and training are not.

Work is split by problem: each finished problem's rows are written atomically
to ``OUT/parts/<index>.csv``, so an interrupted evaluation resumes without
redoing (or losing) finished problems; ``results.csv`` is assembled at the end
with ``normalized_cost`` = cost / the best cost any run found for that problem.

Sampler specs (as on the command line): ``uniform``, ``hybrid``, ``learned:λ``
(the λ-mixture of the learned and the uniform sampler; ``learned`` alone is λ = 0.5),
``learned:λ:decay`` (λ decaying per call).

Example:
    >>> import tempfile
    >>> from wrappers.evaluation import EvalConfig, run_evaluation
    >>> with tempfile.TemporaryDirectory() as out:
    ...     rows = run_evaluation(EvalConfig(env_id="lsd/Geometric2D-v0", samplers=["uniform", "hybrid"],
    ...                                      budgets=[100, 300], problems=2, out=out), progress=False)
    >>> len(rows), rows[0]["sampler"], rows[0]["n_samples"], rows[-1]["sampler"]
    (8, 'uniform', 100, 'hybrid')
"""

from __future__ import annotations

import csv
import io
import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from planners.core.files import atomic_write_bytes
from planners.errors import InvalidInput

#: columns of results.csv (the first seven are the documented contract)
COLUMNS = ["problem", "sampler", "n_samples", "success", "cost", "time_s", "collision_checks", "normalized_cost",
           "planner", "seed", "status", "n_used", "rejection_rate"]

PLANNER_NAMES = ("fmt", "prm", "rrt", "bit")


@dataclass
class SamplerSpec:
    """A parsed sampler spec: kind in {uniform, hybrid, learned}, λ and its decay."""

    text: str
    kind: str
    lam: float = 0.5
    decay: float = 1.0

    @classmethod
    def parse(cls, text: str) -> "SamplerSpec":
        parts = text.strip().split(":")
        kind = parts[0]
        if kind in ("uniform", "hybrid") and len(parts) == 1:
            return cls(text, kind)
        if kind == "learned" and 1 <= len(parts) <= 3:
            try:
                lam = float(parts[1]) if len(parts) > 1 else 0.5
                decay = float(parts[2]) if len(parts) > 2 else 1.0
            except ValueError:
                raise InvalidInput("--samplers", "learned[:λ[:decay]] with numbers", text) from None
            if not 0.0 <= lam <= 1.0 or not 0.0 < decay <= 1.0:
                raise InvalidInput("--samplers", "learned:λ with λ in [0, 1] (and decay in (0, 1])", text)
            return cls(text, kind, lam, decay)
        raise InvalidInput("--samplers", "uniform, hybrid or learned[:λ[:decay]]", text)


@dataclass
class EvalConfig:
    """What to evaluate.

    Attributes:
        env_id: registered environment id.
        samplers: sampler specs (see module docstring).
        budgets: sample budgets N.
        problems: number of problems (seeds first_seed, first_seed + 1, ...).
        planner: fmt, prm, rrt or bit.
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

    def validate(self) -> list[SamplerSpec]:
        specs = [SamplerSpec.parse(s) for s in self.samplers]
        if not specs:
            raise InvalidInput("--samplers", "at least one sampler", self.samplers)
        if len({s.text for s in specs}) != len(specs):
            raise InvalidInput("--samplers", "distinct samplers", self.samplers)
        if any(s.kind == "learned" for s in specs) and not self.model:
            raise InvalidInput("--model", "a model directory (a learned sampler is requested)", None)
        if not self.budgets or any((not isinstance(b, (int, np.integer))) or b < 1 for b in self.budgets):
            raise InvalidInput("--samples", "positive integers", self.budgets)
        if self.planner not in PLANNER_NAMES:
            raise InvalidInput("--planner", f"one of {list(PLANNER_NAMES)}", self.planner)
        if self.problems < 1:
            raise InvalidInput("--problems", "an integer >= 1", self.problems)
        if self.first_seed < 0:
            raise InvalidInput("--first-seed", "a non-negative integer", self.first_seed)
        if self.workers < 1:
            raise InvalidInput("--workers", "an integer >= 1", self.workers)
        return specs


def read_problem_file(path) -> list[dict]:
    """Problems of a JSONL file (one JSON object per line)."""
    from planners.errors import ProblemFileError

    out = []
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as err:
        raise ProblemFileError("file", "a readable JSONL file", f"{type(err).__name__}: {err.strerror}", str(path)) from None
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as err:
            raise ProblemFileError(f"line {i}", "a JSON object", err.msg, str(path)) from None
    if not out:
        raise ProblemFileError("file", "at least one problem", "an empty file", str(path))
    return out


# ------------------------------------------------------------------ one problem (runs in a worker)
_MODEL_CACHE: dict[str, tuple] = {}


def cached_model(model_dir: str):
    """``load_model(model_dir)``, loaded once per process: ``(model, config)``."""
    if model_dir not in _MODEL_CACHE:
        from wrappers.model_io import load_model

        _MODEL_CACHE[model_dir] = load_model(model_dir)
    return _MODEL_CACHE[model_dir]


def build_sampler(spec: SamplerSpec, env, model=None, seed: int = 0):
    """The sampler a spec names, for the env's current problem."""
    from planners.samplers import HybridSampler, MixtureSampler, UniformSampler

    problem = env.unwrapped.problem
    if spec.kind == "uniform":
        return UniformSampler(problem, rng=seed)
    if spec.kind == "hybrid":
        return HybridSampler(problem, rng=seed)
    from wrappers.learned_sampler import LearnedSampler

    dependent = model.x_dim // problem.dim
    learned = LearnedSampler(model, env.unwrapped.conditioning_vector(), problem, rng=seed, dependent=dependent)
    return MixtureSampler(learned, UniformSampler(problem, rng=seed + 1), lam=spec.lam, decay=spec.decay, rng=seed)


_WARM = False


def _warm_up() -> None:
    """Load the compiled kernels once per process so the first timed run is not a cold start."""
    global _WARM
    if not _WARM:
        from planners.core import box_world_problem
        from planners.fmt import FMTStar

        FMTStar(box_world_problem(([0, 0], [1, 1]), [([0.4, 0.4], [0.6, 0.6])], [0.1, 0.1], [0.9, 0.9], 0.05)).solve(50)
        _WARM = True


def evaluate_problem(task: dict) -> list[dict]:
    """All samplers x budgets on one problem; returns its rows (normalized_cost left empty)."""
    import gymnasium as gym

    import lsd_envs  # noqa: F401
    from lsd_envs.cli.plan import planner_class

    _warm_up()

    env = gym.make(task["env_id"], **task.get("env_kwargs", {}))
    if task.get("problem_json") is not None:
        env.reset(seed=task["index"], options={"problem": task["problem_json"]})
    else:
        env.reset(seed=task["seed"])
    problem = env.unwrapped.problem
    model = cached_model(task["model"])[0] if task.get("model") else None
    cls = planner_class(task["planner"])
    rows = []
    for text in task["samplers"]:
        spec = SamplerSpec.parse(text)
        for j, n in enumerate(task["budgets"]):
            run_seed = int(task["seed"]) * 1000 + j
            sampler = build_sampler(spec, env, model, seed=run_seed)
            planner = cls(problem, sampler, seed=run_seed)
            result = planner.solve(n_samples=n, time_limit=task.get("time_limit"))
            learned = getattr(sampler, "primary", None)
            rows.append({
                "problem": task["index"], "sampler": text, "n_samples": int(n), "success": bool(result.success),
                "cost": float(result.cost) if result.success else math.nan, "time_s": float(result.time_s),
                "collision_checks": int(result.collision_checks), "normalized_cost": math.nan,
                "planner": task["planner"], "seed": int(task["seed"]), "status": result.status.value,
                "n_used": int(result.n_used),
                "rejection_rate": float(learned.rejection_rate) if hasattr(learned, "rejection_rate") else math.nan,
            })
    env.close()
    return rows


# ------------------------------------------------------------------ files
def _write_csv_atomic(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=COLUMNS)
    writer.writeheader()
    for row in rows:
        writer.writerow({k: row.get(k, "") for k in COLUMNS})
    atomic_write_bytes(path, buf.getvalue().encode())


def _parse_value(key: str, value: str):
    if key in ("problem", "n_samples", "collision_checks", "seed", "n_used"):
        return int(value)
    if key == "success":
        return value == "True"
    if key in ("cost", "time_s", "normalized_cost", "rejection_rate"):
        return float(value) if value not in ("", "nan") else math.nan
    return value


def read_results(path) -> list[dict]:
    """Rows of a results CSV (typed)."""
    with open(path, newline="") as fh:
        return [{k: _parse_value(k, v) for k, v in row.items()} for row in csv.DictReader(fh)]


def add_normalized_cost(rows: list[dict]) -> list[dict]:
    """Set ``normalized_cost`` = cost / the best cost found for the same problem by any run."""
    best: dict[int, float] = {}
    for r in rows:
        if r["success"] and math.isfinite(r["cost"]):
            best[r["problem"]] = min(best.get(r["problem"], math.inf), r["cost"])
    for r in rows:
        b = best.get(r["problem"])
        r["normalized_cost"] = r["cost"] / b if r["success"] and b and b > 0 else math.nan
    return rows


def run_evaluation(config: EvalConfig, progress: bool = True, overwrite: bool = False) -> list[dict]:
    """Run (or resume) an evaluation; writes ``results.csv``, ``summary.md`` and plots to ``config.out``."""
    specs = config.validate()
    out = Path(config.out)
    parts = out / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    record = {k: v for k, v in asdict(config).items() if k not in ("workers", "out", "torch_threads")}
    cfg_path = out / "eval_config.json"
    if cfg_path.exists() and not overwrite:
        previous = json.loads(cfg_path.read_text())
        if previous != json.loads(json.dumps(record)):
            raise InvalidInput("--out", f"a fresh directory or one holding the same evaluation (see {cfg_path}; "
                               "pass --overwrite to start again)", str(out))
    elif overwrite:
        for p in parts.glob("*.csv"):
            p.unlink()
    from lsd_envs.worlds.problem_io import write_json_atomic

    write_json_atomic(cfg_path, record)
    if config.model:
        check_model(config.model, config.env_id, config.env_kwargs, config.first_seed)
    problems = read_problem_file(config.problem_file) if config.problem_file else None
    count = len(problems) if problems is not None else config.problems
    tasks = []
    for i in range(count):
        seed = config.first_seed + i
        if (parts / f"{i:06d}.csv").exists():
            continue
        tasks.append({"index": i, "seed": seed, "env_id": config.env_id, "samplers": [s.text for s in specs],
                      "budgets": [int(b) for b in config.budgets], "planner": config.planner, "model": config.model,
                      "time_limit": config.time_limit, "env_kwargs": config.env_kwargs,
                      "problem_json": problems[i] if problems is not None else None})
    bar = _progress(len(tasks), progress, f"evaluate {config.env_id}")
    if config.workers == 1 or len(tasks) <= 1:
        _worker_init(config.torch_threads)
        for task in tasks:
            _write_csv_atomic(parts / f"{task['index']:06d}.csv", evaluate_problem(task))
            bar.update(1)
    else:
        import multiprocessing as mp

        with ProcessPoolExecutor(max_workers=config.workers, mp_context=mp.get_context("spawn"),
                                 initializer=_worker_init, initargs=(config.torch_threads,)) as pool:
            futures = {pool.submit(evaluate_problem, t): t for t in tasks}
            from concurrent.futures import as_completed

            for fut in as_completed(futures):
                task = futures[fut]
                _write_csv_atomic(parts / f"{task['index']:06d}.csv", fut.result())
                bar.update(1)
    bar.close()
    rows = []
    for i in range(count):
        rows.extend(read_results(parts / f"{i:06d}.csv"))
    add_normalized_cost(rows)
    _write_csv_atomic(out / "results.csv", rows)
    (out / "summary.md").write_text(summary_markdown(rows, config))
    try:
        from wrappers.plots import plot_convergence

        plot_convergence(rows, out / "convergence.png", title=f"{config.env_id}, {config.planner.upper()}*, {count} problems")
    except ImportError:  # pragma: no cover - matplotlib is a core dependency
        pass
    return rows


def _worker_init(threads: int = 1) -> None:
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:  # pragma: no cover
        pass


def check_model(model_dir: str, env_id: str, env_kwargs: dict | None = None, seed: int = 0) -> dict:
    """The model in ``model_dir`` must be for ``env_id`` and take its conditioning vector; returns its config.

    Raises:
        ModelFileError: a model for another env, or of another conditioning size.
    """
    import gymnasium as gym

    import lsd_envs  # noqa: F401
    from planners.errors import ModelFileError

    model, meta = cached_model(model_dir)
    if meta.get("env_id") and meta["env_id"] != env_id:
        raise ModelFileError(f"{model_dir}: a model for {meta['env_id']}, not for --env {env_id}")
    env = gym.make(env_id, **(env_kwargs or {}))
    env.reset(seed=seed)
    y = env.unwrapped.conditioning_vector()
    if model.y_dim != y.size:
        raise ModelFileError(f"{model_dir}: the model takes conditions of {model.y_dim} values; {env_id} gives {y.size}")
    return meta

class _NoBar:
    def update(self, n):  # noqa: D401
        pass

    def close(self):
        pass


def _progress(total: int, enabled: bool, desc: str):
    if not enabled or total == 0:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="problem")


def summarize(rows: list[dict]) -> list[dict]:
    """Per sampler x budget: success rate, mean and std of normalized cost, median time."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["sampler"], r["n_samples"]), []).append(r)
    table = []
    for (sampler, n), rs in groups.items():
        costs = np.array([r["normalized_cost"] for r in rs if r["success"]])
        table.append({
            "sampler": sampler, "n_samples": n, "problems": len(rs),
            "success_rate": float(np.mean([r["success"] for r in rs])),
            "normalized_cost_mean": float(costs.mean()) if costs.size else math.nan,
            "normalized_cost_std": float(costs.std()) if costs.size else math.nan,
            "time_s_median": float(np.median([r["time_s"] for r in rs])),
            "time_s_mean": float(np.mean([r["time_s"] for r in rs])),
        })
    order = {s: i for i, s in enumerate(dict.fromkeys(r["sampler"] for r in rows))}
    return sorted(table, key=lambda t: (order[t["sampler"]], t["n_samples"]))


def summary_markdown(rows: list[dict], config: EvalConfig | None = None) -> str:
    """The summary table as markdown."""
    lines = []
    if config is not None:
        lines.append(f"{config.env_id}, planner {config.planner}, {len({r['problem'] for r in rows})} problems\n")
    lines.append("| sampler | N | success | normalized cost (mean ± std, solved) | median time (ms) |")
    lines.append("|---|---:|---:|---:|---:|")
    for t in summarize(rows):
        cost = "—" if math.isnan(t["normalized_cost_mean"]) else f"{t['normalized_cost_mean']:.3f} ± {t['normalized_cost_std']:.3f}"
        lines.append(f"| {t['sampler']} | {t['n_samples']} | {t['success_rate']:.2f} | {cost} | {t['time_s_median'] * 1e3:.1f} |")
    return "\n".join(lines) + "\n"

"""Demonstration datasets: near-optimal solutions of seeded problems, states spread along them.

A learned sampler (the CVAE of Ichter et al. 2018) is trained on states that lie
on near-optimal solutions, each paired with its problem's conditioning vector.
:func:`generate_dataset` (``lsd generate``) makes such a dataset and
:func:`load_dataset` reads it back.

**Recipe.** Problem ``i`` is the one ``env.reset(seed=first_seed + i)`` draws.
It is solved with FMT* (``n_samples`` = N = 4000 by default) ``runs`` = R = 3
times with different sampler seeds, run ``r`` seeded by
``SeedSequence([seed, r])``, and the cheapest solution is kept (ties: the
lowest ``r``). Nothing else feeds a problem's computation, so the same seeds give
the same dataset, byte for byte, whatever the backend or worker count.
Unsolved problems (no run found a path) add no rows; they are counted in the
manifest and listed by seed.

*How near-optimal* (measured on this project's 2-core development machine).
lsd/Geometric2D-v0, seeds 0–99, all solved, cost ratios to two references
(timings: one core, approximate):

=====================  ==========================  ===================================  =========
recipe                 / best of 3 at 4N = 16000   / exact optimum: mean, median, p90   s/problem
=====================  ==========================  ===================================  =========
N = 4000, R = 3        1.009 (median 1.007)        1.025, 1.015, 1.031                  0.13
N = 4000, R = 1        —                           1.041                                0.04
N = 2000, R = 3        1.026                       1.042, 1.022, 1.056                  0.05
N = 8000, R = 3        1.003                       1.019, 1.011, 1.019                  0.3
N = 16000, R = 3       1                           1.016, 1.007, 1.014                  0.8
=====================  ==========================  ===================================  =========

The exact optimum is a visibility graph over the cube corners (shortest path to
the goal centre minus the goal radius). The mean's tail (7 of 100 problems
above 5 %, worst 1.36) is problems whose optimum squeezes through a gap
narrower than about 0.01 between cubes (one is 1e-4 wide), which no sampler
at these N finds; FMT* at 16000 has the same tail. lsd/NarrowPassage-v0 (6-D
double integrator) is harder: on 8 problems best-of-3 at N = 1000 is 7.8 %
(median 1.5 %, worst 30 %) above best-of-3 at N = 4000, and N = 4000 costs
about 14 s per problem (three runs) against 1 s at N = 1000. Uniform sampling
is a poor teacher there: one run at N = 2000 is ~50% above the best cost known
for the problem, while the bootstrapped recipe below (two runs at N = 500 with
a previous model's λ-mixture, two rounds) is 1.5% above it at a third of the
time (benchmarks/RESULTS.md, section 3). Many of its problems (start and goal
in the same room) are solved by the direct start-to-goal trajectory, which
every run finds.

**Bootstrapped demonstrations.** ``sampler="learned:0.5"`` with ``model=DIR``
(``lsd generate --sampler learned:0.5 --model DIR``) plans every run with an
earlier model's λ-mixture instead of uniform samples, run ``r``'s learned and
uniform parts seeded from ``run_seed(seed, r)`` as in ``lsd evaluate``. The
uniform share keeps FMT*'s guarantees, and where uniform sampling at a
affordable N leaves solutions far from optimal (the double integrator's) the
mixture's are much cheaper at equal N, so a model trained on them is sharper:
one round of expert iteration. The manifest records the sampler and the
model's sha256 among the settings (a uniform dataset's settings, and digest,
are what they were before this option existed). Use training seeds only:
never the problems a model is evaluated on.

**States.** ``K = states_per_problem`` (default 50) states per solved problem,
spread evenly along the solution, both ends included (phases
``linspace(0, 1, K)``; K = 1 takes the midpoint):

* straight-line problems (``connection.straight``): evenly in arc length along
  the waypoint polyline;
* dynamical systems whose model has ``optimal_times`` and ``trajectory`` (the
  double integrator, an asymmetric connection): evenly in *time* along the
  optimal trajectories of the path's edges, positions and velocities from the
  closed-form trajectory;
* any other model: evenly in arc length along the model's discretized path.

Each row is paired with ``env.unwrapped.conditioning_vector()``.

**Storage.** ``DIR/manifest.json`` plus one compressed ``.npz`` shard per
``shard_size`` (default 100) consecutive seeds, ``shard-00000.npz``, ... Shard
arrays (``rows = K × solved problems in the shard``, ``p`` its problems):

========================  ================  ==========================================
``x``                     (rows, d) f32     states on the solutions
``y``                     (rows, y_dim) f32 the problem's conditioning vector
``problem``               (rows,) i64       the problem's seed (``env.reset(seed=...)``)
``cost``                  (rows,) f64       the cost of the solution the row lies on
``phase``                 (rows,) f32       fraction of arc length / time along it
``seeds``                 (p,) i64          every seed of the shard, solved or not
``solved``                (p,) bool         whether a solution was found
``problem_cost``          (p,) f64          best cost (inf when unsolved)
``run_costs``             (p, R) f64        the cost of each of the R runs
``problems_json``         (p,) str          ``env.unwrapped.problem_dict()`` as JSON
``path_offsets``          (p+1,) i64        problem i's waypoints are ``paths[o[i]:o[i+1]]``
``paths``                 (P, d) f64        the solution waypoints (``store_paths``)
========================  ================  ==========================================

Shards are written deterministically (fixed zip timestamps), so identical
content gives identical bytes and sha256. Every file is written to a temporary
name and moved into place with ``os.replace``; a shard counts as done only once
the manifest lists it (file name, rows, problems, sha256). The manifest
(``format`` ``"lsd-demonstrations"``, ``format_version`` 1) holds the
``settings`` that define the data (env id and kwargs, seeds, planner, N, R, K,
shard size), the env's registration and software versions, the column schema,
the shard list, counts, the unsolved seeds, ``complete`` and, once complete,
``dataset_sha256`` (a digest of the settings and the shard hashes: the
dataset's identity, e.g. a model's ``data_manifest_hash``).

**Resume.** Rerunning with the same settings skips the shards the manifest
lists (re-computing one whose file is missing or fails its hash, with a
warning) and computes the rest; the result equals an uninterrupted run.
Different settings against an existing dataset raise :class:`DatasetError`
unless ``overwrite=True``.

**Parallelism.** Problems are farmed out to local worker processes
(``workers``; ``concurrent.futures.ProcessPoolExecutor``, fork where available)
or to a Dask distributed cluster (``scheduler``: an address or a
``distributed.Client``; the workers need this package installed). A
problem in flight when a run is interrupted is computed again on resume (the
shards it belongs to were never written). Reading uses
``np.load(..., allow_pickle=False)`` only: no file is unpickled.

Example:
    >>> import tempfile
    >>> from lsd_envs.demonstrations import generate_dataset, load_dataset
    >>> with tempfile.TemporaryDirectory() as out:
    ...     manifest = generate_dataset(out, "lsd/Geometric2D-v0", 3, n_samples=300, runs=1,
    ...                                 states_per_problem=5, progress=False)
    ...     x, y, meta = load_dataset(out)
    >>> manifest["counts"]["solved"], x.shape, y.shape, meta["problem"][:5].tolist()
    (3, (15, 2), (15, 125), [0, 0, 0, 0, 0])
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import io
import json
import math
import multiprocessing
import os
import re
import sys
import threading
import time
import warnings
import zipfile
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np

from planners.core.files import atomic_write_bytes
from planners.core.validation import positive_int
from planners.errors import DatasetError, InvalidInput, MissingDependency

__all__ = [
    "FORMAT", "FORMAT_VERSION", "MANIFEST", "generate_dataset", "load_dataset", "load_problems", "load_shard",
    "solve_demonstration", "demonstration_states", "shard_name",
]

FORMAT = "lsd-demonstrations"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"
DEFAULT_SAMPLES = 4000
DEFAULT_RUNS = 3
DEFAULT_STATES = 50
DEFAULT_SHARD_SIZE = 100

_SHARD_RE = re.compile(r"^shard-\d{5,}\.npz$")
_TEMP_RE = re.compile(r"^\.(shard-\d{5,}\.npz|manifest\.json)\..+\.tmp$")  # left by a killed run
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
#: settings that define a dataset's content (a resume must match them all)
_SETTING_KEYS = ("env_id", "env_kwargs", "first_seed", "n_problems", "planner", "n_samples", "runs",
                 "states_per_problem", "shard_size", "store_paths", "sampler", "model_sha256")
#: what a manifest written before a setting existed means by it
_SETTING_DEFAULTS = {"sampler": "uniform", "model_sha256": None}


def shard_name(index: int) -> str:
    """File name of shard ``index``: ``shard-00000.npz``, ..."""
    return f"shard-{int(index):05d}.npz"


def run_seed(seed: int, run: int) -> int:
    """The sampler seed of run ``run`` on the problem of seed ``seed``: from ``SeedSequence([seed, run])``."""
    return int(np.random.SeedSequence([int(seed), int(run)]).generate_state(1, np.uint32)[0])


# ---------------------------------------------------------------------------------------------
# States along a solution
# ---------------------------------------------------------------------------------------------

def _phases(k: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, k) if k > 1 else np.array([0.5])


def _locate(cum: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Index of the segment of the cumulative table ``cum`` (m+1,) holding each ``s``."""
    m = cum.size - 1
    return np.clip(np.searchsorted(cum, s, side="right") - 1, 0, m - 1)


def _along_polyline(points: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Points at arc-length fractions ``phase`` (K,) along the polyline ``points`` (P, d)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = phase * cum[-1]
    i = _locate(cum, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        local = np.where(seg[i] > 0, (s - cum[i]) / seg[i], 0.0)
    local = np.clip(local, 0.0, 1.0)
    out = points[i] + local[:, None] * (points[i + 1] - points[i])
    out[phase >= 1.0] = points[-1]
    out[phase <= 0.0] = points[0]
    return out


def demonstration_states(problem, path, k: int) -> tuple[np.ndarray, np.ndarray, str]:
    """``k`` states spread evenly along the solution ``path`` of ``problem`` (see the module docstring).

    Args:
        problem: the :class:`~planners.core.problem.PlanningProblem` the path solves.
        path: waypoints, shape (m, d), m >= 1.
        k: number of states (>= 1).

    Returns:
        states (k, d) float64, phases (k,) in [0, 1], and the spacing used
        (``"arc_length"`` or ``"time"``).

    Example:
        >>> import numpy as np
        >>> from planners.core import box_world_problem
        >>> p = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.1], 0.05)
        >>> x, phase, how = demonstration_states(p, np.array([[0.1, 0.1], [0.5, 0.1], [0.9, 0.1]]), 5)
        >>> np.round(x[:, 0], 3).tolist(), how
        ([0.1, 0.3, 0.5, 0.7, 0.9], 'arc_length')
    """
    k = positive_int(k, "k")
    path = np.asarray(path, dtype=np.float64)
    if path.ndim != 2 or path.shape[0] < 1 or path.shape[1] != problem.dim:
        raise InvalidInput("path", f"waypoints of shape (m, {problem.dim}), m >= 1", f"shape {path.shape}")
    phase = _phases(k)
    conn = problem.connection
    if path.shape[0] == 1:
        return np.repeat(path, k, axis=0), phase, "arc_length"
    if getattr(conn, "straight", False):
        return _along_polyline(path, phase), phase, "arc_length"
    if hasattr(conn, "optimal_times") and hasattr(conn, "trajectory"):
        a, b = path[:-1], path[1:]
        T = np.asarray(conn.optimal_times(a, b), dtype=np.float64)
        cum = np.concatenate([[0.0], np.cumsum(T)])
        t = phase * cum[-1]
        i = _locate(cum, t)
        local = np.clip(t - cum[i], 0.0, T[i])
        pos, vel, _ = conn.trajectory(a[i], b[i], local[:, None], T=T[i])
        out = np.hstack([pos[:, 0], vel[:, 0]])
        out[phase >= 1.0] = path[-1]
        out[phase <= 0.0] = path[0]
        return out, phase, "time"
    dense = conn.path_states(path, resolution=1e-3)
    return _along_polyline(dense, phase), phase, "arc_length"


# ---------------------------------------------------------------------------------------------
# One problem (the unit of parallel work)
# ---------------------------------------------------------------------------------------------

_LOCAL = threading.local()  # one env per thread (Dask runs tasks in threads)


def _env(env_id: str, env_kwargs: dict):
    from lsd_envs.cli.common import make_env

    key = (env_id, json.dumps(env_kwargs, sort_keys=True))
    cache = getattr(_LOCAL, "envs", None)
    if cache is None:
        cache = _LOCAL.envs = {}
    if key not in cache:
        cache[key] = make_env(env_id, **env_kwargs)
    return cache[key]


def _run_sampler(spec_text: str, model_dir: str | None, env, seed: int):
    """The sampler of one demonstration run: None (the planner's uniform default) or the spec's sampler."""
    if spec_text == "uniform":
        return None
    from wrappers.evaluation import SamplerSpec, build_sampler, cached_model

    model = None
    if model_dir is not None:
        import torch

        torch.set_num_threads(1)  # small decoder batches; the parallelism is over problems
        model = cached_model(model_dir)[0]
    return build_sampler(SamplerSpec.parse(spec_text), env, model, seed=seed)


def solve_demonstration(env_id: str, env_kwargs: dict, seed: int, planner: str = "fmt",
                        n_samples: int = DEFAULT_SAMPLES, runs: int = DEFAULT_RUNS,
                        states_per_problem: int = DEFAULT_STATES, sampler: str = "uniform",
                        model: str | None = None) -> dict:
    """Solve the problem of ``seed`` (best of ``runs``) and spread states along the solution.

    ``sampler`` is a sampler spec of ``lsd evaluate`` (``uniform``, ``hybrid``,
    ``learned:λ``; a learned one needs the ``model`` folder): bootstrapped
    demonstrations, planned with an earlier model's λ-mixture.

    Returns a dict: ``seed``, ``solved``, ``cost``, ``run_costs`` (runs,),
    ``x`` (K, d) float32 (0 rows when unsolved), ``phase`` (K,), ``y`` (y_dim,)
    float32, ``path`` (m, d) or None, ``problem_json``, ``spacing``, ``time_s``.
    """
    from lsd_envs.cli.plan import planner_class

    t0 = time.perf_counter()
    env = _env(env_id, env_kwargs)
    env.reset(seed=int(seed))
    unwrapped = env.unwrapped
    problem = unwrapped.problem
    cls = planner_class(planner)
    run_costs = np.full(runs, np.inf)
    best = None
    for r in range(runs):
        rs = run_seed(seed, r)
        result = cls(problem, _run_sampler(sampler, model, env, rs), seed=rs).solve(n_samples=n_samples)
        if result.success:
            run_costs[r] = result.cost
            if best is None or result.cost < best.cost:
                best = result
    d = problem.dim
    out = {"seed": int(seed), "solved": best is not None, "run_costs": run_costs,
           "y": np.asarray(unwrapped.conditioning_vector(), dtype=np.float32),
           "problem_json": json.dumps(unwrapped.problem_dict(), separators=(",", ":")),
           "cost": math.inf, "path": None, "x": np.zeros((0, d), np.float32), "phase": np.zeros(0, np.float32),
           "spacing": None, "n_invalid": 0}
    if best is not None:
        states, phase, spacing = demonstration_states(problem, best.path, states_per_problem)
        x = states.astype(np.float32)
        out.update(cost=float(best.cost), path=np.asarray(best.path, dtype=np.float64), x=x,
                   phase=phase.astype(np.float32), spacing=spacing,
                   n_invalid=int((~problem.is_valid(x.astype(np.float64))).sum()))
    out["time_s"] = time.perf_counter() - t0
    return out


# ---------------------------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------------------------

def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """A compressed ``.npz`` with fixed timestamps (same arrays -> same bytes), no pickles."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.ascontiguousarray(arr), allow_pickle=False)
    return buf.getvalue()


def _shard_arrays(records: list[dict], d: int, y_dim: int, runs: int, store_paths: bool) -> dict[str, np.ndarray]:
    solved = [r for r in records if r["solved"]]
    k_rows = [r["x"].shape[0] for r in solved]
    arrays = {
        "x": np.concatenate([r["x"] for r in solved]) if solved else np.zeros((0, d), np.float32),
        "y": (np.concatenate([np.broadcast_to(r["y"], (n, y_dim)) for r, n in zip(solved, k_rows)])
              if solved else np.zeros((0, y_dim), np.float32)).astype(np.float32),
        "problem": np.repeat(np.array([r["seed"] for r in solved], dtype=np.int64), k_rows),
        "cost": np.repeat(np.array([r["cost"] for r in solved], dtype=np.float64), k_rows),
        "phase": np.concatenate([r["phase"] for r in solved]).astype(np.float32) if solved else np.zeros(0, np.float32),
        "seeds": np.array([r["seed"] for r in records], dtype=np.int64),
        "solved": np.array([r["solved"] for r in records], dtype=bool),
        "problem_cost": np.array([r["cost"] for r in records], dtype=np.float64),
        "run_costs": np.array([r["run_costs"] for r in records], dtype=np.float64).reshape(len(records), runs),
        "problems_json": np.array([r["problem_json"] for r in records], dtype=str),
    }
    if store_paths:
        paths = [r["path"] if r["path"] is not None else np.zeros((0, d)) for r in records]
        offsets = np.zeros(len(records) + 1, dtype=np.int64)
        np.cumsum([p.shape[0] for p in paths], out=offsets[1:])
        arrays["path_offsets"] = offsets
        arrays["paths"] = np.concatenate(paths).astype(np.float64) if paths else np.zeros((0, d))
    return arrays


def _write_shard(directory: Path, index: int, records: list[dict], d: int, y_dim: int, runs: int,
                 store_paths: bool) -> dict:
    """Write shard ``index`` from its problems' records (in seed order); return its manifest entry."""
    arrays = _shard_arrays(records, d, y_dim, runs, store_paths)
    data = _npz_bytes(arrays)
    name = shard_name(index)
    atomic_write_bytes(directory / name, data)
    return {"index": index, "file": name, "first_seed": records[0]["seed"], "n_problems": len(records),
            "n_solved": int(arrays["solved"].sum()), "rows": int(arrays["x"].shape[0]),
            "rows_invalid": int(sum(r["n_invalid"] for r in records)),
            "unsolved_seeds": [r["seed"] for r in records if not r["solved"]],
            "sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data),
            "compute_s": round(sum(r["time_s"] for r in records), 3)}


def load_shard(path, sha256: str | None = None) -> dict[str, np.ndarray]:
    """Read one shard (``np.load(..., allow_pickle=False)``), checking its sha256 when given.

    Raises:
        DatasetError: the file is missing, unreadable, not an ``.npz``, or its hash differs.
    """
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: expected a shard file, got nothing there (rerun `lsd generate` to rebuild it)")
    if sha256 is not None:
        got = _sha256_file(path)
        if got != sha256:
            raise DatasetError(f"{path}: expected sha256 {sha256}, got {got} (the shard is corrupt or from "
                               "another run; delete it and rerun `lsd generate` to rebuild it)")
    try:
        with np.load(path, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except Exception as err:  # zipfile.BadZipFile, ValueError, OSError, EOFError, ...
        raise DatasetError(f"{path}: expected a readable .npz shard, got {type(err).__name__}: {err}") from None


def _read_manifest(directory: Path) -> dict | None:
    path = directory / MANIFEST
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise DatasetError(f"{path}: expected a JSON manifest, got {type(err).__name__}: {err}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise DatasetError(f"{path}: expected a manifest with format {FORMAT!r}, got "
                           f"{manifest.get('format') if isinstance(manifest, dict) else type(manifest).__name__!r}")
    if manifest.get("format_version") != FORMAT_VERSION:
        raise DatasetError(f"{path}: expected format_version {FORMAT_VERSION}, got {manifest.get('format_version')!r}")
    return manifest


def _dataset_digest(manifest: dict) -> str:
    body = {"settings": manifest["settings"], "shards": [[s["file"], s["sha256"]] for s in manifest["shards"]]}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _write_manifest(directory: Path, manifest: dict) -> None:
    shards = sorted(manifest["shards"], key=lambda s: s["index"])
    manifest["shards"] = shards
    done = sum(s["n_problems"] for s in shards)
    solved = sum(s["n_solved"] for s in shards)
    manifest["counts"] = {
        "problems_total": manifest["settings"]["n_problems"],
        "problems_done": done,
        "solved": solved,
        "unsolved": done - solved,
        "rows": sum(s["rows"] for s in shards),
        "rows_invalid": sum(s.get("rows_invalid", 0) for s in shards),
        "shards_total": manifest["n_shards"],
        "shards_done": len(shards),
    }
    manifest["unsolved_seeds"] = [seed for s in shards for seed in s["unsolved_seeds"]]
    manifest["complete"] = len(shards) == manifest["n_shards"]
    manifest["dataset_sha256"] = _dataset_digest(manifest) if manifest["complete"] else None
    manifest["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    atomic_write_bytes(directory / MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode())


# ---------------------------------------------------------------------------------------------
# Backends
# ---------------------------------------------------------------------------------------------

def _run_local(fn: Callable, jobs: list[tuple], workers: int) -> Iterator[dict]:
    """Results of ``fn(*job)`` as they complete; in-process for one worker."""
    if workers == 1:
        for job in jobs:
            yield fn(*job)
        return
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(method))
    try:
        todo = iter(jobs)
        running = set()
        for job in todo:
            running.add(ex.submit(fn, *job))
            if len(running) >= 4 * workers:
                break
        while running:
            done, running = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for fut in sorted(done, key=lambda f: f.result()["seed"]):
                yield fut.result()
            for job in todo:
                running.add(ex.submit(fn, *job))
                if len(running) >= 4 * workers:
                    break
    finally:
        ex.shutdown(wait=True, cancel_futures=True)


def _run_dask(fn: Callable, jobs: list[tuple], scheduler) -> Iterator[dict]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise MissingDependency("dask", "dask", "Generating on a Dask cluster (--scheduler)") from None
    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        threads = sum(client.nthreads().values()) or 1
        todo = iter(jobs)
        first = [client.submit(fn, *job, pure=False) for _, job in zip(range(4 * threads), todo)]
        pool = as_completed(first)
        for fut in pool:
            result = fut.result()
            fut.release()
            yield result
            for job in todo:
                pool.add(client.submit(fn, *job, pure=False))
                break
    finally:
        if own:
            client.close()


# ---------------------------------------------------------------------------------------------
# Generate
# ---------------------------------------------------------------------------------------------

def _software() -> dict:
    import platform

    versions = {"python": platform.python_version(), "numpy": np.__version__}
    try:
        from importlib.metadata import version

        versions["lsd"] = version("lsd")
    except Exception:  # not installed as a distribution
        versions["lsd"] = None
    return versions


class _DirectoryLock:
    """An exclusive, non-blocking ``flock`` on ``DIR/.lock`` (released when the process dies); no-op without fcntl."""

    def __init__(self, directory: Path):
        self.path = directory / ".lock"
        self.fh = None

    def __enter__(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return self
        self.fh = open(self.path, "a")
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.fh.close()
            self.fh = None
            raise DatasetError(f"{self.path.parent}: expected no other `lsd generate` writing there, got one "
                               f"holding {self.path}") from None
        return self

    def __exit__(self, *exc):
        if self.fh is not None:
            self.fh.close()  # closing releases the lock
            self.fh = None


def _validate(env_id, n_problems, first_seed, planner, n_samples, runs, states_per_problem, shard_size, env_kwargs,
              workers):
    from lsd_envs.cli.plan import PLANNERS
    from lsd_envs.registration import ENVS

    if env_id not in ENVS:
        raise InvalidInput("env_id", f"one of {sorted(ENVS)}", env_id)
    positive_int(n_problems, "n_problems")
    positive_int(first_seed, "first_seed", minimum=0)
    if planner not in PLANNERS:
        raise InvalidInput("planner", f"one of {sorted(PLANNERS)}", planner)
    positive_int(n_samples, "n_samples")
    positive_int(runs, "runs")
    positive_int(states_per_problem, "states_per_problem")
    positive_int(shard_size, "shard_size")
    if workers is not None:
        positive_int(workers, "workers")
    if not isinstance(env_kwargs, dict):
        raise InvalidInput("env_kwargs", "a dict of keyword arguments", env_kwargs)
    try:
        json.dumps(env_kwargs, allow_nan=False)
    except (TypeError, ValueError):
        raise InvalidInput("env_kwargs", "JSON-serialisable values", env_kwargs) from None


def _new_manifest(settings: dict, env, n_shards: int) -> dict:
    """A fresh manifest (no shards yet) for ``settings``; ``env`` is the unwrapped env after a reset."""
    from lsd_envs.registration import ENVS

    st = settings
    env_id, runs, d = st["env_id"], st["runs"], env.problem.dim
    y_dim = int(np.asarray(env.conditioning_vector()).size)
    entry, reg_kwargs, _, description = ENVS[env_id]
    y_doc = (type(env).conditioning_vector.__doc__ or "").strip().splitlines()
    return {
        "format": FORMAT, "format_version": FORMAT_VERSION, "settings": settings,
        "env": {"id": env_id, "version": env_id.rsplit("-", 1)[-1], "entry_point": entry,
                "registered_kwargs": reg_kwargs, "kwargs": st["env_kwargs"], "description": description},
        "seeds": {"first": st["first_seed"], "count": st["n_problems"],
                  "rule": "problem i is env.reset(seed=first + i); run r of a problem seeds its sampler "
                          "with SeedSequence([seed, r])"},
        "recipe": f"best of {runs} {st['planner']} runs with n_samples={st['n_samples']}"
                  + (f" and sampler {st['sampler']} (model sha256 {st['model_sha256']})"
                     if st.get("sampler", "uniform") != "uniform" else "") + "; "
                  f"{st['states_per_problem']} states "
                  "spread evenly along the solution (arc length, or time for trajectory models)",
        "software": _software(),
        "x_dim": d, "y_dim": y_dim,
        "columns": {
            "x": {"shape": ["rows", d], "dtype": "float32", "meaning": "a state on a near-optimal solution",
                  "names": list(env.problem.space.names)},
            "y": {"shape": ["rows", y_dim], "dtype": "float32",
                  "meaning": "env.unwrapped.conditioning_vector(): " + (y_doc[0] if y_doc else "")},
            "problem": {"shape": ["rows"], "dtype": "int64", "meaning": "the problem's seed"},
            "cost": {"shape": ["rows"], "dtype": "float64", "meaning": "cost of the row's solution"},
            "phase": {"shape": ["rows"], "dtype": "float32",
                      "meaning": "fraction of arc length (or time) along the solution"},
            "seeds": {"shape": ["p"], "dtype": "int64", "meaning": "every seed of the shard"},
            "solved": {"shape": ["p"], "dtype": "bool", "meaning": "whether a solution was found"},
            "problem_cost": {"shape": ["p"], "dtype": "float64", "meaning": "best cost, inf when unsolved"},
            "run_costs": {"shape": ["p", runs], "dtype": "float64", "meaning": "cost of each run"},
            "problems_json": {"shape": ["p"], "dtype": "str", "meaning": "env.unwrapped.problem_dict() as JSON"},
            **({"path_offsets": {"shape": ["p + 1"], "dtype": "int64",
                                 "meaning": "paths[path_offsets[i]:path_offsets[i+1]] is problem i's path"},
                "paths": {"shape": ["P", d], "dtype": "float64", "meaning": "solution waypoints"}}
               if st["store_paths"] else {}),
        },
        "n_shards": n_shards, "shards": [], "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def generate_dataset(out, env_id: str, n_problems: int, *, first_seed: int = 0, planner: str = "fmt",
                     n_samples: int = DEFAULT_SAMPLES, runs: int = DEFAULT_RUNS,
                     states_per_problem: int = DEFAULT_STATES, shard_size: int = DEFAULT_SHARD_SIZE,
                     env_kwargs: dict | None = None, store_paths: bool = True, workers: int | None = 1,
                     scheduler=None, overwrite: bool = False, progress: bool = True,
                     on_shard: Callable[[dict], None] | None = None, sampler: str = "uniform",
                     model: str | os.PathLike | None = None) -> dict:
    """Make (or resume) a demonstration dataset in ``out``; see the module docstring.

    Args:
        out: dataset folder (created if needed).
        env_id: a registered lsd env id.
        n_problems: M, the number of problems (seeds ``first_seed .. first_seed + M − 1``).
        first_seed: S, the first problem seed.
        planner: ``fmt`` (default), ``prm``, ``rrt`` or ``bit``.
        n_samples: N, the planner's samples per run.
        runs: R, runs per problem (the cheapest solution is kept).
        states_per_problem: K, states stored per solved problem.
        shard_size: problems per shard (the unit of resumption).
        env_kwargs: keyword arguments for ``gym.make`` (recorded in the manifest).
        store_paths: keep each solution's waypoints in the shards.
        workers: local worker processes (1: in this process; None: ``os.cpu_count()``).
        scheduler: a Dask scheduler address or ``distributed.Client``; replaces ``workers``.
        overwrite: discard what ``out`` holds (manifest and shards) and start afresh.
        progress: show a tqdm bar (problems/s, ETA) on stderr.
        on_shard: called with each shard's manifest entry once it is recorded.
        sampler: the planner's sampler, a spec as ``lsd evaluate --samplers`` spells it:
            ``uniform`` (default), ``hybrid`` or ``learned:λ`` — *bootstrapped*
            demonstrations, planned with an earlier model's λ-mixture (whose uniform
            share keeps FMT*'s guarantees); the manifest records the model's sha256.
        model: the model folder a learned sampler needs (``lsd train --out``).

    Returns:
        The manifest (as written to ``out/manifest.json``).

    Raises:
        InvalidInput: a bad argument.
        DatasetError: ``out`` holds a dataset with other settings (and not ``overwrite``),
            or an unreadable manifest.
        MissingDependency: ``scheduler`` given without dask installed.
    """
    env_kwargs = {} if env_kwargs is None else env_kwargs
    _validate(env_id, n_problems, first_seed, planner, n_samples, runs, states_per_problem, shard_size, env_kwargs,
              workers)
    env_kwargs = dict(env_kwargs)
    sampler, model, model_sha = _check_sampler(sampler, model, env_id, env_kwargs, first_seed)
    if scheduler is not None and workers not in (None, 1):
        raise InvalidInput("workers", "to be left out when a Dask scheduler is given", workers)
    workers = int(workers or os.cpu_count() or 1)
    directory = Path(out)
    if directory.exists() and not directory.is_dir():
        raise InvalidInput("out", "a folder", str(directory))
    directory.mkdir(parents=True, exist_ok=True)
    with _DirectoryLock(directory):
        return _generate(directory, env_id, n_problems, first_seed, planner, n_samples, runs, states_per_problem,
                         shard_size, env_kwargs, store_paths, workers, scheduler, overwrite, progress, on_shard,
                         sampler, model, model_sha)


def _check_sampler(sampler, model, env_id: str, env_kwargs: dict, first_seed: int):
    """Validate the demonstration sampler; returns (spec text, model folder or None, model sha256 or None)."""
    from wrappers.evaluation import SamplerSpec

    if not isinstance(sampler, str):
        raise InvalidInput("sampler", "a sampler spec string such as 'uniform' or 'learned:0.5'", sampler)
    spec = SamplerSpec.parse(sampler)
    if spec.kind != "learned":
        if model is not None:
            raise InvalidInput("model", f"to be left out for sampler {sampler!r} (only learned samplers use one)",
                               str(model))
        return spec.text, None, None
    if model is None:
        raise InvalidInput("model", f"a model folder (sampler {sampler!r} is learned)", None)
    from wrappers.evaluation import check_model

    model = str(model)
    return spec.text, model, check_model(model, env_id, env_kwargs, first_seed)["tensors"]["sha256"]


def _generate(directory, env_id, n_problems, first_seed, planner, n_samples, runs, states_per_problem, shard_size,
              env_kwargs, store_paths, workers, scheduler, overwrite, progress, on_shard, sampler, model,
              model_sha) -> dict:
    """The body of :func:`generate_dataset`, arguments validated, ``directory`` locked."""
    settings = {"format_version": FORMAT_VERSION, "env_id": env_id, "env_kwargs": env_kwargs,
                "first_seed": int(first_seed), "n_problems": int(n_problems), "planner": planner,
                "n_samples": int(n_samples), "runs": int(runs), "states_per_problem": int(states_per_problem),
                "shard_size": int(shard_size), "store_paths": bool(store_paths)}
    if sampler != "uniform":  # uniform datasets keep the settings (and digest) they always had
        settings.update(sampler=sampler, model_sha256=model_sha)
    settings_full = {**_SETTING_DEFAULTS, **settings}

    try:
        manifest = _read_manifest(directory)
    except DatasetError:
        if not overwrite:
            raise
        manifest = None
    if manifest is not None and not overwrite:
        old = manifest.get("settings", {})
        before = {k: old.get(k, _SETTING_DEFAULTS.get(k)) for k in _SETTING_KEYS}
        diff = [k for k in _SETTING_KEYS if before[k] != settings_full[k]]
        if diff:
            detail = "; ".join(f"{k}: {before[k]!r} there, {settings_full[k]!r} now" for k in diff)
            raise DatasetError(f"{directory / MANIFEST}: holds a dataset made with other settings ({detail}); "
                               "pass --overwrite (overwrite=True) to replace it, or choose another folder")
    if overwrite or manifest is None:
        manifest = None
    for f in directory.iterdir():
        if _TEMP_RE.match(f.name) or (manifest is None and (_SHARD_RE.match(f.name) or f.name == MANIFEST)):
            f.unlink()

    # the first problem tells the shapes (and checks the env and its kwargs here, not in a worker)
    env = _env(env_id, env_kwargs)
    env.reset(seed=int(first_seed))
    d = env.unwrapped.problem.dim
    y_dim = int(np.asarray(env.unwrapped.conditioning_vector()).size)
    n_shards = -(-n_problems // shard_size)

    if manifest is None:
        manifest = _new_manifest(settings, env.unwrapped, n_shards)
    _write_manifest(directory, manifest)

    # which shards are done (listed and intact)
    done: dict[int, dict] = {}
    for entry in manifest["shards"]:
        path = directory / entry["file"]
        if path.is_file() and _sha256_file(path) == entry["sha256"]:
            done[entry["index"]] = entry
        else:
            warnings.warn(f"{path}: listed in the manifest but missing or failing its sha256; computing it again",
                          stacklevel=2)
    if len(done) != len(manifest["shards"]):
        manifest["shards"] = list(done.values())
        _write_manifest(directory, manifest)

    def shard_seeds(i: int) -> range:
        lo = first_seed + i * shard_size
        return range(lo, min(lo + shard_size, first_seed + n_problems))

    pending = [i for i in range(n_shards) if i not in done]
    jobs = [(env_id, env_kwargs, s, planner, n_samples, runs, states_per_problem, sampler, model) for i in pending
            for s in shard_seeds(i)]
    if not jobs:
        return manifest

    from tqdm.auto import tqdm

    bar = tqdm(total=n_problems, initial=n_problems - len(jobs), unit="problem", desc=f"generate {env_id}",
               disable=not progress, file=sys.stderr, smoothing=0.05)
    buffers: dict[int, dict[int, dict]] = {i: {} for i in pending}
    solved_count = 0
    results: Iterable[dict] = (_run_dask(solve_demonstration, jobs, scheduler) if scheduler is not None
                               else _run_local(solve_demonstration, jobs, workers))
    try:
        for rec in results:
            i = (rec["seed"] - first_seed) // shard_size
            buffers[i][rec["seed"]] = rec
            solved_count += rec["solved"]
            bar.update(1)
            bar.set_postfix(solved=solved_count, refresh=False)
            if len(buffers[i]) < len(shard_seeds(i)):
                continue
            got = buffers.pop(i)
            entry = _write_shard(directory, i, [got[s] for s in shard_seeds(i)], d, y_dim, runs, store_paths)
            manifest["shards"].append(entry)
            _write_manifest(directory, manifest)
            if on_shard is not None:
                on_shard(entry)
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()
        bar.close()
    return manifest


# ---------------------------------------------------------------------------------------------
# Load
# ---------------------------------------------------------------------------------------------

def load_dataset(directory, *, verify: bool = True, allow_partial: bool = False) -> tuple[np.ndarray, np.ndarray, dict]:
    """Read a dataset: states ``x`` (rows, d) float32, conditions ``y`` (rows, y_dim) float32, ``meta``.

    Args:
        directory: the dataset folder.
        verify: check every shard's sha256 against the manifest.
        allow_partial: read an unfinished dataset (its completed shards).

    Returns:
        ``x``, ``y`` and ``meta``: a dict with ``problem`` (rows,) int64 seeds,
        ``cost`` (rows,), ``phase`` (rows,), ``manifest`` (the parsed manifest),
        ``dataset_sha256``, ``env_id`` and ``directory``.

    Raises:
        DatasetError: no or a bad manifest, an unfinished dataset (without
            ``allow_partial``), or a shard that is missing, unreadable, of the
            wrong shape or failing its hash — the message names the file.
    """
    directory = Path(directory)
    manifest = _read_manifest(directory)
    if manifest is None:
        raise DatasetError(f"{directory / MANIFEST}: expected a dataset manifest, got no such file")
    if not manifest.get("complete") and not allow_partial:
        c = manifest.get("counts", {})
        raise DatasetError(f"{directory}: expected a complete dataset, got {c.get('shards_done')} of "
                           f"{c.get('shards_total')} shards (rerun the same `lsd generate` to finish it, "
                           "or pass allow_partial=True)")
    d, y_dim = manifest["x_dim"], manifest["y_dim"]
    parts = {k: [] for k in ("x", "y", "problem", "cost", "phase")}
    for entry in sorted(manifest["shards"], key=lambda s: s["index"]):
        path = directory / entry["file"]
        arrays = load_shard(path, entry["sha256"] if verify else None)
        shapes = {"x": (entry["rows"], d), "y": (entry["rows"], y_dim), "problem": (entry["rows"],),
                  "cost": (entry["rows"],), "phase": (entry["rows"],)}
        for key, shape in shapes.items():
            if key not in arrays or arrays[key].shape != shape:
                got = arrays[key].shape if key in arrays else "no such array"
                raise DatasetError(f"{path}: expected array {key!r} of shape {shape}, got {got}")
            parts[key].append(arrays[key])
    cat = {k: (np.concatenate(v) if v else None) for k, v in parts.items()}
    x = cat["x"] if cat["x"] is not None else np.zeros((0, d), np.float32)
    y = cat["y"] if cat["y"] is not None else np.zeros((0, y_dim), np.float32)
    meta = {"problem": cat["problem"] if cat["problem"] is not None else np.zeros(0, np.int64),
            "cost": cat["cost"] if cat["cost"] is not None else np.zeros(0),
            "phase": cat["phase"] if cat["phase"] is not None else np.zeros(0, np.float32),
            "manifest": manifest, "dataset_sha256": manifest.get("dataset_sha256"),
            "env_id": manifest["settings"]["env_id"], "directory": str(directory)}
    return x, y, meta


def load_problems(directory, *, verify: bool = True) -> dict[int, dict]:
    """Every problem of a dataset (solved or not) as ``{seed: problem_dict}``, from the shards' JSON.

    ``env.reset(options={"problem": load_problems(d)[seed]})`` sets the problem a row came from.
    """
    directory = Path(directory)
    manifest = _read_manifest(directory)
    if manifest is None:
        raise DatasetError(f"{directory / MANIFEST}: expected a dataset manifest, got no such file")
    out: dict[int, dict] = {}
    for entry in sorted(manifest["shards"], key=lambda s: s["index"]):
        arrays = load_shard(directory / entry["file"], entry["sha256"] if verify else None)
        for seed, text in zip(arrays["seeds"].tolist(), arrays["problems_json"].tolist()):
            out[int(seed)] = json.loads(text)
    return out

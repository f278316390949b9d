"""Demonstrations: one seeded problem solved near-optimally, states spread along its solution.

A learned sampler (the CVAE of Ichter et al. 2018) is trained on states that lie
on near-optimal solutions, each paired with its problem's conditioning vector.
:func:`solve_demonstration` computes one problem's rows (the unit of parallel
work of :mod:`lsd.generate`, ``lsd generate``); :mod:`lsd.dataset_format` stores them.

**Recipe.** Problem ``i`` is the one ``env.reset(seed=first_seed + i)`` draws.
It is solved with FMT* (``n_samples`` = N = 4000 by default) ``runs`` = R = 3
times with different sampler seeds, run ``r`` seeded by
``SeedSequence([seed, r])`` (:func:`lsd.seeding.demonstration_run_seed`), and the cheapest solution is kept (ties: the
lowest ``r``). Nothing else feeds a problem's computation, so the same seeds give
the same dataset, byte for byte, whatever the backend or worker count.
Unsolved problems (no run found a path) add no rows; they are counted in the
manifest and listed by seed.

How near-optimal the recipe is, on Geometric2D against the exact optimum and on
NarrowPassage against bootstrapped rounds, is measured in benchmarks/RESULTS.md
(sections 3 and 14).

**Bootstrapped demonstrations.** ``sampler="learned:0.5"`` with ``model=DIR``
(``lsd generate --sampler learned:0.5 --model DIR``) plans every run with an
earlier model's λ-mixture instead of uniform samples, built by
:func:`wrappers.samplers.make_sampler` with run ``r``'s seed
``demonstration_run_seed(seed, r)`` (as ``lsd evaluate`` builds its samplers). The
uniform share keeps FMT*'s guarantees, and where uniform sampling at a
affordable N leaves solutions far from optimal (the double integrator's) the
mixture's are much cheaper at equal N, so a model trained on them is sharper:
one round of expert iteration. The manifest records the sampler and the
model's sha256 among the settings (a uniform dataset's settings, and digest,
are what they were before this option existed). Use training seeds only:
never the problems a model is evaluated on.

**States.** ``K = states_per_problem`` (default 50) states per solved problem,
spread evenly along the solution, both ends included (phases
``linspace(0, 1, K)``; K = 1 takes the midpoint: ``phases="even"``). For
dependent sample sets of ``k`` states (``dependent=k``, ``phases="spread"``) the
``K = S·k`` states are ``S`` sets of ``k``, set ``j`` at the phases
``(i + (j + 1/2) / S) / k`` for ``i < k`` (:func:`spread_phases`): one state in each
k-th of the plan, the sets' offsets spread evenly (``S = 1``: ``(2i + 1) / (2k)``, e.g.
1/6, 1/2, 5/6 for k = 3). The sets follow one another, so any ``k`` consecutive
states hold one state of each k-th of the plan (the windows ``lsd train --dependent k`` makes).
*Bottleneck targets* (``phases="bottleneck"``, single states only) keep the ``K`` of
``BOTTLENECK_CANDIDATES · K`` evenly placed candidates (ends included) with the least
clearance (:func:`lsd.clearance.state_clearance`; ties: the earlier phase), in phase
order: the states a plan squeezes through, as LEGO and Critical PRM train on.
Phases are fractions of arc length or of time, as follows:

* straight-line problems (``connection.straight``): evenly in arc length along
  the waypoint polyline;
* dynamical systems whose model has ``optimal_times`` and ``trajectory_states``
  (the double integrator, with or without kinematic joints: asymmetric
  connections): evenly in *time* along the optimal trajectories of the path's
  edges, the states from the closed-form trajectory;
* any other model: evenly in arc length along the model's discretized path.

Each row is paired with ``env.unwrapped.conditioning_vector()``.

Example:
    >>> from lsd.demonstrations import solve_demonstration
    >>> rec = solve_demonstration("lsd/Geometric2D-v0", {}, seed=0, n_samples=300, runs=2, states_per_problem=5)
    >>> rec["solved"], rec["x"].shape, rec["run_costs"].shape
    (True, (5, 2), (2,))
"""

from __future__ import annotations

import json
import math
import threading
import time

import numpy as np

from lsd.clearance import state_clearance
from lsd.sampling import sampler_for_env
from lsd.seeding import demonstration_run_seed
from lsd_envs.nontrivial import direct_connection_free
from lsd_envs.registration import make_env
from planners.core.kinodynamic import KinodynamicModel
from planners.core.validation import positive_int
from planners.errors import InvalidInput, SamplerExhausted
from planners.registry import planner_class

__all__ = ["BOTTLENECK_CANDIDATES", "DEFAULT_RUNS", "DEFAULT_SAMPLES", "DEFAULT_STATES", "PHASES", "demonstration_states",
           "solve_demonstration", "spread_phases"]

DEFAULT_SAMPLES = 4000
DEFAULT_RUNS = 3
DEFAULT_STATES = 50
#: how states are placed along a plan: ``even`` (ends included), ``spread`` (dependent sets) or ``bottleneck`` (the
#: least-clearance candidates), see the module docstring
PHASES = ("even", "spread", "bottleneck")
#: candidates per kept state for ``phases="bottleneck"``
BOTTLENECK_CANDIDATES = 4

# ---------------------------------------------------------------------------------------------
# States along a solution
# ---------------------------------------------------------------------------------------------

def _phases(k: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, k) if k > 1 else np.array([0.5])


def spread_phases(k: int, sets: int = 1) -> np.ndarray:
    """The phases of ``sets`` dependent sets of ``k`` states: set ``j``'s state ``i`` at ``(i + (j + 1/2) / sets) / k``.

    Returns:
        shape (sets * k,), set by set.

    Example:
        >>> from lsd.demonstrations import spread_phases
        >>> (spread_phases(3) * 6).round(6).tolist()
        [1.0, 3.0, 5.0]
        >>> (spread_phases(2, sets=2) * 8).round(6).tolist()
        [1.0, 5.0, 3.0, 7.0]
    """
    k, sets = positive_int(k, "dependent"), positive_int(sets, "sets")
    offset = (np.arange(sets) + 0.5) / sets
    return ((np.arange(k)[None, :] + offset[:, None]) / k).ravel()


def placed_phases(k: int, phases: str = "even", dependent: int = 1) -> np.ndarray:
    """The phases of the ``k`` states stored per plan (see the module docstring); for ``bottleneck``, the candidates'.

    Raises:
        InvalidInput: an unknown ``phases``, ``spread`` with ``k`` not a multiple of ``dependent``, or
            ``bottleneck`` with ``dependent`` > 1.
    """
    if phases not in PHASES:
        raise InvalidInput("phases", f"one of {list(PHASES)}", phases)
    if phases == "even":
        return _phases(k)
    if phases == "bottleneck":
        if dependent != 1:
            raise InvalidInput("phases", "even or spread for dependent sets (bottleneck keeps single states)",
                               phases)
        return _phases(BOTTLENECK_CANDIDATES * k)
    if k % dependent:
        raise InvalidInput("states_per_problem", f"a multiple of dependent ({dependent}) for spread phases", k)
    return spread_phases(dependent, k // dependent)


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


def demonstration_states(problem, path, k: int, phases: str = "even",
                         dependent: int = 1) -> tuple[np.ndarray, np.ndarray, str]:
    """``k`` states spread evenly along the solution ``path`` of ``problem`` (see the module docstring).

    Args:
        problem: the :class:`~planners.core.problem.PlanningProblem` the path solves.
        path: waypoints, shape (m, d), m >= 1.
        k: number of states (>= 1).
        phases: ``"even"``, ``"spread"`` (sets of ``dependent`` states; ``k`` a multiple of it) or
            ``"bottleneck"`` (the ``k`` least-clearance of the candidates).
        dependent: states per dependent set.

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
    phase = placed_phases(k, phases, positive_int(dependent, "dependent"))
    states, phase, spacing = _states_at(problem, path, phase)
    if phases == "bottleneck":
        keep = np.sort(np.argsort(state_clearance(problem, states), kind="stable")[:k])
        states, phase = states[keep], phase[keep]
    return states, phase, spacing


def _states_at(problem, path: np.ndarray, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """The states at ``phase`` along ``path`` and the spacing used (:func:`demonstration_states`)."""
    k = phase.size
    conn = problem.connection
    if path.shape[0] == 1:
        return np.repeat(path, k, axis=0), phase, "arc_length"
    if conn.straight:
        return _along_polyline(path, phase), phase, "arc_length"
    if isinstance(conn, KinodynamicModel):  # the time-optimal trajectory of each edge, spread in time
        a, b = path[:-1], path[1:]
        T = np.asarray(conn.optimal_times(a, b), dtype=np.float64)
        cum = np.concatenate([[0.0], np.cumsum(T)])
        t = phase * cum[-1]
        i = _locate(cum, t)
        local = np.clip(t - cum[i], 0.0, T[i])
        out = conn.trajectory_states(a[i], b[i], local[:, None], T=T[i])[:, 0]
        out[phase >= 1.0] = path[-1]
        out[phase <= 0.0] = path[0]
        return out, phase, "time"
    dense = conn.path_states(path, resolution=1e-3)
    return _along_polyline(dense, phase), phase, "arc_length"


_LOCAL = threading.local()  # one env per thread (Dask runs tasks in threads)


def _env(env_id: str, env_kwargs: dict):
    key = (env_id, json.dumps(env_kwargs, sort_keys=True))
    cache = getattr(_LOCAL, "envs", None)
    if cache is None:
        cache = _LOCAL.envs = {}
    if key not in cache:
        cache[key] = make_env(env_id, **env_kwargs)
    return cache[key]


def _run_sampler(spec: str, model_dir: str | None, env, seed: int):
    """The sampler of one demonstration run: None (the planner's own uniform default) or the spec's sampler."""
    if spec == "uniform":
        return None
    return sampler_for_env(spec, env, seed, model=model_dir)


def solve_demonstration(env_id: str, env_kwargs: dict, seed: int, planner: str = "fmt",
                        n_samples: int = DEFAULT_SAMPLES, runs: int = DEFAULT_RUNS,
                        states_per_problem: int = DEFAULT_STATES, sampler: str = "uniform",
                        model: str | None = None, planner_kwargs: dict | None = None, phases: str = "even",
                        dependent: int = 1) -> dict:
    """Solve the problem of ``seed`` (best of ``runs``) and spread states along the solution.

    ``sampler`` is a sampler spec of ``lsd evaluate`` (``uniform``, ``hybrid``,
    ``learned:λ``; a learned one needs the ``model`` folder): bootstrapped
    demonstrations, planned with an earlier model's λ-mixture. ``planner_kwargs``
    are the planner's constructor options. ``phases`` and ``dependent`` place the states
    (:func:`demonstration_states`).

    Returns a dict: ``seed``, ``solved``, ``cost``, ``run_costs`` (runs,),
    ``x`` (K, d) float32 (0 rows when unsolved), ``phase`` (K,), ``y`` (y_dim,)
    float32, ``path`` (m, d) or None, ``problem_json``, ``spacing``, ``time_s``,
    ``rejected_draws`` (the trivial draws the ``-v1`` env rejected before this problem), ``trivial``
    (whether this problem's direct connection is free: :func:`~lsd_envs.nontrivial.direct_connection_free`).
    """
    t0 = time.perf_counter()
    env = _env(env_id, env_kwargs)
    _, reset_info = env.reset(seed=int(seed))
    unwrapped = env.unwrapped
    problem = unwrapped.problem
    cls = planner_class(planner)
    run_costs = np.full(runs, np.inf)
    best = None
    for r in range(runs):
        rs = demonstration_run_seed(seed, r)
        try:
            result = cls(problem, _run_sampler(sampler, model, env, rs), seed=rs,
                         **(planner_kwargs or {})).solve(n_samples=n_samples)
        except SamplerExhausted:  # the bootstrapping model draws almost nothing valid here: this run is unsolved
            continue
        if result.success:
            run_costs[r] = result.cost
            if best is None or result.cost < best.cost:
                best = result
    d = problem.dim
    out = {"seed": int(seed), "solved": best is not None, "run_costs": run_costs,
           "y": np.asarray(unwrapped.conditioning_vector(), dtype=np.float32),
           "problem_json": json.dumps(unwrapped.problem_dict(), separators=(",", ":")),
           "cost": math.inf, "path": None, "x": np.zeros((0, d), np.float32), "phase": np.zeros(0, np.float32),
           "spacing": None, "n_invalid": 0,
           "rejected_draws": int(reset_info.get("rejected_draws", 0)),
           "trivial": direct_connection_free(problem)}
    if best is not None:
        states, phase, spacing = demonstration_states(problem, best.path, states_per_problem, phases, dependent)
        x = states.astype(np.float32)
        out.update(cost=float(best.cost), path=np.asarray(best.path, dtype=np.float64), x=x,
                   phase=phase.astype(np.float32), spacing=spacing,
                   n_invalid=int((~problem.is_valid(x.astype(np.float64))).sum()))
    out["time_s"] = time.perf_counter() - t0
    return out


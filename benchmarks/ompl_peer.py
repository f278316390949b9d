"""OMPL as a peer: solve a box-world problem with OMPL's own planners, the way a user would.

The problem is set up with OMPL 2.x's pip bindings exactly as a Python user
would write it: a ``RealVectorStateSpace`` with the problem bounds, a Python
validity callback that tests one state against the boxes, OMPL's discrete
motion validator at an absolute edge resolution of ``resolution`` (OMPL takes
the resolution as a *fraction of the space's maximum extent*, so we pass
``resolution / getMaximumExtent()``), path length as the objective and the
goal ball as a :class:`ob.GoalSampleableRegion`.

The returned path is judged by *our* code: its cost is recomputed (Euclidean
length of the waypoints) and ``clipped`` says whether some segment of it
touches a box according to the exact slab test
:meth:`planners.core.boxes.BoxObstacles.segments_free` (OMPL checks edges only
at discrete states, so a path may cut a box corner between two checks).

How OMPL's planners see a goal *region* (read from OMPL's sources, checked
here): FMT and RRT* accept any tree state inside it (``isSatisfied``), but
PRM*, BIT* and the informed sampler of Informed RRT* only know the goal
through the states ``sampleGoal`` hands out (goal milestones, goal vertices,
ellipsoid foci). A goal that only ever samples its center would make those
planners plan *to the center*, about one radius longer than to the ball. So
the goal hands out the center first, then ``goal_states`` points spread over
the ball's surface (shrunk by 1e-9 so they are strictly inside).

PRM* is the exception: its ``solve`` checks for solutions on a second C++
thread, which calls the goal (and, for new goal states, the validity
callback). A Python goal there needs the GIL, which the solving thread holds
through the final ``join``: the run deadlocks. So PRM* gets OMPL's C++
``GoalState`` (the center, threshold = radius), plans to the center, and its
path is cut where it first enters the ball (:func:`truncate_at_ball`) — the
path a user would execute for a ball goal; ``raw_cost`` keeps OMPL's length
to the center.

Validity callbacks: "python" (default) tests the boxes with plain float
comparisons, ~0.8 µs a call; "numpy" makes one numpy box test per state,
~7 µs a call. OMPL's planners spend most of their time in this callback
(FMT at n = 2000 in 2-D makes ~57k calls), so "python" is the stronger peer.

Seeds: OMPL refuses the seed 0 (it silently uses 1, so seeds 0 and 1 would
give the same run); we pass ``seed + 1`` to ``ompl.util.RNG.setSeed``. OMPL
logs an error when the seed is changed after its first random draw; the
reseed still takes effect (a repeated seed repeats the run), so that message
is silenced.

Example:
    >>> import numpy as np
    >>> from lsd_envs.worlds import random_box_world
    >>> from benchmarks.ompl_peer import solve_with_ompl
    >>> out = solve_with_ompl(random_box_world(2, np.random.default_rng(0)), "FMT", n_samples=500, seed=0)
    >>> out["success"], out["path"].shape[1]
    (True, 2)
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from planners.core.boxes import BoxObstacles
from planners.errors import InvalidInput
from planners.ompl import ball_goal, box_validity_callback, goal_surface_points, import_ompl, path_array  # noqa: F401

#: OMPL planners this module knows, by the name used in the benchmark tables.
PLANNERS = ("FMT", "PRMstar", "RRTstar", "InformedRRTstar", "BITstar")
#: Validity callbacks: "python" (plain comparisons, the fastest Python callback)
#: or "numpy" (one numpy box test per state).
CHECKERS = ("python", "numpy")


def ompl_version() -> str:
    """Installed OMPL version (from the package metadata), or "missing"."""
    from importlib import metadata

    try:
        return metadata.version("ompl")
    except metadata.PackageNotFoundError:
        return "missing"


def _numpy_checker(boxes: np.ndarray, dim: int):
    """Validity callback with one vectorized numpy box test per state."""
    lo = np.ascontiguousarray(np.asarray(boxes)[:, 0])
    hi = np.ascontiguousarray(np.asarray(boxes)[:, 1])

    def valid(s) -> bool:
        p = np.array([s[i] for i in range(dim)])
        return not bool(((p >= lo) & (p <= hi)).all(axis=1).any())

    return valid


def path_clips_box(boxes, path) -> bool:
    """Whether some segment of ``path`` (k, d) touches one of ``boxes`` (m, 2, d), by the exact slab test."""
    boxes = np.asarray(boxes, dtype=np.float64)
    path = np.asarray(path, dtype=np.float64)
    if len(path) < 2 or boxes.shape[0] == 0:
        return False
    return not bool(BoxObstacles(boxes[:, 0], boxes[:, 1]).segments_free(path[:-1], path[1:]).all())


def truncate_at_ball(path: np.ndarray, center, radius: float) -> np.ndarray:
    """The prefix of ``path`` (k, d) up to its first entry into the closed ball, shape (j, d).

    The last waypoint is the point where the first segment that reaches the ball
    crosses its surface (pulled inside by a relative 1e-12); a path that never
    enters the ball is returned unchanged.
    """
    path = np.asarray(path, dtype=np.float64)
    center = np.asarray(center, dtype=np.float64)
    inside = np.linalg.norm(path - center, axis=1) <= radius
    if inside[0]:
        return path[:1].copy()
    for j in range(1, len(path)):
        a, b = path[j - 1], path[j]
        # smallest t in [0, 1] with |a + t (b - a) - c| = r (segments can cross the ball without a waypoint in it)
        u, w = b - a, a - center
        qa, qb, qc = u @ u, 2 * (u @ w), w @ w - radius**2
        disc = qb * qb - 4 * qa * qc
        if qa > 0 and disc >= 0:
            t = (-qb - math.sqrt(disc)) / (2 * qa)
            if 0 <= t <= 1:
                t = min(1.0, t + 1e-12)
                hit = a + t * u
                if np.linalg.norm(hit - center) > radius:  # rounding: step to the segment's deepest point
                    t = min(1.0, max(t, -qb / (2 * qa)))
                    hit = a + t * u
                return np.concatenate([path[:j], hit[None]])
    return path


def _allocate_planner(og, si, planner: str, n_samples: int | None):
    if planner == "FMT":
        p = og.FMT(si)
        p.setNumSamples(int(n_samples))
        return p
    return getattr(og, planner)(si)


def solve_with_ompl(spec, planner: str, *, n_samples: int | None = None, time_limit: float | None = None,
                    seed: int = 0, resolution: float = 0.001, checker: str = "python",
                    goal_states: int | None = None, quiet: bool = True) -> dict[str, Any]:
    """Solve a box-world problem with an OMPL planner.

    Args:
        spec: the problem, a :class:`lsd_envs.worlds.box_world.BoxWorldSpec`.
        planner: one of :data:`PLANNERS` ("FMT", "PRMstar", "RRTstar", "InformedRRTstar", "BITstar").
        n_samples: FMT's sample count (required for "FMT", refused for the others).
        time_limit: seconds; the anytime planners run this long and keep their best path
            (required for them); for FMT a safety cap (default 60 s).
        seed: run seed; ``ompl.util.RNG.setSeed(seed + 1)`` before the planner is built.
        resolution: absolute edge-checking resolution in state units (OMPL's discrete
            motion validator checks states this far apart).
        checker: the Python validity callback, "python" (plain comparisons) or "numpy".
        goal_states: points on the goal sphere handed out after the center by ``sampleGoal``
            (default 16 * 2**(d-1): 32 in 2-D, 64 in 3-D).
        quiet: silence OMPL's log output during the run (restored afterwards).

    Returns:
        dict with ``success`` (an exact solution whose last state is in the goal ball),
        ``cost`` (our Euclidean length of the path; inf when unsolved), ``path`` ((k, d)
        array, empty when unsolved), ``time_s`` (wall time of ``solve``), ``clipped``
        (the path touches a box by our exact segment test), ``ompl_cost`` (OMPL's own
        path length), ``status`` (OMPL's status string), ``planner``, ``seed``.

    Raises:
        InvalidInput: an unknown planner or checker, or a missing/refused budget.
        MissingDependency: OMPL is not installed (``pip install 'lsd[bench]'``).
    """
    if planner not in PLANNERS:
        raise InvalidInput("planner", f"one of {list(PLANNERS)}", planner)
    if checker not in CHECKERS:
        raise InvalidInput("checker", f"one of {list(CHECKERS)}", checker)
    if planner == "FMT":
        if n_samples is None or int(n_samples) < 1:
            raise InvalidInput("n_samples", "an integer >= 1 for OMPL's FMT", n_samples)
        time_limit = 60.0 if time_limit is None else time_limit
    elif n_samples is not None:
        raise InvalidInput("n_samples", f"None for {planner} (it runs for time_limit seconds)", n_samples)
    if time_limit is None or not float(time_limit) > 0:
        raise InvalidInput("time_limit", f"a number of seconds > 0 for {planner}", time_limit)
    if not float(resolution) > 0:
        raise InvalidInput("resolution", "a number > 0", resolution)
    if int(seed) < 0:
        raise InvalidInput("seed", "an integer >= 0", seed)
    ob, og, ou = import_ompl()

    d = spec.dim
    low = np.asarray(spec.low, dtype=np.float64)
    high = np.asarray(spec.high, dtype=np.float64)
    boxes = np.asarray(spec.boxes, dtype=np.float64).reshape(-1, 2, d)
    start = np.asarray(spec.start, dtype=np.float64)
    center = np.asarray(spec.goal, dtype=np.float64)
    radius = float(spec.goal_radius)
    if goal_states is None:
        goal_states = 16 * 2 ** (d - 1)

    old_level = ou.getLogLevel()
    if quiet:
        ou.setLogLevel(ou.LOG_NONE)
    try:
        space = ob.RealVectorStateSpace(d)
        bounds = ob.RealVectorBounds(d)
        for i in range(d):
            bounds.setLow(i, float(low[i]))
            bounds.setHigh(i, float(high[i]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        check = box_validity_callback(boxes[:, 0], boxes[:, 1]) if checker == "python" else _numpy_checker(boxes, d)
        si.setStateValidityChecker(check)
        si.setStateValidityCheckingResolution(float(resolution) / space.getMaximumExtent())
        si.setup()

        pdef = ob.ProblemDefinition(si)
        s0 = si.allocState()
        for i in range(d):
            s0[i] = float(start[i])
        pdef.addStartState(s0)
        if planner == "PRMstar":
            # PRM's solve runs a second C++ thread that calls the goal; a Python goal
            # (or any Python callback on that thread) deadlocks at the thread join.
            goal = ob.GoalState(si)
            g0 = si.allocState()
            for i in range(d):
                g0[i] = float(center[i])
            goal.setState(g0)
            goal.setThreshold(radius)
        else:
            goal = ball_goal(ob, si, center, radius, goal_surface_points(center, radius, int(goal_states)))
        pdef.setGoal(goal)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))

        ou.setLogLevel(ou.LOG_NONE)  # the "seed changed after first draw" message is spurious
        ou.RNG.setSeed(int(seed) + 1)
        ou.setLogLevel(ou.LOG_NONE if quiet else old_level)
        algo = _allocate_planner(og, si, planner, n_samples)
        algo.setProblemDefinition(pdef)
        algo.setup()
        t0 = time.perf_counter()
        status = algo.solve(float(time_limit))
        time_s = time.perf_counter() - t0
        exact = bool(pdef.hasExactSolution())
        path = np.zeros((0, d))
        ompl_cost = math.inf
        if pdef.hasSolution():
            solution = pdef.getSolutionPath()
            path = path_array(solution, d)
            ompl_cost = float(solution.length())
        status_text = str(status)
    finally:
        ou.setLogLevel(old_level)

    raw_cost = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) else math.inf
    if planner == "PRMstar" and len(path) > 0:
        path = truncate_at_ball(path, center, radius)
    ends_in_goal = len(path) > 0 and float(np.linalg.norm(path[-1] - center)) <= radius
    starts_at_start = len(path) > 0 and bool(np.allclose(path[0], start, rtol=0, atol=1e-12))
    success = exact and ends_in_goal and starts_at_start
    cost = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if success else math.inf
    clipped = path_clips_box(boxes, path)
    return {
        "success": bool(success),
        "cost": cost,
        "path": path,
        "time_s": float(time_s),
        "clipped": bool(clipped),
        "ompl_cost": ompl_cost,
        "raw_cost": raw_cost,
        "status": status_text,
        "planner": planner,
        "seed": int(seed),
    }

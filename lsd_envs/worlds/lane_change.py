"""The two-car lane change (the paper's human-demonstration system): road, cars, validity, goal and JSON.

Two cars, red (A) and blue (B), on a straight two-lane road (``y`` in [0, 7.5] m, lanes of
3.75 m centred at 1.875 and 5.625, 400 m long) must swap lanes and pass their exits. Each car
is a kinematic bicycle about its rear axle (:mod:`planners.systems.bicycle`), which is flat in
the rear-axle point, so each is *exactly* a triple integrator in ``x`` and ``y`` (for ``ẋ > 0``).
The state (12) is ``(x_r, y_r, x_b, y_b)``, then their velocities, then their accelerations
(the data source's own ``(p, v, a)`` per car; the paper's "22 states" are not listed).

**Bounds**: ``x`` in [0, 400], ``y`` in [0.5, 7], ``ẋ`` in [15, 36] m/s, ``ẏ`` in [−3, 3],
``ẍ`` in [−6, 4] m/s², ``ÿ`` in [−4, 4]; and ``|a_lat| = |ẋÿ − ẏẍ|/v <= 4`` m/s².

**Cars**: rectangles 4.5 × 1.8 m, wheelbase 2.7, rear overhang 0.9: the body centre lies
1.35 m ahead of the rear axle along the heading ``ψ = atan2(ẏ, ẋ)``; the body point farthest
from the rear axle is ``R = √(3.6² + 0.9²)`` away.

**State validity** (:class:`LaneChangeValidity`, exact): the two rectangles (half extents grown
by ``margin``) do not overlap (separating-axis test on their four edge normals), each lies
within the road (lateral half-extent ``e = (l/2) |sin ψ| + (w/2) cos ψ`` about its centre), and
the lateral accelerations are within the limit.

**Motion validity** (:class:`LaneChangeMotionValidator`, conservative): each edge is the
joint triple integrator's optimal quintic. Its velocities and accelerations are tested against
the bounds exactly (each polynomial's extrema from the roots of its derivative). Bodies are then
checked at times ``t_k`` spaced so that between two checks no body point moves more than
``resolution`` δ relative to the other car (``V_rel = max‖ṗ_r − ṗ_b‖ + (max|ψ̇_r| + max|ψ̇_b|) R``,
each ``max`` bounded from exact polynomial extrema, ``|ψ̇| <= (max|ẋ| max|ÿ| + max|ẏ| max|ẍ|) /
min ẋ²``) or laterally relative to the road (``max|ẏ| + max|ψ̇| R``), with both rectangles grown
by δ/2: in a frame moving with one rear axle, distances change by at most ``V_rel`` per second,
so a gap of δ at ``t_k`` stays positive to the next check. The lateral acceleration's numerator
``ẋÿ − ẏẍ`` changes at most ``G = max|ẋ| max|y⃛| + max|ẏ| max|x⃛|`` per second, so it is
checked at ``t_k`` with ``G Δt/2`` to spare, against the limit times ``min ẋ``.

**Goal** (:class:`LaneChangeGoal`): each car past its own exit, within ``y`` tolerance (0.4 m)
of its target lane's centre, settled (``|ẏ| <= 0.3``, ``|ÿ| <= 0.5``, ``|ẍ| <= 2``), the joint
state valid. The world holds K goal states (``goal_samples``, default 8; JSON ``goal_states``), the
goal states every planner adds (:attr:`LaneChangeGoal.anchor_states`; the first is the ``center``):
the first K of the region's uniform draws that the motion checks' state test accepts, drawn from the
world's own stream after the start and the exits, so they depend on the exits and target lanes and
never on the start's values. A problem file must hold its ``goal_states`` (they are part of the
problem: a default would give another one); a spec built in code without them gets K such draws
from a fixed seed (again nothing of the start is read).

**JSON** (other keys kept on a round trip)::

    {"system": "lane_change", "dim": 12, "bounds": [[12 lows], [12 highs]],
     "road": {"length": 400.0, "lane_width": 3.75, "lanes": 2},
     "car": {"length": 4.5, "width": 1.8, "wheelbase": 2.7, "rear_overhang": 0.9},
     "limits": {"a_lat": 4.0, "steer_rate": null}, "start": [12 numbers],
     "exits": [{"car": "red", "x": 305.0, "lane": 1}, {"car": "blue", "x": 322.0, "lane": 0}],
     "goal_tolerance": {"y": 0.4, "vy": 0.3, "ay": 0.5, "ax": 2.0},
     "weights": [0.02, 0.02], "safety_margin": 0.0, "resolution": 0.1, "goal_states": [[12], …]}

Example:
    >>> import numpy as np
    >>> from lsd_envs.worlds.lane_change import LaneChangeSpec, random_lane_change_world
    >>> spec = random_lane_change_world(np.random.default_rng(0))
    >>> problem = spec.to_problem()
    >>> problem.is_valid(np.stack([spec.start, problem.goal.center])).tolist()
    [True, True]
    >>> problem.goal.contains_state(problem.goal.center), problem.goal.contains_state(spec.start)
    (True, False)
    >>> problem.goal.anchor_states.shape, bool(problem.goal.contains(problem.goal.anchor_states).all())
    ((8, 12), True)
    >>> LaneChangeSpec.from_dict(spec.to_dict()).to_dict() == spec.to_dict()
    True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lsd_envs.worlds.double_integrator import json_array, json_number
from lsd_envs.worlds.json_numbers import is_json_number
from planners.core import budget
from planners.core.goal import GoalRegion, first_accepted
from planners.core.motion import MotionValidator
from planners.core.problem import PlanningProblem
from planners.core.space import BoxStateSpace
from planners.core.validation import RngLike, as_generator, positive
from planners.errors import InvalidInput, InvalidProblem, ProblemFileError
from planners.systems._ti_kernel import poly_range
from planners.systems.triple_integrator import TripleIntegrator

SYSTEM = "lane_change"
STATE_DIM = 12
ROAD_LENGTH = 400.0
LANE_WIDTH = 3.75
LANES = 2
CAR_LENGTH = 4.5
CAR_WIDTH = 1.8
WHEELBASE = 2.7
REAR_OVERHANG = 0.9
A_LAT = 4.0
WEIGHTS = (0.02, 0.02)
RESOLUTION = 0.1
RESOLUTION_RANGE = (1e-4, 0.5)
GOAL_TOLERANCE = {"y": 0.4, "vy": 0.3, "ay": 0.5, "ax": 2.0}
CARS = ("red", "blue")
KEYS = ("system", "dim", "bounds", "road", "car", "limits", "start", "exits", "goal_tolerance", "weights",
        "safety_margin", "resolution", "goal_states")
#: goal states a world holds by default, and at most (``goal_samples``; each is an edge every planner tries)
GOAL_SAMPLES, MAX_GOAL_SAMPLES = 8, 64
#: batches of goal-region draws and their size when looking for goal states
GOAL_TRIES, GOAL_DRAWS = 8, 64
NAMES = ["x_r", "y_r", "x_b", "y_b", "vx_r", "vy_r", "vx_b", "vy_b", "ax_r", "ay_r", "ax_b", "ay_b"]
#: state index of (x, y), (vx, vy), (ax, ay) of car c: X[c], VX[c], AX[c] (y is the next index)
X, VX, AX = (0, 2), (4, 6), (8, 10)


def lane_change_bounds() -> np.ndarray:
    """The state bounds (2, 12) (module docstring)."""
    return np.array([[0.0, 0.5, 0.0, 0.5, 15.0, -3.0, 15.0, -3.0, -6.0, -4.0, -6.0, -4.0],
                     [ROAD_LENGTH, 7.0, ROAD_LENGTH, 7.0, 36.0, 3.0, 36.0, 3.0, 4.0, 4.0, 4.0, 4.0]])


def lane_centers(lane_width: float = LANE_WIDTH) -> np.ndarray:
    """The lane centres' y (2,)."""
    return (np.arange(LANES) + 0.5) * lane_width


def car_poses(states, rear_offset: float = CAR_LENGTH / 2 - REAR_OVERHANG):
    """Body centres (n, 2, 2) and headings' (cos, sin) (n, 2, 2) of both cars of states (n, 12)."""
    x = np.asarray(states, dtype=np.float64)
    out_c, out_u = np.empty((x.shape[0], 2, 2)), np.empty((x.shape[0], 2, 2))
    for c in range(2):
        vx, vy = x[:, VX[c]], x[:, VX[c] + 1]
        v = np.hypot(vx, vy)
        safe = np.where(v > 0, v, 1.0)
        u = np.stack([np.where(v > 0, vx / safe, 1.0), np.where(v > 0, vy / safe, 0.0)], axis=1)
        out_u[:, c] = u
        out_c[:, c] = x[:, X[c]:X[c] + 2] + rear_offset * u
    return out_c, out_u


class LaneChangeValidity:
    """Exact validity of joint states (module docstring): no overlap, on the road, lateral accelerations in the limit.

    Args:
        margin: growth of each rectangle's half extents (m, >= 0).
        a_lat: the lateral-acceleration limit (m/s²).
        road_width, length, width, rear_overhang: the geometry.

    Example:
        >>> import numpy as np
        >>> from lsd_envs.worlds.lane_change import LaneChangeValidity
        >>> s = np.zeros((2, 12)); s[:, [4, 6]] = 30.0; s[:, [1, 3]] = 1.875, 5.625
        >>> s[1, 2] = s[1, 0] = 50.0; s[1, 3] = 3.0      # second: blue pulled in beside red
        >>> LaneChangeValidity()(s).tolist()
        [True, False]
    """

    def __init__(self, margin: float = 0.0, a_lat: float = A_LAT, road_width: float = LANES * LANE_WIDTH,
                 length: float = CAR_LENGTH, width: float = CAR_WIDTH, rear_overhang: float = REAR_OVERHANG):
        self.margin = positive(margin, "margin", allow_zero=True)
        self.a_lat = positive(a_lat, "a_lat")
        self.road_width = road_width
        self.half_l, self.half_w = 0.5 * length + self.margin, 0.5 * width + self.margin
        self.rear_offset = 0.5 * length - rear_overhang

    def lateral_accelerations(self, states) -> np.ndarray:
        """``(ẋÿ − ẏẍ)/v`` of both cars (n, 2)."""
        x = np.asarray(states, dtype=np.float64)
        out = np.empty((x.shape[0], 2))
        for c in range(2):
            vx, vy, ax, ay = x[:, VX[c]], x[:, VX[c] + 1], x[:, AX[c]], x[:, AX[c] + 1]
            out[:, c] = (vx * ay - vy * ax) / np.maximum(np.hypot(vx, vy), 1e-300)
        return out

    def geometry_valid(self, states) -> np.ndarray:
        """On the road and no overlap (the bodies only): (n,) bool."""
        center, u = car_poses(states, self.rear_offset)
        ok = np.ones(center.shape[0], dtype=bool)
        for c in range(2):                                   # road: the lateral extent about the centre
            e = self.half_l * np.abs(u[:, c, 1]) + self.half_w * np.abs(u[:, c, 0])
            ok &= (center[:, c, 1] - e >= 0.0) & (center[:, c, 1] + e <= self.road_width)
        d = center[:, 1] - center[:, 0]
        normals = (u[:, 0], _perp(u[:, 0]), u[:, 1], _perp(u[:, 1]))
        separated = np.zeros_like(ok)
        for axis in normals:                                  # separating-axis test on the four edge normals
            reach = 0.0
            for c in range(2):
                reach = reach + self.half_l * np.abs(_dot(u[:, c], axis)) + self.half_w * np.abs(_dot(_perp(u[:, c]), axis))
            separated |= np.abs(_dot(d, axis)) > reach
        return ok & separated

    def __call__(self, states) -> np.ndarray:
        states = np.asarray(states, dtype=np.float64)
        ok = np.all(np.abs(self.lateral_accelerations(states)) <= self.a_lat, axis=1)
        return ok & self.geometry_valid(states)


def _perp(u):
    return np.stack([-u[:, 1], u[:, 0]], axis=1)


def _dot(a, b):
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]


def _abs_max(lo, hi):
    return np.maximum(np.abs(lo), np.abs(hi))


class LaneChangeMotionValidator(MotionValidator):
    """Conservative checks of joint two-car edges (module docstring, "Motion validity").

    Args:
        connection: the joint triple integrator (k = 4).
        space: the state space (its velocity and acceleration bounds).
        validity: the exact state check (margin 0); the edges' states are checked with rectangles
            grown by ``resolution / 2``.
        resolution: δ, the most any body point moves relative to the other car or the road between checks.
    """

    #: largest number of check states held at once
    CHUNK_STATES = 1 << 18

    def __init__(self, connection: TripleIntegrator, space: BoxStateSpace, validity: LaneChangeValidity,
                 resolution: float = RESOLUTION):
        super().__init__()
        self.connection = connection
        self.space = space
        self.resolution = positive(resolution, "resolution")
        self.reach = math.hypot(validity.half_l + validity.rear_offset, validity.half_w)
        self.inflated = LaneChangeValidity(validity.margin + 0.5 * self.resolution, validity.a_lat,
                                           validity.road_width, 2.0 * (validity.half_l - validity.margin),
                                           2.0 * (validity.half_w - validity.margin),
                                           validity.half_l - validity.margin - validity.rear_offset)
        self.a_lat = validity.a_lat

    def is_valid(self, states) -> np.ndarray:
        """The state test of the checks: in bounds, the inflated geometry, lateral accelerations in the limit."""
        states = np.asarray(states, dtype=np.float64)
        return self.space.contains(states) & self.inflated(states)

    def plan(self, a, b, T=None):
        """Per edge: T (default T*), the position polynomials (m, 4, 6), the number of check intervals and the
        numerator slack of the lateral-acceleration test, or ``steps = −1`` where the exact velocity/acceleration
        test fails."""
        ti = self.connection
        T = ti.optimal_times(a, b) if T is None else np.broadcast_to(np.asarray(T, dtype=np.float64), (len(a),))
        coef = ti.coefficients(a, b, T)
        m = a.shape[0]
        rng_ = []
        for order in (1, 2, 3):
            c = coef
            for _ in range(order):
                c = c[..., 1:] * np.arange(1, c.shape[-1])
            lo, hi = poly_range(c.reshape(m * 4, -1), np.repeat(T, 4))
            rng_.append((lo.reshape(m, 4), hi.reshape(m, 4)))
        (vlo, vhi), (alo, ahi), (jlo, jhi) = rng_
        low, high = self.space.low, self.space.high
        ok = np.all((vlo >= low[4:8]) & (vhi <= high[4:8]) & (alo >= low[8:]) & (ahi <= high[8:]), axis=1)
        vabs, aabs, jabs = _abs_max(vlo, vhi), _abs_max(alo, ahi), _abs_max(jlo, jhi)
        vmin_x = np.maximum(np.minimum(vlo[:, 0], vlo[:, 2]), 1e-9)
        psi_dot = np.stack([(vabs[:, 2 * c] * aabs[:, 2 * c + 1] + vabs[:, 2 * c + 1] * aabs[:, 2 * c])
                            / np.maximum(vlo[:, 2 * c], 1e-9) ** 2 for c in range(2)], axis=1)
        # relative velocity of the rear axles: exact ranges of the difference polynomials
        dcoef = coef[:, [0, 1]] - coef[:, [2, 3]]
        dcoef = dcoef[..., 1:] * np.arange(1, 6)
        dlo, dhi = poly_range(dcoef.reshape(m * 2, -1), np.repeat(T, 2))
        drel = _abs_max(dlo, dhi).reshape(m, 2)
        v_rel = np.hypot(drel[:, 0], drel[:, 1]) + (psi_dot[:, 0] + psi_dot[:, 1]) * self.reach
        v_lat = np.maximum(vabs[:, 1] + psi_dot[:, 0] * self.reach, vabs[:, 3] + psi_dot[:, 1] * self.reach)
        speed = np.where(ok, np.maximum(v_rel, v_lat), 0.0)     # an edge failing the exact test is not stepped
        steps = np.maximum(np.ceil(T * speed / self.resolution * (1 + 1e-9)), 1).astype(np.int64)
        steps = np.where(ok, steps, -1)
        G = np.stack([vabs[:, 2 * c] * jabs[:, 2 * c + 1] + vabs[:, 2 * c + 1] * jabs[:, 2 * c] for c in range(2)], axis=1)
        slack = G * (T / np.maximum(steps, 1))[:, None] / 2.0
        return T, coef, steps, slack, vmin_x

    def check_motions(self, a, b) -> np.ndarray:
        return self._check_edges(a, b, None)

    def check_fixed_time(self, a, b, T) -> np.ndarray:
        """The same checks of the fixed-time connections ``a[i] -> b[i]`` of duration ``T`` (a number > 0 or (m,)).

        With ``T`` the duration of a constant-jerk step between ``a`` and ``b``, the connection *is*
        that step (the least-energy jerk is the unique one in span{1, t, t²} that meets the ends).
        """
        T = np.asarray(T, dtype=np.float64)
        if not np.all(np.isfinite(T)) or np.any(T <= 0):
            raise InvalidInput("T", "durations > 0", T)
        return self._check_edges(a, b, T)

    def _check_edges(self, a, b, T) -> np.ndarray:
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        m = a.shape[0]
        self.edges_checked += m
        ok = np.zeros(m, dtype=bool)
        if m == 0:
            return ok
        T, coef, steps, slack, vmin_x = self.plan(a, b, T)
        todo = np.flatnonzero(steps >= 0)
        lo = 0
        while lo < todo.size:
            hi = lo + 1
            total = steps[todo[lo]] + 1
            while hi < todo.size and total + steps[todo[hi]] + 1 <= self.CHUNK_STATES:
                total += steps[todo[hi]] + 1
                hi += 1
            if lo:
                budget.poll()
            sel = todo[lo:hi]
            ok[sel] = self._check(coef[sel], T[sel], steps[sel], slack[sel], vmin_x[sel])
            lo = hi
        return ok

    def _check(self, coef, T, steps, slack, vmin_x) -> np.ndarray:
        m = T.size
        edge = np.repeat(np.arange(m), steps + 1)
        starts = np.zeros(m + 1, dtype=np.int64)
        np.cumsum(steps + 1, out=starts[1:])
        j = np.arange(edge.size) - starts[edge]
        t = np.where(j == steps[edge], T[edge], j / steps[edge] * T[edge])
        c = coef[edge]
        pts = np.empty((edge.size, STATE_DIM))
        for order, first in ((0, 0), (1, 4), (2, 8)):
            d = c
            for _ in range(order):
                d = d[..., 1:] * np.arange(1, d.shape[-1])
            acc = np.zeros((edge.size, 4))
            for n in range(d.shape[-1] - 1, -1, -1):
                acc = acc * t[:, None] + d[:, :, n]
            pts[:, first:first + 4] = acc
        good = self.space.contains(pts) & self.inflated.geometry_valid(pts)
        # lateral acceleration: numerator |ẋÿ − ẏẍ| + its slack within a_lat · min ẋ
        for car in range(2):
            vx, vy, ax, ay = pts[:, VX[car]], pts[:, VX[car] + 1], pts[:, AX[car]], pts[:, AX[car] + 1]
            good &= np.abs(vx * ay - vy * ax) + slack[edge, car] <= self.a_lat * vmin_x[edge]
        return np.bincount(edge[~good], minlength=m) == 0


class LaneChangeGoal(GoalRegion):
    """Each car past its exit, in its target lane, settled; the joint state valid (module docstring).

    Args:
        exits: the exits' x (2,), red then blue; targets: the target lanes' centre y (2,).
        tolerance: ``{"y", "vy", "ay", "ax"}``; validity: the joint state check; space: the bounds.
        center: the representative goal state (default: the first anchor, else a draw).
        anchors: the goal states (k, 12) planners add (:attr:`anchor_states`); default: ``center`` alone.
    """

    def __init__(self, exits, targets, tolerance: dict, validity: LaneChangeValidity, space: BoxStateSpace,
                 center=None, anchors=None):
        self.exits = np.asarray(exits, dtype=np.float64).reshape(2)
        self.targets = np.asarray(targets, dtype=np.float64).reshape(2)
        self.tolerance = {k: float(tolerance[k]) for k in GOAL_TOLERANCE}
        self.validity = validity
        self.space = space
        self.anchors = None if anchors is None else np.asarray(anchors, dtype=np.float64).reshape(-1, STATE_DIM)
        if center is None and self.anchors is not None:
            center = self.anchors[0]
        self.center = self.sample(1, rng=0)[0] if center is None else np.asarray(center, dtype=np.float64).reshape(12)

    @property
    def anchor_states(self) -> np.ndarray:
        """The goal states every planner adds, (k, 12): the world's goal states, or ``center[None]``."""
        return self.center[None] if self.anchors is None else self.anchors

    def _box(self):
        lo, hi = self.space.low.copy(), self.space.high.copy()
        tol = self.tolerance
        for c in range(2):
            lo[X[c]] = self.exits[c]
            lo[X[c] + 1], hi[X[c] + 1] = self.targets[c] - tol["y"], self.targets[c] + tol["y"]
            lo[VX[c] + 1], hi[VX[c] + 1] = -tol["vy"], tol["vy"]
            lo[AX[c]], hi[AX[c]] = max(lo[AX[c]], -tol["ax"]), min(hi[AX[c]], tol["ax"])
            lo[AX[c] + 1], hi[AX[c] + 1] = -tol["ay"], tol["ay"]
        return lo, hi

    def contains(self, states) -> np.ndarray:
        x = np.asarray(states, dtype=np.float64)
        lo, hi = self._box()
        ok = np.all((x >= lo) & (x <= hi), axis=1)
        if ok.any():
            ok[ok] = self.validity(x[ok])
        return ok

    def sample(self, n: int, rng: RngLike = None) -> np.ndarray:
        gen = as_generator(rng)
        lo, hi = self._box()
        out, have = [], 0
        for _ in range(1000):
            x = lo + gen.random((max(int(n), 1) * 2, STATE_DIM)) * (hi - lo)
            x = x[self.validity(x)]
            out.append(x)
            have += len(x)
            if have >= n:
                return np.concatenate(out)[:int(n)]
        raise InvalidInput("exits", "exits whose goal region holds valid states", self.exits.tolist())

    def to_dict(self) -> dict:
        return {"type": "lane_change", "exits": self.exits.tolist(), "targets": self.targets.tolist(),
                "tolerance": dict(self.tolerance), "center": self.center.tolist(),
                **({} if self.anchors is None else {"anchor_states": self.anchors.tolist()})}

    def __repr__(self) -> str:
        return f"LaneChangeGoal(exits={self.exits.tolist()}, targets={self.targets.tolist()})"


@dataclass
class LaneChangeSpec:
    """A lane-change problem as plain values (what the JSON file holds; module docstring for the keys).

    ``exit_x`` (2,) and ``exit_lane`` (2,) are red's and blue's exits and target lanes (0 or 1).
    """

    start: np.ndarray
    exit_x: np.ndarray
    exit_lane: np.ndarray
    goal_tolerance: dict = field(default_factory=lambda: dict(GOAL_TOLERANCE))
    weights: np.ndarray = field(default_factory=lambda: np.array(WEIGHTS))
    a_lat: float = A_LAT
    safety_margin: float = 0.0
    resolution: float = RESOLUTION
    goal_states: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    dim = STATE_DIM
    draws_in_3d = False

    def connection(self) -> TripleIntegrator:
        wx, wy = (float(w) for w in self.weights)
        return TripleIntegrator(4, [wx, wy, wx, wy])

    def targets(self) -> np.ndarray:
        return lane_centers()[np.asarray(self.exit_lane, dtype=int)]

    def goal_region(self, **kwargs) -> LaneChangeGoal:
        """The world's :class:`LaneChangeGoal` (its exits, targets and tolerances), with ``kwargs`` (``center``,
        ``anchors``)."""
        bounds = lane_change_bounds()
        return LaneChangeGoal(self.exit_x, self.targets(), self.goal_tolerance, LaneChangeValidity(self.safety_margin,
                              self.a_lat), BoxStateSpace(bounds[0], bounds[1], names=NAMES), **kwargs)

    def motion_state_check(self) -> LaneChangeValidity:
        """The motion checks' state test (rectangles grown by ``resolution / 2``), within the bounds by construction
        of the goal box."""
        return LaneChangeValidity(self.safety_margin + 0.5 * self.resolution, self.a_lat)

    def draw_goal_states(self, k: int, rng: np.random.Generator) -> np.ndarray | None:
        """The first ``k`` of the goal region's uniform draws from ``rng`` (at most ``GOAL_TRIES`` batches of
        ``GOAL_DRAWS``) that the motion checks' state test accepts, (k, 12); None when fewer.

        Nothing of the start is read: the draws depend on the exits, the target lanes, the tolerances and ``rng``.
        """
        goal = self.goal_region(center=np.zeros(STATE_DIM))
        lo, hi = goal._box()
        check = self.motion_state_check()
        return first_accepted(lambda: lo + rng.random((GOAL_DRAWS, STATE_DIM)) * (hi - lo),
                              lambda cand: cand[check(cand)], k, GOAL_TRIES)

    def check_goal_states(self, path: str | None = None) -> None:
        """Refuse ``goal_states`` outside the goal region (:class:`ProblemFileError` naming it)."""
        if self.goal_states is None:
            return
        missed = ~self.goal_region(center=np.zeros(STATE_DIM)).contains(self.goal_states)
        if missed.any():
            raise ProblemFileError("goal_states", "states in the goal region (each car past its exit, in its target "
                                   "lane within the tolerances, settled; in the bounds; the cars apart)",
                                   self.goal_states[missed][0].tolist(), path)

    def conditioning_vector(self) -> np.ndarray:
        """y = [start (12), the exits' x (2), the target lanes' centre y (2)] (16 values)."""
        return np.concatenate([self.start, self.exit_x, self.targets()])

    def draw(self, ax, problem, samples=None, path=None) -> None:
        """The road, both cars at the start (red, blue), each exit on its target lane, and a path's rear axles."""
        from matplotlib.patches import Polygon, Rectangle

        ax.add_patch(Rectangle((0, 0), ROAD_LENGTH, LANES * LANE_WIDTH, color="0.85", zorder=0))
        ax.axhline(LANE_WIDTH, color="white", ls="--", lw=1)
        colors = ("tab:red", "tab:blue")
        center, u = car_poses(self.start[None])
        for c in range(2):
            w = np.array([u[0, c], _perp(u[:, c])[0]])
            corners = np.array([[s * CAR_LENGTH / 2, t * CAR_WIDTH / 2] for s, t in ((1, 1), (-1, 1), (-1, -1), (1, -1))])
            ax.add_patch(Polygon(center[0, c] + corners @ w, color=colors[c]))
            y = self.targets()[c]
            ax.plot([self.exit_x[c]] * 2, [y - LANE_WIDTH / 2, y + LANE_WIDTH / 2], color=colors[c], lw=3)
        if samples is not None and len(samples):
            s = np.asarray(samples)
            for c in range(2):
                ax.scatter(s[:, X[c]], s[:, X[c] + 1], s=3, color=colors[c], alpha=0.5)
        if path is not None and len(path):
            p = np.asarray(path)
            for c in range(2):
                ax.plot(p[:, X[c]], p[:, X[c] + 1], color=colors[c], lw=1.5)
        ax.set_xlim(0, ROAD_LENGTH)
        ax.set_ylim(-0.5, LANES * LANE_WIDTH + 0.5)

    def to_problem(self, name: str = "LaneChange") -> PlanningProblem:
        """The :class:`PlanningProblem`: exact validity, conservative motions, the joint 2PBVP, the goal.

        Raises:
            InvalidProblem: the start out of bounds or invalid.
            InvalidInput: a resolution outside [1e-4, 0.5], a goal state (``goal_states``) the motion checks
                refuse, or (without ``goal_states``) a goal region with fewer than ``GOAL_SAMPLES`` states the
                motion checks accept in ``GOAL_TRIES × GOAL_DRAWS`` seeded draws.
        """
        if not RESOLUTION_RANGE[0] <= self.resolution <= RESOLUTION_RANGE[1]:
            raise InvalidInput("resolution", f"a number in [{RESOLUTION_RANGE[0]:g}, {RESOLUTION_RANGE[1]:g}] (m)",
                               self.resolution)
        bounds = lane_change_bounds()
        space = BoxStateSpace(bounds[0], bounds[1], names=NAMES)
        validity = LaneChangeValidity(self.safety_margin, self.a_lat)
        connection = self.connection()
        motion = LaneChangeMotionValidator(connection, space, validity, self.resolution)
        if not space.contains_state(self.start):
            raise InvalidProblem("start", f"a state inside the bounds {bounds[0].tolist()}..{bounds[1].tolist()}",
                                 self.start.tolist())
        if not validity(self.start[None])[0]:
            raise InvalidProblem("start", "a valid state (cars apart, on the road, |a_lat| in the limit)",
                                 self.start.tolist())
        if self.goal_states is not None:
            self.check_goal_states()
            anchors = np.asarray(self.goal_states, dtype=np.float64)
            refused = ~motion.is_valid(anchors)
            if refused.any():
                raise InvalidInput("goal_states", "states the motion checks accept (the cars apart and on the road "
                                   f"with rectangles grown by resolution / 2 = {0.5 * self.resolution:g})",
                                   anchors[refused][0].tolist())
        else:
            anchors = self.draw_goal_states(GOAL_SAMPLES, np.random.default_rng([0x1A4E, 0]))
            if anchors is None:
                raise InvalidInput("exits", "exits whose goal region holds states the motion checks accept",
                                   self.exit_x.tolist())
        goal = LaneChangeGoal(self.exit_x, self.targets(), self.goal_tolerance, validity, space, anchors=anchors)
        cond = {"start": self.start.copy(), "exits": self.exit_x.copy(), "targets": self.targets()}
        problem = PlanningProblem(space, validity, motion, connection, self.start, goal, conditioning=cond, name=name)
        problem.scene = {"kind": SYSTEM, "world": self}
        return problem

    def to_dict(self) -> dict:
        out: dict[str, Any] = {
            "system": SYSTEM, "dim": STATE_DIM, "bounds": lane_change_bounds().tolist(),
            "road": {"length": ROAD_LENGTH, "lane_width": LANE_WIDTH, "lanes": LANES},
            "car": {"length": CAR_LENGTH, "width": CAR_WIDTH, "wheelbase": WHEELBASE, "rear_overhang": REAR_OVERHANG},
            "limits": {"a_lat": float(self.a_lat), "steer_rate": None},
            "start": np.asarray(self.start, dtype=float).tolist(),
            "exits": [{"car": CARS[c], "x": float(self.exit_x[c]), "lane": int(self.exit_lane[c])} for c in range(2)],
            "goal_tolerance": {k: float(v) for k, v in self.goal_tolerance.items()},
            "weights": np.asarray(self.weights, dtype=float).tolist(),
            "safety_margin": float(self.safety_margin), "resolution": float(self.resolution),
        }
        if self.goal_states is not None:
            out["goal_states"] = np.asarray(self.goal_states, dtype=float).tolist()
        out.update(self.extra)
        return out

    @classmethod
    def from_dict(cls, data: Any, path: str | None = None) -> LaneChangeSpec:
        """Parse and validate a lane-change problem's JSON object.

        Raises:
            ProblemFileError: a missing field, or a field of the wrong form (naming the field, what was
                expected and the value); the road, car, ``dim`` and ``bounds`` must be the system's;
                ``goal_states`` must be 1 to ``MAX_GOAL_SAMPLES`` states in the goal region.
        """
        if not isinstance(data, dict):
            raise ProblemFileError("problem", "a JSON object", type(data).__name__, path)
        if data.get("system") != SYSTEM:
            raise ProblemFileError("system", f"'{SYSTEM}'", data.get("system"), path)
        for key in ("start", "exits"):
            if key not in data:
                raise ProblemFileError(key, "this field to be present", f"keys {sorted(data)}", path)
        if "dim" in data and (isinstance(data["dim"], bool) or data["dim"] != STATE_DIM):
            raise ProblemFileError("dim", f"{STATE_DIM}", data["dim"], path)
        if "bounds" in data:
            bounds = json_array(data["bounds"], (2, STATE_DIM), "bounds", path)
            if not np.allclose(bounds, lane_change_bounds(), rtol=0, atol=1e-12):
                raise ProblemFileError("bounds", f"the system's bounds {lane_change_bounds().tolist()}",
                                       data["bounds"], path)
        fixed = {"road": {"length": ROAD_LENGTH, "lane_width": LANE_WIDTH, "lanes": LANES},
                 "car": {"length": CAR_LENGTH, "width": CAR_WIDTH, "wheelbase": WHEELBASE,
                         "rear_overhang": REAR_OVERHANG}}
        for key, want in fixed.items():
            if key in data and data[key] != want:
                raise ProblemFileError(key, f"{want} (v0 has one road and one car size)", data[key], path)
        limits = data.get("limits", {"a_lat": A_LAT, "steer_rate": None})
        if not isinstance(limits, dict) or set(limits) - {"a_lat", "steer_rate"}:
            raise ProblemFileError("limits", 'an object {"a_lat": number > 0, "steer_rate": null}', limits, path)
        if limits.get("steer_rate") is not None:
            raise ProblemFileError("limits.steer_rate", "null (a steering-rate limit is not checked in v0)",
                                   limits.get("steer_rate"), path)
        a_lat = json_number(limits, "a_lat", path, A_LAT)
        exits = data["exits"]
        if not isinstance(exits, list) or len(exits) != 2 or not all(isinstance(e, dict) for e in exits):
            raise ProblemFileError("exits", 'two objects {"car": "red"|"blue", "x": number, "lane": 0|1}', exits, path)
        by_car = {}
        for i, e in enumerate(exits):
            if set(e) != {"car", "x", "lane"} or e["car"] not in CARS or e["car"] in by_car:
                raise ProblemFileError(f"exits[{i}]", '{"car": "red" or "blue" (each once), "x": number, "lane": 0|1}',
                                       e, path)
            if not is_json_number(e["x"]) or not 0.0 < e["x"] <= ROAD_LENGTH:
                raise ProblemFileError(f"exits[{i}].x", f"a number in (0, {ROAD_LENGTH:g}] (on the road)", e["x"], path)
            if isinstance(e["lane"], bool) or e["lane"] not in (0, 1):
                raise ProblemFileError(f"exits[{i}].lane", "0 or 1", e["lane"], path)
            by_car[e["car"]] = (float(e["x"]), int(e["lane"]))
        tol = data.get("goal_tolerance", dict(GOAL_TOLERANCE))
        if not isinstance(tol, dict) or set(tol) - set(GOAL_TOLERANCE):
            raise ProblemFileError("goal_tolerance", f"an object with the keys {list(GOAL_TOLERANCE)}", tol, path)
        tol = {k: json_number(tol, k, path, GOAL_TOLERANCE[k]) for k in GOAL_TOLERANCE}
        weights = json_array(data.get("weights", list(WEIGHTS)), (2,), "weights", path)
        if np.any(weights <= 0):
            raise ProblemFileError("weights", "two numbers > 0 (w_x, w_y)", data.get("weights"), path)
        margin = data.get("safety_margin", 0.0)
        if not is_json_number(margin) or not 0.0 <= margin <= 1.0:
            raise ProblemFileError("safety_margin", "a number in [0, 1] (m)", margin, path)
        resolution = json_number(data, "resolution", path, RESOLUTION)
        if not RESOLUTION_RANGE[0] <= resolution <= RESOLUTION_RANGE[1]:
            raise ProblemFileError("resolution", f"a number in [{RESOLUTION_RANGE[0]:g}, {RESOLUTION_RANGE[1]:g}] (m)",
                                   resolution, path)
        start = json_array(data["start"], (STATE_DIM,), "start", path)
        for c, car in enumerate(CARS):
            if by_car[car][0] <= start[X[c]]:
                raise ProblemFileError("exits", f"{car}'s exit beyond its start x {start[X[c]]:g}", by_car[car][0], path)
        if "goal_states" not in data:
            raise ProblemFileError("goal_states", f"the problem's goal states, a list of 1 to {MAX_GOAL_SAMPLES} states "
                                   f"of {STATE_DIM} numbers (lsd writes them with every lane-change problem)",
                                   "no such key", path)
        raw = data["goal_states"]
        if not isinstance(raw, list) or not 1 <= len(raw) <= MAX_GOAL_SAMPLES:
            raise ProblemFileError("goal_states", f"a list of 1 to {MAX_GOAL_SAMPLES} states of {STATE_DIM} "
                                   "numbers", raw if not isinstance(raw, list) else f"{len(raw)} entries", path)
        goal_states = json_array(raw, (len(raw), STATE_DIM), "goal_states", path)
        spec = cls(start=start, exit_x=np.array([by_car[c][0] for c in CARS]),
                   exit_lane=np.array([by_car[c][1] for c in CARS]), goal_tolerance=tol, weights=weights,
                   a_lat=a_lat, safety_margin=float(margin), resolution=resolution, goal_states=goal_states,
                   extra={k: v for k, v in data.items() if k not in KEYS})
        spec.check_goal_states(path)
        return spec


def check_goal_samples(goal_samples) -> int:
    """``goal_samples`` as an int in ``[1, MAX_GOAL_SAMPLES]``, else :class:`InvalidInput`."""
    if isinstance(goal_samples, bool) or not isinstance(goal_samples, (int, np.integer)) or not (
            1 <= goal_samples <= MAX_GOAL_SAMPLES):
        raise InvalidInput("goal_samples", f"an integer in [1, {MAX_GOAL_SAMPLES}]", goal_samples)
    return int(goal_samples)


def random_lane_change_world(rng: RngLike = None, resolution: float = RESOLUTION, max_tries: int = 100,
                             goal_samples: int = GOAL_SAMPLES) -> LaneChangeSpec:
    """Draw a lane-change problem (the paper's Fig. 16 case: red starts behind and faster).

    Red starts in lane 0 or 1 (½ each), blue in the other, both at their lane centre with
    ``ψ = 0``, ``ẏ = ÿ = 0`` and ``ẍ ~ U[−0.5, 0.5]``; ``x_r ~ U[0, 10]``, ``ẋ_r ~ U[26, 32]``;
    blue ahead by ``U[−5, 30]`` m with ``ẋ_b ~ U[22, 28]``; each car's target is the other lane
    and its exit ``x ~ U[280, 340]``. Invalid starts are redrawn. Then ``goal_samples`` goal states
    are drawn from the same stream (:meth:`LaneChangeSpec.draw_goal_states`; a world whose region
    gives fewer is redrawn).

    Raises:
        InvalidInput: no valid world in ``max_tries`` draws.
    """
    gen = as_generator(rng)
    goal_samples = check_goal_samples(goal_samples)
    centers = lane_centers()
    validity = LaneChangeValidity()
    for _ in range(max_tries):
        red_lane = int(gen.integers(2))
        start = np.zeros(STATE_DIM)
        start[0] = gen.uniform(0.0, 10.0)
        start[2] = start[0] + gen.uniform(-5.0, 30.0)
        start[1], start[3] = centers[red_lane], centers[1 - red_lane]
        start[4], start[6] = gen.uniform(26.0, 32.0), gen.uniform(22.0, 28.0)
        start[8], start[10] = gen.uniform(-0.5, 0.5, 2)
        exits = gen.uniform(280.0, 340.0, 2)
        if start[2] < 0 or not validity(start[None])[0]:
            continue
        spec = LaneChangeSpec(start=start, exit_x=exits, exit_lane=np.array([1 - red_lane, red_lane]),
                              resolution=float(resolution))
        spec.goal_states = spec.draw_goal_states(goal_samples, gen)
        if spec.goal_states is None:
            continue
        return spec
    raise InvalidInput("random_lane_change_world", "a valid start", f"none in {max_tries} draws")

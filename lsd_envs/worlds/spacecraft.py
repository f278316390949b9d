"""Spacecraft debris recovery (the paper's 12-D system): its world, goal region, motions and JSON.

The robot (:mod:`lsd_envs.arms`): a cube body of side ``body_size`` (0.1)
with double-integrator dynamics ``p̈ = u`` (no rotation), positions in
``[0, 1]³``, velocities in ``[−1, 1]³``, and two massless 3-DoF arms (links
0.08, capsules of radius 0.01, angles in ``[−π/2, π/2]``), state
``(p, v, α_L, β₁_L, β₂_L, α_R, β₁_R, β₂_R)``.

**The world** (:func:`random_spacecraft_world`): the start body position is
uniform in ``[0.15, 0.85]³``, its velocity uniform in ``[−speed, speed]³``
(0.25); the debris point uniform in ``[0.25, 0.75]³`` at least
``min_start_goal_distance`` (0.4) from the start body's centre;
``n_asteroids`` (20) spheres with radii U[0.03, 0.08] and centres uniform in
the workspace, each redrawn while it comes within 0.1 of the start body (the
cube) or of the debris; then the start arm angles, uniform, redrawn until the
start state is valid with ``clearance`` (0.02) to spare. A world whose goal
region holds no valid state the motion checks accept is redrawn.

**Goal region** (:class:`GripGoal`, the debris between the end effectors): the
midpoint of the end effectors within ``grip_tolerance`` (0.02) of the debris,
the end effectors at most ``max_gap`` (0.06) apart, every body velocity at most
``max_speed`` (0.1) in magnitude. Its draws are uniform over the region: arm
angles uniform on ``{gap <= max_gap}`` (rejection), the body placed so that the
midpoint is uniform in the ``grip_tolerance`` ball around the debris (the same
volume for every angle), velocities uniform. Its ``center`` (the one goal state
planners always add) is, among 64 seeded draws that the motion checks accept,
the cheapest to reach from the start.

**Goal states not chosen from the start** (``goal_samples`` K, the ``-v1`` world): the
world holds K goal states (:attr:`GripGoal.anchor_states`, the goal states every
planner adds; the first is the ``center``), the first K of the region's uniform draws
from the world's own stream that lie in the bounds and pass the motion checks' validity,
drawn after the asteroids and before the start (so they do not depend on it). A world
whose region gives fewer than K such states in 8 × 64 draws is redrawn. The asteroids'
radii (``asteroid_radii``) and their clearance from the start body and the debris
(``asteroid_clearance``) are options too.

**Cost and connections**: ``J = T + ∫uᵀu dt + w·Σ_j|Δθ_j|`` (``joint_weight``
w = 0.5) with the body's exact 2PBVP and the arms' angles moving linearly over
the same duration (:class:`~planners.systems.double_integrator_joints.DoubleIntegratorWithJoints`).

**Motions** (:class:`SpacecraftMotionValidator`): states along each trajectory
such that no point of the robot moves farther than ``resolution`` δ (0.01)
between two of them (the body's exact speed bound times the step, plus each
joint's lever — l₁ + l₂ for α and β₁, l₂ for β₂ — times its change), checked
with every part thickened by δ/2 (:class:`~lsd_envs.arms.ArmsValidity`), so no
contact between checked states is missed; the body's velocity is checked exactly
at its peak.

**JSON** (other keys kept on a round-trip)::

    {"system": "spacecraft", "dim": 12, "bounds": [[12 lows], [12 highs]], "body_size": 0.1,
     "arm": {"link_lengths": [0.08, 0.08], "link_radius": 0.01}, "asteroids": [[cx, cy, cz, r], …],
     "debris": [3], "start": [12], "grip_tolerance": 0.02, "max_gap": 0.06, "max_speed": 0.1,
     "joint_weight": 0.5, "resolution": δ, "goal_states": [[12], …]}

``goal_states`` (optional; the world's K goal states, written only when it holds them):
each a state in the bounds and in the grip region; without it the ``center`` is the
cheapest draw from the start, as above.

Example:
    >>> import numpy as np
    >>> from lsd_envs.worlds.spacecraft import SpacecraftSpec, random_spacecraft_world
    >>> spec = random_spacecraft_world(np.random.default_rng(0))
    >>> spec.asteroids.shape, spec.dim
    ((20, 4), 12)
    >>> problem = spec.to_problem()
    >>> problem.is_valid(np.stack([spec.start, problem.goal.center])).tolist(), problem.goal.contains_state(problem.goal.center)
    ([True, True], True)
    >>> SpacecraftSpec.from_dict(spec.to_dict()).to_dict() == spec.to_dict()
    True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lsd_envs.arms import JOINT_LIMIT, STATE_DIM, ArmGeometry, ArmsValidity
from lsd_envs.worlds.double_integrator import MIN_RESOLUTION, json_array, json_number
from planners.core.geometry import point_box_distances
from planners.core.goal import GoalRegion, first_accepted
from planners.core.motion import DiscreteMotionValidator, velocity_in_bounds
from planners.core.problem import PlanningProblem
from planners.core.space import BoxStateSpace
from planners.core.validation import RngLike, as_generator, positive
from planners.errors import InvalidInput, InvalidProblem, ProblemFileError
from planners.systems.double_integrator_joints import DoubleIntegratorWithJoints

SYSTEM = "spacecraft"
BODY_SIZE = 0.1
LINK_LENGTHS = (0.08, 0.08)
LINK_RADIUS = 0.01
GRIP_TOLERANCE = 0.02
MAX_GAP = 0.06
MAX_SPEED = 0.1
JOINT_WEIGHT = 0.5
RESOLUTION = 0.01
N_ASTEROIDS = 20
ASTEROID_RADII = (0.03, 0.08)
#: the most goal states a world holds (``goal_samples``; each is an edge every planner tries from the start)
MAX_GOAL_SAMPLES = 1024
#: seeded draws from the goal region per try when a world's goal states are chosen, and the tries
GOAL_DRAWS, GOAL_TRIES = 64, 8
#: the most asteroids a random world holds: their expected total volume, 1000 · E[4/3 π r³] = 0.84 for radii
#: U[0.03, 0.08], is then about the workspace's, so more leave the robot no room (and every check is O(count))
MAX_ASTEROIDS = 1000
ARM_KEYS = ("link_lengths", "link_radius")
ASTEROID_CLEARANCE = 0.1
KEYS = ("system", "dim", "bounds", "body_size", "arm", "asteroids", "debris", "start", "grip_tolerance", "max_gap",
        "max_speed", "joint_weight", "resolution")
#: keys a problem holds only when it has them (written after :data:`KEYS`)
OPTIONAL_KEYS = ("goal_states",)
NAMES = ["x", "y", "z", "vx", "vy", "vz", "alpha_L", "beta1_L", "beta2_L", "alpha_R", "beta1_R", "beta2_R"]


def spacecraft_bounds() -> np.ndarray:
    """The state bounds (2, 12): positions [0, 1], velocities [−1, 1], angles [−π/2, π/2]."""
    return np.array([[0.0] * 3 + [-1.0] * 3 + [-JOINT_LIMIT] * 6, [1.0] * 3 + [1.0] * 3 + [JOINT_LIMIT] * 6])


def resolution_range(max_gap: float = MAX_GAP, link_radius: float = LINK_RADIUS) -> tuple[float, float, str]:
    """``(low, high, why)``: the motion-check resolutions δ a spacecraft problem accepts, ``[low, high)``.

    A check thickens every part by δ/2 (:class:`SpacecraftMotionValidator`), so the two forearms
    must stay ``2 (r + δ/2)`` apart; the grip puts the end effectors — the forearms' ends — at
    most ``max_gap`` apart, so from ``δ = max_gap − 2r`` no goal state passes a check. Below
    the double-integrator worlds' ``MIN_RESOLUTION`` a check holds over 10^4 states per unit
    of trajectory.
    """
    high = max_gap - 2.0 * link_radius
    why = (f"motion checks thicken the arms (radius {link_radius:g}) by resolution / 2 and the grip holds the end "
           f"effectors at most max_gap = {max_gap:g} apart, so from {high:.4g} no goal state passes a check")
    return MIN_RESOLUTION, (high if high > 0 else np.inf), why


def check_resolution(resolution: float, low: float, high: float, why: str) -> float:
    """``resolution`` when in ``[low, high)``, else :class:`InvalidInput` saying why the range is what it is."""
    if low <= resolution < high:
        return resolution
    raise InvalidInput("resolution", f"a number in [{low:g}, {high:.4g}): {why}; below {low:g} a check holds over "
                       "10^4 states per unit of trajectory", resolution)


def check_goal_samples(goal_samples) -> int | None:
    """``goal_samples`` as None (the cheapest draw from the start) or an int in ``[1, MAX_GOAL_SAMPLES]``,
    else :class:`InvalidInput` (before anything is drawn)."""
    if goal_samples is None:
        return None
    if isinstance(goal_samples, bool) or not isinstance(goal_samples, (int, np.integer)) or not (
            1 <= goal_samples <= MAX_GOAL_SAMPLES):
        raise InvalidInput("goal_samples", f"None or an integer in [1, {MAX_GOAL_SAMPLES}]", goal_samples)
    return int(goal_samples)


def check_asteroid_radii(asteroid_radii) -> tuple[float, float]:
    """``asteroid_radii`` as ``(low, high)`` with ``0 < low <= high <= 0.5``, else :class:`InvalidInput`."""
    try:
        low, high = (float(r) for r in asteroid_radii)
    except (TypeError, ValueError):
        raise InvalidInput("asteroid_radii", "two numbers (low, high)", asteroid_radii) from None
    if not (np.isfinite(low) and np.isfinite(high) and 0 < low <= high <= 0.5):
        raise InvalidInput("asteroid_radii", "two numbers 0 < low <= high <= 0.5 (the workspace is the unit cube)",
                           asteroid_radii)
    return low, high


def check_asteroid_clearance(asteroid_clearance) -> float:
    """``asteroid_clearance`` as a number in ``[0, 0.5]``, else :class:`InvalidInput`."""
    if isinstance(asteroid_clearance, bool) or not isinstance(asteroid_clearance, (int, float, np.floating)) or not (
            0.0 <= asteroid_clearance <= 0.5):
        raise InvalidInput("asteroid_clearance", "a number in [0, 0.5] (the workspace is the unit cube)",
                           asteroid_clearance)
    return float(asteroid_clearance)


def check_asteroid_count(n_asteroids) -> int:
    """``n_asteroids`` as an int in ``[0, MAX_ASTEROIDS]``, else :class:`InvalidInput` (before anything is drawn)."""
    if isinstance(n_asteroids, bool) or not isinstance(n_asteroids, (int, np.integer)) or not (
            0 <= n_asteroids <= MAX_ASTEROIDS):
        raise InvalidInput("n_asteroids", f"an integer in [0, {MAX_ASTEROIDS}] (the asteroids' expected volume is "
                           f"then about the workspace's)", n_asteroids)
    return int(n_asteroids)


class GripGoal(GoalRegion):
    """The debris between the end effectors (module docstring), a goal region of spacecraft states.

    Args:
        arms: the robot's geometry.
        debris: the debris point (3,).
        grip_tolerance, max_gap, max_speed: the region's tolerances (> 0).
        joint_low, joint_high: the arm angles' bounds (6,) the draws stay within.
        center: the representative goal state (12,) (planners always add it); default: a draw.
        anchors: the goal states (k, 12) planners add (:attr:`anchor_states`); default: ``center`` alone.
            With anchors and no ``center``, the center is the first anchor.
    """

    def __init__(self, arms: ArmGeometry, debris, grip_tolerance: float = GRIP_TOLERANCE, max_gap: float = MAX_GAP,
                 max_speed: float = MAX_SPEED, joint_low=None, joint_high=None, center=None, anchors=None):
        self.arms = arms
        self.debris = np.asarray(debris, dtype=np.float64).reshape(3)
        self.grip_tolerance = positive(grip_tolerance, "grip_tolerance")
        self.max_gap = positive(max_gap, "max_gap")
        self.max_speed = positive(max_speed, "max_speed")
        self.joint_low = np.full(6, -JOINT_LIMIT) if joint_low is None else np.asarray(joint_low, dtype=np.float64)
        self.joint_high = np.full(6, JOINT_LIMIT) if joint_high is None else np.asarray(joint_high, dtype=np.float64)
        self.anchors = None if anchors is None else np.asarray(anchors, dtype=np.float64).reshape(-1, STATE_DIM)
        if center is None and self.anchors is not None:
            center = self.anchors[0]
        self.center = self.sample(1, rng=0)[0] if center is None else np.asarray(center, dtype=np.float64).reshape(12)

    @property
    def anchor_states(self) -> np.ndarray:
        """The goal states every planner adds, (k, 12): the world's goal states, or ``center[None]``."""
        return self.center[None] if self.anchors is None else self.anchors

    def contains(self, states) -> np.ndarray:
        x = np.asarray(states, dtype=np.float64)
        mid, gap = self.arms.end_effectors(x)
        near = np.linalg.norm(mid - self.debris, axis=1) <= self.grip_tolerance
        return near & (gap <= self.max_gap) & np.all(np.abs(x[:, 3:6]) <= self.max_speed, axis=1)

    def grip_angles(self, n: int, rng: RngLike = None) -> np.ndarray:
        """``n`` arm-angle vectors (n, 6) uniform on ``{end effectors at most max_gap apart}``."""
        gen = as_generator(rng)
        out, have = [], 0
        for batch in range(10_000):
            if batch == 50 and have == 0:   # 409,600 uniform draws and not one grip: the gap is out of reach
                break
            theta = self.joint_low + gen.random((8192, 6)) * (self.joint_high - self.joint_low)
            probe = np.zeros((theta.shape[0], STATE_DIM))
            probe[:, 6:] = theta
            keep = theta[self.arms.end_effectors(probe)[1] <= self.max_gap]
            out.append(keep)
            have += len(keep)
            if have >= n:
                return np.concatenate(out)[:n]
        raise InvalidInput("max_gap", f"a gap the arms can close (none of {8192 * (batch + 1)} uniform arm poses "
                           "brings the end effectors this close)", self.max_gap)

    def sample(self, n: int, rng: RngLike = None) -> np.ndarray:
        gen = as_generator(rng)
        n = int(n)
        x = np.zeros((n, STATE_DIM))
        x[:, 6:] = self.grip_angles(n, gen)
        mid, _ = self.arms.end_effectors(x)                      # relative to a body at the origin
        direction = gen.normal(size=(n, 3))
        direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-300)
        offset = direction * (self.grip_tolerance * gen.random(n) ** (1 / 3))[:, None]
        x[:, :3] = self.debris - mid + offset
        x[:, 3:6] = gen.uniform(-self.max_speed, self.max_speed, (n, 3))
        return x

    def to_dict(self) -> dict:
        out = {"type": "grip", "debris": self.debris.tolist(), "grip_tolerance": self.grip_tolerance,
               "max_gap": self.max_gap, "max_speed": self.max_speed, "center": self.center.tolist()}
        if self.anchors is not None:
            out["anchor_states"] = self.anchors.tolist()
        return out

    def __repr__(self) -> str:
        return f"GripGoal(debris={self.debris.tolist()}, grip_tolerance={self.grip_tolerance}, max_gap={self.max_gap})"


class SpacecraftMotionValidator(DiscreteMotionValidator):
    """Conservative checks of spacecraft connections (module docstring).

    Args:
        arms: the geometry; asteroids: (A, 4) spheres; connection: the model;
        space: the state space (its velocity bounds); resolution: δ.
    """

    def __init__(self, arms: ArmGeometry, asteroids, connection: DoubleIntegratorWithJoints, space: BoxStateSpace,
                 resolution: float = RESOLUTION):
        resolution = positive(resolution, "resolution")
        super().__init__(ArmsValidity(arms, asteroids, margin=0.5 * resolution), connection, resolution)
        self.vmin, self.vmax = space.low[3:6], space.high[3:6]

    def check_motions(self, a, b) -> np.ndarray:
        ok = super().check_motions(a, b)   # the states, through ArmsValidity.edges_valid (early exit per edge)
        if ok.any():
            sel = np.flatnonzero(ok)
            ok[sel] = velocity_in_bounds(self.connection.body, np.asarray(a, dtype=np.float64)[sel],
                                         np.asarray(b, dtype=np.float64)[sel], self.vmin, self.vmax)
        return ok


@dataclass
class SpacecraftSpec:
    """A spacecraft problem as plain arrays (what the JSON file holds); field names are the JSON keys."""

    asteroids: np.ndarray
    debris: np.ndarray
    start: np.ndarray
    body_size: float = BODY_SIZE
    link_lengths: np.ndarray = field(default_factory=lambda: np.array(LINK_LENGTHS))
    link_radius: float = LINK_RADIUS
    grip_tolerance: float = GRIP_TOLERANCE
    max_gap: float = MAX_GAP
    max_speed: float = MAX_SPEED
    joint_weight: float = JOINT_WEIGHT
    resolution: float = RESOLUTION
    goal_states: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    dim = STATE_DIM

    def arms(self) -> ArmGeometry:
        return ArmGeometry(self.body_size, self.link_lengths, self.link_radius)

    def connection(self) -> DoubleIntegratorWithJoints:
        return DoubleIntegratorWithJoints(3, 6, self.joint_weight, levers=self.arms().levers)

    def grip_goal(self, **kwargs) -> GripGoal:
        """The world's :class:`GripGoal` (its tolerances), with ``kwargs`` (``center``, ``anchors``)."""
        return GripGoal(self.arms(), self.debris, self.grip_tolerance, self.max_gap, self.max_speed, **kwargs)

    def draw_goal_states(self, k: int, rng: np.random.Generator, motion_validity) -> np.ndarray | None:
        """The first ``k`` of the goal region's draws from ``rng`` (batches of ``GOAL_DRAWS``, at most
        ``GOAL_TRIES``) in the bounds that ``motion_validity`` accepts, (k, 12); None when fewer.

        Nothing of the start is read: the draws depend on the debris, the asteroids and ``rng`` only.
        """
        goal = self.grip_goal(center=np.zeros(STATE_DIM))
        bounds = spacecraft_bounds()

        def keep(cand):
            cand = cand[np.all((cand >= bounds[0]) & (cand <= bounds[1]), axis=1)]
            return cand[motion_validity(cand)] if len(cand) else cand

        return first_accepted(lambda: goal.sample(GOAL_DRAWS, rng=rng), keep, k, GOAL_TRIES)

    def check_goal_states(self, path: str | None = None) -> None:
        """Refuse ``goal_states`` outside the bounds or the grip region (:class:`ProblemFileError` naming it)."""
        if self.goal_states is None:
            return
        bounds = spacecraft_bounds()
        states = self.goal_states
        outside = ~np.all((states >= bounds[0]) & (states <= bounds[1]), axis=1)
        if outside.any():
            raise ProblemFileError("goal_states", "states inside the bounds", states[outside][0].tolist(), path)
        missed = ~self.grip_goal(center=np.zeros(STATE_DIM)).contains(states)
        if missed.any():
            raise ProblemFileError("goal_states", "states in the grip region (the debris between the end effectors, "
                                   "within grip_tolerance, max_gap and max_speed)", states[missed][0].tolist(), path)

    def goal_center(self, motion_validity, connection) -> np.ndarray | None:
        """The goal region's representative state (module docstring), or None when no draw is accepted."""
        goal = GripGoal(self.arms(), self.debris, self.grip_tolerance, self.max_gap, self.max_speed,
                        center=np.zeros(STATE_DIM))
        bounds = spacecraft_bounds()
        for attempt in range(8):
            cand = goal.sample(64, rng=np.random.default_rng([0x5ACE, attempt]))
            cand = cand[np.all((cand >= bounds[0]) & (cand <= bounds[1]), axis=1)]
            cand = cand[motion_validity(cand)] if len(cand) else cand
            if len(cand):
                costs = connection.cost_from(self.start, cand)
                return cand[int(np.argmin(costs))]
        return None

    #: whether :meth:`draw` wants 3-D axes
    draws_in_3d = True

    def draw(self, ax, problem, samples=None, path=None) -> None:
        """Draw ``problem`` (this world's) on ``ax``, with ``samples`` and a ``path`` (:mod:`lsd_envs.render`)."""
        from lsd_envs.render import draw_spacecraft

        draw_spacecraft(ax, problem, problem.scene, samples, path)

    def to_problem(self, name: str = "Spacecraft") -> PlanningProblem:
        """The :class:`PlanningProblem`: exact validity, conservative motions, the 2PBVP with arms, the grip goal.

        Raises:
            InvalidProblem: the start is out of bounds or in collision.
            InvalidInput: a resolution outside :func:`resolution_range`, or one at which no motion from
                the start passes a check; the goal region holds no state the motion checks accept
                (64 × 8 seeded draws); a goal state (``goal_states``) outside the bounds, the grip region or
                what the motion checks accept.
        """
        bounds = spacecraft_bounds()
        space = BoxStateSpace(bounds[0], bounds[1], names=NAMES)
        arms, connection = self.arms(), self.connection()
        check_resolution(self.resolution, *resolution_range(self.max_gap, self.link_radius))
        motion = SpacecraftMotionValidator(arms, self.asteroids, connection, space, self.resolution)
        validity = ArmsValidity(arms, self.asteroids)
        if not space.contains_state(self.start):  # the start's own faults first, as PlanningProblem names them
            raise InvalidProblem("start", f"a state inside the bounds {bounds[0].tolist()}..{bounds[1].tolist()}",
                                 self.start.tolist())
        if not validity(self.start[None])[0]:
            raise InvalidProblem("start", "a collision-free state", self.start.tolist())
        if not motion.is_valid(self.start[None])[0]:
            raise InvalidInput("resolution", f"at most twice the start's clearance: motion checks thicken the robot "
                               f"by resolution / 2, and the start is closer than {0.5 * self.resolution:g} to an "
                               "asteroid, the workspace's bounds or itself, so no motion from it passes",
                               self.resolution)
        if self.goal_states is not None:
            self.check_goal_states()
            refused = ~motion.is_valid(self.goal_states)
            if refused.any():
                raise InvalidInput("goal_states", f"states the motion checks accept (clear of the asteroids, the "
                                   f"bounds and the robot itself by resolution / 2 = {0.5 * self.resolution:g})",
                                   self.goal_states[refused][0].tolist())
            goal = GripGoal(arms, self.debris, self.grip_tolerance, self.max_gap, self.max_speed,
                            anchors=self.goal_states)
        else:
            center = self.goal_center(motion.is_valid, connection)
            if center is None:
                raise InvalidInput("debris", "a debris point the arms can reach clear of the asteroids", self.debris)
            goal = GripGoal(arms, self.debris, self.grip_tolerance, self.max_gap, self.max_speed, center=center)
        cond = {"start": self.start.copy(), "debris": self.debris.copy(),
                "goal_region": np.array([self.grip_tolerance, self.max_gap, self.max_speed]),
                "asteroids": self.asteroids.copy()}
        problem = PlanningProblem(space, validity, motion, connection, self.start, goal, conditioning=cond, name=name)
        problem.scene = {"kind": SYSTEM, "world": self, "arms": arms, "asteroids": self.asteroids, "debris": self.debris,
                         "workspace": np.array([[0.0] * 3, [1.0] * 3])}
        return problem

    def to_dict(self) -> dict:
        bounds = spacecraft_bounds()
        out: dict[str, Any] = {
            "system": SYSTEM, "dim": STATE_DIM, "bounds": bounds.tolist(), "body_size": float(self.body_size),
            "arm": {"link_lengths": np.asarray(self.link_lengths, dtype=float).tolist(),
                    "link_radius": float(self.link_radius)},
            "asteroids": np.asarray(self.asteroids, dtype=float).tolist(),
            "debris": np.asarray(self.debris, dtype=float).tolist(),
            "start": np.asarray(self.start, dtype=float).tolist(),
            "grip_tolerance": float(self.grip_tolerance), "max_gap": float(self.max_gap),
            "max_speed": float(self.max_speed), "joint_weight": float(self.joint_weight),
            "resolution": float(self.resolution),
        }
        if self.goal_states is not None:
            out["goal_states"] = np.asarray(self.goal_states, dtype=float).tolist()
        out.update(self.extra)
        return out

    @classmethod
    def from_dict(cls, data: Any, path: str | None = None) -> SpacecraftSpec:
        """Parse and validate a spacecraft problem's JSON object.

        Raises:
            ProblemFileError: a missing field, or a field of the wrong form (the message names the
                field, what was expected and the value); ``dim`` and ``bounds`` must be the system's;
                ``goal_states`` must be 1 to ``MAX_GOAL_SAMPLES`` states in the bounds and the grip region.
        """
        if not isinstance(data, dict):
            raise ProblemFileError("problem", "a JSON object", type(data).__name__, path)
        if data.get("system") != SYSTEM:
            raise ProblemFileError("system", f"'{SYSTEM}'", data.get("system"), path)
        for key in ("asteroids", "debris", "start"):
            if key not in data:
                raise ProblemFileError(key, "this field to be present", f"keys {sorted(data)}", path)
        if "dim" in data and (isinstance(data["dim"], bool) or data["dim"] != STATE_DIM):
            raise ProblemFileError("dim", f"{STATE_DIM}", data["dim"], path)
        if "bounds" in data:
            bounds = json_array(data["bounds"], (2, STATE_DIM), "bounds", path)
            if not np.allclose(bounds, spacecraft_bounds(), rtol=0, atol=1e-12):
                raise ProblemFileError("bounds", f"the system's bounds {spacecraft_bounds().round(6).tolist()}",
                                       data["bounds"], path)
        arm = data.get("arm", {"link_lengths": list(LINK_LENGTHS), "link_radius": LINK_RADIUS})
        if not isinstance(arm, dict):
            raise ProblemFileError("arm", 'an object {"link_lengths": [l1, l2], "link_radius": r}', arm, path)
        unknown = sorted(set(arm) - set(ARM_KEYS))
        if unknown:
            raise ProblemFileError("arm", f"an object with the keys {list(ARM_KEYS)} (either may be left out for "
                                   "its default)", f"unknown keys {unknown}", path)
        link_radius = json_number(arm, "link_radius", path, LINK_RADIUS)
        max_gap = json_number(data, "max_gap", path, MAX_GAP)
        resolution = json_number(data, "resolution", path, RESOLUTION)
        try:
            check_resolution(resolution, *resolution_range(max_gap, link_radius))
        except InvalidInput as err:
            raise ProblemFileError(err.field, err.expected, err.got, path) from None
        lengths = json_array(arm.get("link_lengths", list(LINK_LENGTHS)), (2,), "arm.link_lengths", path)
        if np.any(lengths <= 0):
            raise ProblemFileError("arm.link_lengths", "two lengths > 0", arm.get("link_lengths"), path)
        raw = data["asteroids"]
        if not isinstance(raw, list):
            raise ProblemFileError("asteroids", "a list of [cx, cy, cz, r]", raw, path)
        asteroids = json_array(raw, (len(raw), 4), "asteroids", path) if raw else np.zeros((0, 4))
        if np.any(asteroids[:, 3] <= 0):
            raise ProblemFileError("asteroids", "radii > 0", raw, path)
        spec = cls(asteroids=asteroids, debris=json_array(data["debris"], (3,), "debris", path),
                   start=json_array(data["start"], (STATE_DIM,), "start", path),
                   body_size=json_number(data, "body_size", path, BODY_SIZE), link_lengths=lengths,
                   link_radius=link_radius,
                   grip_tolerance=json_number(data, "grip_tolerance", path, GRIP_TOLERANCE),
                   max_gap=max_gap,
                   max_speed=json_number(data, "max_speed", path, MAX_SPEED),
                   joint_weight=json_number(data, "joint_weight", path, JOINT_WEIGHT),
                   resolution=resolution, goal_states=_json_goal_states(data, path),
                   extra={k: v for k, v in data.items() if k not in KEYS + OPTIONAL_KEYS})
        spec.check_goal_states(path)
        return spec


def _json_goal_states(data: dict, path: str | None) -> np.ndarray | None:
    """``data["goal_states"]`` as (k, 12) finite numbers, 1 <= k <= MAX_GOAL_SAMPLES, or None when absent."""
    if "goal_states" not in data:
        return None
    raw = data["goal_states"]
    if not isinstance(raw, list) or not 1 <= len(raw) <= MAX_GOAL_SAMPLES:
        raise ProblemFileError("goal_states", f"a list of 1 to {MAX_GOAL_SAMPLES} states of {STATE_DIM} numbers",
                               raw if not isinstance(raw, list) else f"a list of {len(raw)}", path)
    return json_array(raw, (len(raw), STATE_DIM), "goal_states", path)


def direct_edges_free(problem: PlanningProblem, resolution: float) -> np.ndarray:
    """Which of the start's direct connections to the goal's anchor states are clear at ``resolution``
    with the exact geometry (``problem`` a spacecraft problem), (k,) bool.

    Clear: every state along the connection, no point of the robot moving farther than
    ``resolution`` between two, lies in the bounds and is valid with nothing thickened
    (:class:`~lsd_envs.arms.ArmsValidity`, margin 0). The motion check thickens the robot
    by half its resolution, so an edge it refuses may still be clear here (one grazing an asteroid).
    """
    scene = problem.scene
    goals = np.asarray(problem.goal.anchor_states, dtype=np.float64)
    pts, edge = problem.connection.discretize(np.repeat(problem.start[None], len(goals), axis=0), goals,
                                              positive(resolution, "resolution"))
    outside = ~np.all((pts >= problem.space.low) & (pts <= problem.space.high), axis=1)
    starts = np.searchsorted(edge, np.arange(len(goals) + 1))   # the states come edge by edge
    clear = ArmsValidity(scene["arms"], scene["asteroids"]).edges_valid(pts, starts)   # stops at an edge's first hit
    return clear & (np.bincount(edge[outside], minlength=len(goals)) == 0)


def _cube_distance(points, center, half) -> np.ndarray:
    """Distance from each point (n, 3) to the cube of half-side ``half`` around ``center``."""
    return point_box_distances(np.asarray(points) - center, np.full((1, 3), -half), np.full((1, 3), half))[:, 0]


def random_spacecraft_world(rng: RngLike = None, n_asteroids: int = N_ASTEROIDS, speed: float = 0.25,
                            clearance: float = 0.02, min_start_goal_distance: float = 0.4,
                            resolution: float = RESOLUTION, max_tries: int = 200,
                            asteroid_radii: tuple[float, float] = ASTEROID_RADII,
                            asteroid_clearance: float = ASTEROID_CLEARANCE,
                            goal_samples: int | None = None) -> SpacecraftSpec:
    """Draw a spacecraft problem; see the module docstring for the distribution.

    ``speed`` bounds each start velocity component; ``goal_samples`` None gives the
    cheapest-from-the-start ``center`` (``-v0``), K the world's K goal states.

    Raises:
        InvalidInput: a bad parameter, or no acceptable world in ``max_tries`` draws.
    """
    n_asteroids = check_asteroid_count(n_asteroids)
    radii = check_asteroid_radii(asteroid_radii)
    asteroid_clearance = check_asteroid_clearance(asteroid_clearance)
    goal_samples = check_goal_samples(goal_samples)
    check_resolution(positive(resolution, "resolution"), *resolution_range())
    if not 0.0 <= speed <= 1.0:
        raise InvalidInput("speed", "a number in [0, 1] (the velocity bound)", speed)
    gen = as_generator(rng)
    half = 0.5 * BODY_SIZE
    for _ in range(max_tries):
        body = gen.uniform(0.15, 0.85, 3)
        debris = gen.uniform(0.25, 0.75, 3)
        if np.linalg.norm(debris - body) < min_start_goal_distance:
            continue
        asteroids = np.zeros((int(n_asteroids), 4))
        for i in range(int(n_asteroids)):
            for _ in range(10_000):
                c, r = gen.random(3), gen.uniform(*radii)
                if (_cube_distance(c[None], body, half)[0] - r >= asteroid_clearance
                        and np.linalg.norm(c - debris) - r >= asteroid_clearance):
                    asteroids[i] = (*c, r)
                    break
            else:
                raise InvalidInput("n_asteroids", "asteroids that fit around the start and the debris", n_asteroids)
        goal_states = None
        if goal_samples is not None:   # before the start: the goal states never depend on it
            probe = SpacecraftSpec(asteroids=asteroids, debris=debris, start=np.zeros(STATE_DIM),
                                   resolution=float(resolution))
            goal_states = probe.draw_goal_states(
                goal_samples, gen, ArmsValidity(probe.arms(), asteroids, margin=0.5 * probe.resolution))
            if goal_states is None:
                continue
        safe = ArmsValidity(ArmGeometry(), asteroids, margin=clearance)
        start = None
        for _ in range(50):
            cand = np.zeros((64, STATE_DIM))
            cand[:, :3] = body
            cand[:, 3:6] = gen.uniform(-speed, speed, (64, 3))
            cand[:, 6:] = gen.uniform(-JOINT_LIMIT, JOINT_LIMIT, (64, 6))
            good = cand[safe(cand)]
            if len(good):
                start = good[0]
                break
        if start is None:
            continue
        spec = SpacecraftSpec(asteroids=asteroids, debris=debris, start=start, resolution=float(resolution),
                              goal_states=goal_states)
        if goal_states is not None:
            return spec
        motion = ArmsValidity(spec.arms(), asteroids, margin=0.5 * spec.resolution)
        if spec.goal_center(motion, spec.connection()) is not None:
            return spec
    raise InvalidInput("random_spacecraft_world", "an acceptable world", f"none in {max_tries} draws")

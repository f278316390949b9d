"""The narrow-passage world: a 3-D double integrator through three gaps in two walls ("Workspace Learning").

The robot, its problem and the JSON frame are the double integrator's
(:mod:`lsd_envs.worlds.double_integrator`, k = 3); this module draws the walls.
Walls of thickness ``dw = 0.1`` (the authors' notebook geometry) span
``z ∈ [−0.5, 1.5]`` (beyond the bounds, so they are full-height). In x–y, the
five boxes are::

    [0,        g1y − dw] → [g1x, g1y]      wall along x at height g1y ...
    [g1x + dw, g1y − dw] → [g3x, g1y]      ... with gaps x ∈ [g1x, g1x + dw]
    [g3x + dw, g1y − dw] → [1,   g1y]      ... and x ∈ [g3x, g3x + dw]
    [g2x − dw, 0]        → [g2x, g2y]      wall along y at x = g2x ...
    [g2x − dw, g2y + dw] → [g2x, 1]        ... with a gap y ∈ [g2y, g2y + dw]

The walls split the square into four rooms; :func:`narrow_passage_world`
draws the gaps so that the three passages join all four (a spanning tree):
``g1y, g2x ~ U[0.35, 0.65]``; the first gap left of the y-wall,
``g1x ~ U[0.05, g2x − 0.25]`` (it ends at least 0.05 before the wall); the
second right of it, ``g3x ~ U[g2x + 0.05, 0.85]`` (so ``g3x > g1x + dw``, and it
ends at least 0.05 inside the bound); the y-wall's gap below or above the
x-wall with equal probability, ``g2y ~ U[0.05, g1y − 0.25]`` or
``U[g1y + 0.05, 0.85]`` (at least 0.05 from the x-wall and the bounds). Every
gap is 0.1 wide, the width of the walls. Start and goal are then drawn as for
every double-integrator world; at least 0.5 apart, they lie in different rooms
most of the time.

**JSON**: the double integrator's frame with ``"world": "narrow_passage"`` and::

    "gaps": {"g1x": ., "g1y": ., "g2x": ., "g2y": ., "g3x": .}, "wall_thickness": 0.1

Example:
    >>> import numpy as np
    >>> from lsd_envs.worlds.narrow_passage import NarrowPassageSpec, narrow_passage_world
    >>> spec = narrow_passage_world(np.random.default_rng(0))
    >>> spec.boxes.shape, spec.dim
    ((5, 2, 3), 6)
    >>> problem = spec.to_problem()
    >>> bool(problem.is_valid(spec.start[None])[0]), problem.goal.contains_state(spec.goal)
    (True, True)
    >>> NarrowPassageSpec.from_dict(spec.to_dict()).to_dict() == spec.to_dict()
    True
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lsd_envs.worlds.double_integrator import (
    DEFAULT_RESOLUTION,
    DoubleIntegratorWorld,
    default_tolerance,
    double_integrator_problem,
    draw_start_goal,
    goal_tolerance_vector,
    json_number,
)
from planners.core.problem import PlanningProblem
from planners.core.validation import RngLike, as_generator, positive
from planners.errors import ProblemFileError

WALL_THICKNESS = 0.1
WALL_Z = (-0.5, 1.5)
GAP_NAMES = ("g1x", "g1y", "g2x", "g2y", "g3x")


def narrow_passage_boxes(gaps, wall_thickness: float = WALL_THICKNESS) -> np.ndarray:
    """The five wall boxes (5, 2, 3) of gaps ``[g1x, g1y, g2x, g2y, g3x]`` (the notebook's formulas)."""
    g1x, g1y, g2x, g2y, g3x = (float(g) for g in gaps)
    dw = float(wall_thickness)
    z0, z1 = WALL_Z
    xy = [
        ([0.0, g1y - dw], [g1x, g1y]),
        ([g2x - dw, 0.0], [g2x, g2y]),
        ([g2x - dw, g2y + dw], [g2x, 1.0]),
        ([g1x + dw, g1y - dw], [g3x, g1y]),
        ([g3x + dw, g1y - dw], [1.0, g1y]),
    ]
    return np.array([[[*lo, z0], [*hi, z1]] for lo, hi in xy], dtype=np.float64)


def check_gaps(gaps, wall_thickness: float = WALL_THICKNESS, path: str | None = None) -> np.ndarray:
    """Validate gaps ``[g1x, g1y, g2x, g2y, g3x]``: every wall box non-empty and inside [0, 1]².

    Raises:
        ProblemFileError: naming ``gaps`` and the violated inequality.
    """
    try:
        g = np.asarray(gaps, dtype=np.float64)
    except (TypeError, ValueError):
        raise ProblemFileError("gaps", f"5 numbers {list(GAP_NAMES)}", gaps, path) from None
    if g.shape != (5,) or not np.all(np.isfinite(g)):
        raise ProblemFileError("gaps", f"5 finite numbers {list(GAP_NAMES)}", gaps, path)
    g1x, g1y, g2x, g2y, g3x = g
    dw = wall_thickness
    rules = {
        "0 <= g1x": g1x >= 0,
        "g1x + wall_thickness <= g3x": g1x + dw <= g3x,
        "g3x + wall_thickness <= 1": g3x + dw <= 1,
        "wall_thickness <= g1y <= 1": dw <= g1y <= 1,
        "wall_thickness <= g2x <= 1": dw <= g2x <= 1,
        "0 <= g2y <= 1 - wall_thickness": 0 <= g2y <= 1 - dw,
    }
    broken = [rule for rule, ok in rules.items() if not ok]
    if broken:
        raise ProblemFileError("gaps", " and ".join(broken), dict(zip(GAP_NAMES, g.tolist())), path)
    return g


def draw_gaps(rng: RngLike = None) -> np.ndarray:
    """Random gaps ``[g1x, g1y, g2x, g2y, g3x]`` whose passages join all four rooms (module docstring)."""
    gen = as_generator(rng)
    g1y, g2x = gen.uniform(0.35, 0.65, size=2)
    g1x = gen.uniform(0.05, g2x - 0.25)
    g3x = gen.uniform(g2x + 0.05, 0.85)
    g2y = gen.uniform(0.05, g1y - 0.25) if gen.random() < 0.5 else gen.uniform(g1y + 0.05, 0.85)
    return np.array([g1x, g1y, g2x, g2y, g3x])


@dataclass
class NarrowPassageSpec(DoubleIntegratorWorld):
    """A narrow-passage problem as plain arrays (what the JSON holds).

    Attributes:
        gaps: ``[g1x, g1y, g2x, g2y, g3x]`` (5,).
        start, goal: states (6,) ``(x, y, z, ẋ, ẏ, ż)``.
        goal_tolerance: the goal box's half-widths (6,).
        wall_thickness: wall thickness and gap width (0.1).
        resolution: motion-check spacing in position.
        extra: further JSON keys, kept on round-trips.
    """

    gaps: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    goal_tolerance: np.ndarray
    wall_thickness: float = WALL_THICKNESS
    resolution: float = DEFAULT_RESOLUTION
    extra: dict = field(default_factory=dict)

    world = "narrow_passage"
    position_dims = 3
    json_keys = ("gaps", "wall_thickness")

    @property
    def passage_width(self) -> float:
        """Every gap is as wide as the walls are thick."""
        return float(self.wall_thickness)

    @property
    def boxes(self) -> np.ndarray:
        """The wall boxes, shape (5, 2, 3)."""
        return narrow_passage_boxes(self.gaps, self.wall_thickness)

    def to_problem(self, name: str = "NarrowPassage") -> PlanningProblem:
        """The :class:`PlanningProblem` (conditioning adds ``gaps``)."""
        return double_integrator_problem(self.boxes, self.start, self.goal, self.goal_tolerance,
                                         resolution=self.resolution, name=name,
                                         conditioning={"gaps": np.asarray(self.gaps, dtype=np.float64)})

    def _world_json(self) -> dict:
        return {"gaps": dict(zip(GAP_NAMES, np.asarray(self.gaps, dtype=float).tolist())),
                "wall_thickness": float(self.wall_thickness)}

    @classmethod
    def _from_world_json(cls, data, start, goal, goal_tolerance, resolution, extra, path) -> NarrowPassageSpec:
        raw = data["gaps"]
        if not isinstance(raw, dict) or set(raw) != set(GAP_NAMES):
            raise ProblemFileError("gaps", f"an object with the keys {list(GAP_NAMES)}", raw, path)
        dw = json_number(data, "wall_thickness", path, WALL_THICKNESS)
        gaps = check_gaps([raw[name] for name in GAP_NAMES], dw, path)
        return cls(gaps, start, goal, goal_tolerance, dw, resolution, extra)


def narrow_passage_world(rng: RngLike = None, *, goal_tolerance=None, clearance: float = 0.05,
                         min_start_goal_distance: float = 0.5, speed: float = 0.25,
                         resolution: float = DEFAULT_RESOLUTION) -> NarrowPassageSpec:
    """Draw a narrow-passage problem (gaps, start, goal); see the module docstring."""
    gen = as_generator(rng)
    tol = default_tolerance(3) if goal_tolerance is None else goal_tolerance_vector(goal_tolerance, 3)
    gaps = draw_gaps(gen)
    start, goal = draw_start_goal(gen, narrow_passage_boxes(gaps), 3, clearance=clearance,
                                  min_start_goal_distance=min_start_goal_distance, speed=speed)
    return NarrowPassageSpec(gaps, start, goal, tol, resolution=positive(resolution, "resolution"))

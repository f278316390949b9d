"""A curriculum on the start–goal distance for RL training: near goals first, every goal at the end.

Early in training, a problem whose start lies farther than a limit from its goal is redrawn; the limit
grows linearly from ``start`` (a fraction of the goal space's diameter, the distance between the lower and
upper corners of ``achieved_goal``'s box) to the whole diameter at ``steps`` training steps, after which no
problem is redrawn. The distance is the one HER relabels with: between ``achieved_goal`` and
``desired_goal`` at reset (position, and velocity where the goal holds one).

Where an env keeps start and goal apart (Geometric2D's are at least 0.5 apart, 0.35 of its diameter), a
limit below that minimum keeps the nearest of the draws until the limit passes it.

Draws are seeded: each reset takes candidate seeds from the wrapper's own generator (seeded by the reset's
``seed``) and keeps the first problem within the limit; if none of ``max_draws`` is, it resets again to the
nearest one drawn, so a reset never fails and never loops without end. ``info`` says what happened:
``curriculum_limit`` (the distance limit, ``inf`` once the curriculum is over), ``curriculum_draws`` (the
problems drawn) and ``curriculum_within`` (whether the problem kept is within the limit).

Validation never goes through it: :func:`lsd.rl.train.validate` measures every policy on the full problem
distribution (seeds 50000+).

Example:
    >>> from lsd.rl.curriculum import Curriculum, CurriculumSchedule, StartGoalCurriculum
    >>> from lsd.rl.envs import make_rl_env
    >>> schedule = CurriculumSchedule(Curriculum(start=0.4, steps=10_000))
    >>> env = StartGoalCurriculum(make_rl_env("lsd/Geometric2D-v0"), schedule)
    >>> obs, info = env.reset(seed=3)
    >>> bool(info["curriculum_within"]), round(info["curriculum_limit"], 3)
    (True, 0.566)
    >>> schedule.steps_done = 10_000
    >>> env.reset(seed=3)[1]["curriculum_limit"]
    inf
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import gymnasium as gym
import numpy as np

from planners.core.validation import positive_int
from planners.errors import InvalidInput

__all__ = ["Curriculum", "CurriculumSchedule", "StartGoalCurriculum", "draw_within", "goal_space_diameter",
           "parse_curriculum"]

#: candidate problems a reset draws at most before it keeps the nearest
DEFAULT_MAX_DRAWS = 50


@dataclass(frozen=True)
class Curriculum:
    """The schedule's settings (validated on construction).

    Attributes:
        start: the distance limit at step 0, a fraction of the goal space's diameter, in (0, 1].
        steps: training steps until every problem is allowed (the limit grows linearly until then).
        max_draws: candidate problems one reset draws at most.
    """

    start: float
    steps: int
    max_draws: int = DEFAULT_MAX_DRAWS

    def __post_init__(self) -> None:
        if (isinstance(self.start, bool) or not isinstance(self.start, (int, float, np.integer, np.floating))
                or not math.isfinite(float(self.start)) or not 0 < float(self.start) <= 1):
            raise InvalidInput("curriculum", "a start fraction in (0, 1]", self.start)
        positive_int(self.steps, "curriculum steps")
        positive_int(self.max_draws, "curriculum max_draws")

    def fraction(self, steps_done: int) -> float:
        """The limit after ``steps_done`` training steps, a fraction of the diameter (``inf``: no limit)."""
        if steps_done >= self.steps:
            return math.inf
        return float(self.start) + (1.0 - float(self.start)) * steps_done / self.steps

    def record(self) -> dict:
        """The settings as JSON (the run record's ``curriculum``)."""
        return {k: (float(v) if k == "start" else int(v)) for k, v in asdict(self).items()}


def parse_curriculum(text: str) -> Curriculum:
    """``START:STEPS`` (``0.25:200000``), or ``START:STEPS:MAX_DRAWS``, as a :class:`Curriculum`.

    Raises:
        InvalidInput: naming ``--curriculum`` and the text.
    """
    parts = str(text).split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        start, steps = float(parts[0]), int(parts[1])
        draws = int(parts[2]) if len(parts) == 3 else DEFAULT_MAX_DRAWS
    except ValueError:
        raise InvalidInput("--curriculum", "START:STEPS or START:STEPS:MAX_DRAWS (a fraction in (0, 1], "
                           "then integers >= 1), e.g. 0.25:200000", text) from None
    return Curriculum(start, steps, draws)


class CurriculumSchedule:
    """The training run's progress, shared by every env of one vector env (the trainer sets
    :attr:`steps_done`; each reset reads :meth:`limit`)."""

    def __init__(self, curriculum: Curriculum):
        if not isinstance(curriculum, Curriculum):
            raise InvalidInput("curriculum", "a Curriculum", curriculum)
        self.curriculum = curriculum
        self.steps_done = 0

    def limit(self, diameter: float) -> float:
        """The distance limit now, for a goal space of this diameter."""
        return self.curriculum.fraction(self.steps_done) * float(diameter)


def goal_space_diameter(space: gym.spaces.Box) -> float:
    """The distance between the lower and upper corners of a bounded goal space.

    Raises:
        InvalidInput: an unbounded space.
    """
    low, high = np.asarray(space.low, dtype=np.float64), np.asarray(space.high, dtype=np.float64)
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise InvalidInput("curriculum", "an env whose achieved_goal space is bounded", space)
    return float(np.linalg.norm(high - low))


def draw_within(reset: Callable[[int], float], limit: float, rng: np.random.Generator,
                max_draws: int) -> tuple[int, bool]:
    """Reset with seeds from ``rng`` until the start–goal distance ``reset(seed)`` returns is within ``limit``.

    Returns ``(draws, within)``. With an infinite limit the first draw is kept. When no draw is within, the
    nearest one is reset to again (one call more than ``draws``), so the problem left is the nearest drawn.
    """
    best_seed, best = None, math.inf
    for draw in range(1, int(max_draws) + 1):
        seed = int(rng.integers(2**31))
        distance = reset(seed)
        if distance <= limit:
            return draw, True
        if distance < best:
            best_seed, best = seed, distance
    if best_seed is not None:
        reset(best_seed)
    return int(max_draws), False


class StartGoalCurriculum(gym.Wrapper):
    """Redraw a goal env's problems whose start is farther from the goal than the schedule allows.

    Args:
        env: an env with ``achieved_goal`` and ``desired_goal`` observation entries (a bounded goal space).
        schedule: the shared :class:`CurriculumSchedule`.
    """

    def __init__(self, env: gym.Env, schedule: CurriculumSchedule):
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Dict) or not {"achieved_goal", "desired_goal"} <= set(space.spaces):
            raise InvalidInput("curriculum", "an env with achieved_goal and desired_goal observation entries",
                               getattr(env.spec, "id", env))
        self.diameter = goal_space_diameter(space["achieved_goal"])
        self.schedule = schedule
        self._rng: np.random.Generator | None = None

    def reset(self, *, seed=None, options=None):
        if seed is not None or self._rng is None:
            self._rng = np.random.default_rng(seed if seed is not None else int(
                self.env.unwrapped.np_random.integers(2**63)))
        limit = self.schedule.limit(self.diameter)
        last: dict = {}

        def reset_to(candidate: int) -> float:
            last["out"] = self.env.reset(seed=candidate, options=options)
            obs = last["out"][0]
            return float(np.linalg.norm(np.asarray(obs["achieved_goal"], np.float64)
                                        - np.asarray(obs["desired_goal"], np.float64)))

        draws, within = draw_within(reset_to, limit, self._rng, self.schedule.curriculum.max_draws)
        obs, info = last["out"]
        return obs, {**info, "curriculum_limit": limit, "curriculum_draws": draws, "curriculum_within": within}

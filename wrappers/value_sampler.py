"""``rl-value``: uniform candidates kept where an RL critic puts them on a good start→goal route.

A learned informed set: a free candidate s is kept when the critic's steps-to-goal satisfy
T(start → s) + T(s → goal) <= (1 + margin) · T(start → goal) + slack, i.e. the policy would
reach s from the start and the goal from s in about the steps it takes from start to goal.
Where the critic says the policy does not reach the goal from the start (T(start → goal)
infinite, or beyond ``horizon`` steps, where v = 1 − γ^T no longer tells a long route from none),
there is no route to be near and every candidate is kept: the sampler is uniform.
Candidates that keep being refused are made up with uniform samples (counted in
``shortfall``). The λ-mixture with uniform samples is built by the registry
(``rl-value:λ``, :mod:`wrappers.samplers`).

The critic reads the actor's observation of a (state, goal) pair, built here for a batch: the
state's position (``observation``/``achieved_goal``), the goal (``desired_goal``), the rays from
the state (``rays``) and the world's constant entries (``gap``, ``gaps``) as the env gives them.

Example:
    >>> import numpy as np
    >>> from planners.core import box_world_problem
    >>> from wrappers.value_sampler import ValueSampler
    >>> class Straight:  # a stand-in critic: steps = distance / 0.05
    ...     obs_keys = ["observation", "desired_goal"]
    ...     def steps_to_goal(self, obs):
    ...         return np.linalg.norm(obs["desired_goal"] - obs["observation"], axis=1) / 0.05
    >>> problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
    >>> s = ValueSampler(problem, Straight(), {}, rng=0, margin=0.1).sample(200)
    >>> d = np.linalg.norm(s - 0.1, axis=1) + np.linalg.norm(s - 0.9, axis=1)
    >>> bool(np.all(d <= 1.1 * np.sqrt(2) * 0.8 + 0.1))
    True
"""

from __future__ import annotations

import numpy as np

from planners.core.rays import ray_distances
from planners.core.validation import RngLike
from planners.errors import InvalidInput
from planners.samplers import Sampler, UniformSampler

__all__ = ["ValueSampler", "critic_observations"]

#: the observation entries :func:`critic_observations` builds for any (state, goal) pair
PAIR_KEYS = ("observation", "achieved_goal", "desired_goal", "rays")


def critic_observations(states, goals, keys, constants: dict, rays=None) -> dict:
    """The observation dict (each entry (n, size)) of ``states`` (n, d) heading to ``goals`` (n, d).

    Args:
        states, goals: positions (the 2-D box worlds: the state is the position).
        keys: the entries the critic reads.
        constants: the world's constant entries (``gap``...) as the env gives them.
        rays: ``(directions, lo, hi, low, high)`` for the ``rays`` entry.

    Raises:
        InvalidInput: an entry that is neither a pair entry nor a constant (``goal_polar``, stacked frames).
    """
    states, goals = np.atleast_2d(states), np.atleast_2d(goals)
    out = {}
    for key in keys:
        if key in ("observation", "achieved_goal"):
            out[key] = states
        elif key == "desired_goal":
            out[key] = goals
        elif key == "rays":
            out[key] = ray_distances(states, *rays)
        elif key in constants:
            out[key] = np.broadcast_to(np.asarray(constants[key], np.float64).ravel(), (len(states), np.size(constants[key])))
        else:
            raise InvalidInput("policy", f"a critic reading entries of {list(PAIR_KEYS)} or the world's constants",
                               key)
    return out


class ValueSampler(Sampler):
    """Uniform candidates filtered by a critic's route test (see the module docstring).

    Args:
        problem: the planning problem (its start and goal centre are the route's ends).
        critic: anything with ``obs_keys`` and ``steps_to_goal(obs) -> (n,)``.
        constants: the world's constant observation entries.
        rays: ``(directions, lo, hi, low, high)`` when the critic reads ``rays``.
        margin: the relative slack of the route test.
        horizon: the longest start→goal estimate (steps) the route test is used for; beyond it, uniform.
        slack: its absolute slack, in steps.
        rng: seed or generator.
        tries: candidates drawn per requested sample before uniform ones make up the rest.
    """

    def __init__(self, problem, critic, constants: dict, rays=None, *, margin: float = 0.25, slack: float = 2.0,
                 horizon: float = 60.0, rng: RngLike = None, tries: int = 20):
        super().__init__(rng)
        self.problem, self.critic, self.constants, self.rays = problem, critic, dict(constants), rays
        self.dim = problem.dim
        self.margin, self.slack, self.tries, self.horizon = float(margin), float(slack), int(tries), float(horizon)
        self.start = np.asarray(problem.start, np.float64).reshape(1, -1)
        self.goal = np.asarray(problem.goal.center, np.float64).reshape(1, -1)
        self._uniform = UniformSampler(problem, rng=self.rng)
        self.route = float(self._steps(self.start, self.goal)[0])
        self.shortfall = 0

    def _steps(self, states, goals) -> np.ndarray:
        obs = critic_observations(states, goals, self.critic.obs_keys, self.constants, self.rays)
        return np.asarray(self.critic.steps_to_goal(obs), np.float64)

    def reset(self, seed: RngLike = None) -> None:
        super().reset(seed)
        self._uniform.reset(None if seed is None else int(self.rng.integers(2**63 - 1)))
        self.shortfall = 0

    def get_params(self) -> dict:
        return {"type": "ValueSampler", "margin": self.margin, "slack": self.slack, "horizon": self.horizon,
                "tries": self.tries}

    def keep(self, candidates) -> np.ndarray:
        """Whether each candidate (n, d) passes the route test (all, where the start→goal route is unknown)."""
        candidates = np.atleast_2d(candidates)
        if not self.route <= self.horizon:
            return np.ones(len(candidates), bool)
        n = len(candidates)
        states = np.concatenate([np.repeat(self.start, n, axis=0), candidates])  # start -> s, then s -> goal
        goals = np.concatenate([candidates, np.repeat(self.goal, n, axis=0)])
        steps = self._steps(states, goals)  # one critic call for both legs of every candidate
        return steps[:n] + steps[n:] <= (1.0 + self.margin) * self.route + self.slack

    def sample(self, n: int) -> np.ndarray:
        n = int(n)
        if n <= 0:
            return np.zeros((0, self.dim))
        kept, have, drawn = [], 0, 0
        while have < n and drawn < self.tries * n:
            rate = max(have / drawn if drawn else 0.5, 1.0 / self.tries)  # the acceptance seen so far
            size = min(max(int(np.ceil(1.2 * (n - have) / rate)), 64), self.tries * n - drawn)
            batch = self._uniform.sample(max(size, 1))
            drawn += len(batch)
            good = batch[self.keep(batch)]
            kept.append(good)
            have += len(good)
        out = np.concatenate(kept)[:n] if kept else np.zeros((0, self.dim))
        if len(out) < n:
            self.shortfall += n - len(out)
            out = np.concatenate([out, self._uniform.sample(n - len(out))])
        self.drawn += drawn
        self.accepted += n
        return out

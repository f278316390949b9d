"""Uniform sampling of the free state space (rejection in the bounding box).

Example:
    >>> from planners.core import box_world_problem
    >>> from planners.samplers import UniformSampler
    >>> problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
    >>> UniformSampler(problem, rng=1).sample(3).shape
    (3, 2)
"""

from __future__ import annotations

import numpy as np

from planners.core.problem import PlanningProblem
from planners.core.validation import RngLike
from planners.samplers.base import Sampler, rejection_fill


class UniformSampler(Sampler):
    """Uniform over the free space of ``problem``.

    Args:
        problem: the planning problem (bounds and validity).
        rng: seed or Generator.
    """

    def __init__(self, problem: PlanningProblem, rng: RngLike = None):
        super().__init__(rng)
        self.problem = problem
        self.dim = problem.dim
        self.returned = 0

    def reset(self, seed: RngLike = None) -> None:
        super().reset(seed)
        self.returned = 0

    def sample(self, n: int) -> np.ndarray:
        space = self.problem.space
        states, drawn, valid = rejection_fill(lambda k: space.sample_uniform(k, self.rng), self.problem.is_valid, n,
                                              what="UniformSampler", splittable=True)
        self.drawn += drawn
        self.accepted += valid
        self.returned += int(n)
        self.last_uniform = np.ones(int(n), dtype=bool)
        return states.reshape(-1, self.dim)

    @property
    def free_fraction(self) -> float | None:
        """The acceptance rate of the rejection step: an unbiased estimate of μ(X_free)/μ(X)."""
        return self.accepted / self.drawn if self.drawn else None

    @property
    def coverage_samples(self) -> int:
        """Every state is uniform: the number returned since ``reset``."""
        return self.returned

"""The learned sampler: z ~ N(0, I) through the CVAE decoder, conditioned on the problem.

Decoded states outside the bounds or in collision are rejected and redrawn in
batches, so the planner gets exactly ``n`` valid states; ``rejection_rate``
reports how many decoder draws that cost. A model trained on dependent sample
sets (``k`` states per row, ``x_dim = k·d``) is split back into ``k`` states
per draw (``dependent=k``).

Example:
    >>> import numpy as np
    >>> from planners.core import box_world_problem
    >>> from wrappers.learning.cvae import CVAE
    >>> from wrappers.learned_sampler import LearnedSampler
    >>> problem = box_world_problem(([0, 0], [1, 1]), [([0.4, 0.4], [0.6, 0.6])], [0.1, 0.1], [0.9, 0.9], 0.05)
    >>> model = CVAE(x_dim=2, y_dim=4, latent_dim=2, hidden=(8,))
    >>> model.fit_normalization(np.random.default_rng(0).random((50, 2)), np.zeros((50, 4)))
    >>> sampler = LearnedSampler(model, np.zeros(4), problem, rng=0)
    >>> x = sampler.sample(64)
    >>> x.shape, bool(problem.is_valid(x).all())
    ((64, 2), True)
"""

from __future__ import annotations

import numpy as np

from planners.core.problem import PlanningProblem
from planners.core.validation import RngLike, positive_int
from planners.errors import InvalidInput
from planners.samplers.base import Sampler, rejection_fill


class LearnedSampler(Sampler):
    """Samples of a trained CVAE for one problem.

    Args:
        model: a :class:`wrappers.learning.cvae.CVAE` (anything with ``x_dim``, ``y_dim`` and
            ``sample_numpy(y, n, rng)``; a model with ``conditioned(y)``, as the CVAE, is asked
            for its decoder for this condition once, and draws come from that).
        conditioning: the problem's conditioning vector y, shape (y_dim,).
        problem: the planning problem (bounds and validity for rejection).
        rng: seed or Generator for z.
        dependent: states per model row (1, or k for dependent sample sets).
        max_rounds: rejection batches before giving up with an error.
        max_draws_factor: give up (with an error naming the rejection rate) after
            ``max(max_draws_factor * n, 100_000)`` decoded states for ``n`` wanted — a
            model whose draws are almost all invalid is broken, not unlucky.
    """

    def __init__(self, model, conditioning, problem: PlanningProblem, rng: RngLike = None, dependent: int = 1,
                 max_rounds: int = 50, max_draws_factor: int = 200):
        super().__init__(rng)
        self.dependent = positive_int(dependent, "dependent")
        y = np.asarray(conditioning, dtype=np.float32)
        if y.shape != (model.y_dim,):
            raise InvalidInput("conditioning", f"a vector of shape ({model.y_dim},) (the model's y_dim)", f"shape {y.shape}")
        if not np.all(np.isfinite(y)):
            raise InvalidInput("conditioning", "finite values", y)
        if model.x_dim != self.dependent * problem.dim:
            raise InvalidInput("model", f"x_dim = {self.dependent} x {problem.dim} (the problem's state dimension)",
                               f"x_dim = {model.x_dim}")
        self.model = model
        self.y = y
        # one condition for every draw: its share of the decoder's first layer is computed once
        self._decoder = model.conditioned(y) if hasattr(model, "conditioned") else None
        self.problem = problem
        self.dim = problem.dim
        self.max_rounds = positive_int(max_rounds, "max_rounds")
        self.max_draws_factor = positive_int(max_draws_factor, "max_draws_factor")

    def _draw(self, k: int) -> np.ndarray:
        rows = -(-k // self.dependent)
        if self._decoder is not None:
            x = self._decoder.sample_numpy(rows, rng=self.rng)
        else:
            x = self.model.sample_numpy(self.y, n=rows, rng=self.rng)
        return x.reshape(rows * self.dependent, self.dim)[:k]

    def sample(self, n: int) -> np.ndarray:
        n = positive_int(n, "n", minimum=0)
        if n == 0:
            return np.zeros((0, self.dim))
        states, drawn, valid = rejection_fill(self._draw, self.problem.is_valid, n, max_rounds=self.max_rounds,
                                              what="LearnedSampler", max_draws=max(self.max_draws_factor * n, 100_000))
        self.drawn += drawn
        self.accepted += valid
        return states

    @property
    def rejection_rate(self) -> float:
        """Fraction of decoded states rejected (out of bounds or in collision)."""
        return 1.0 - self.acceptance_rate

    def get_params(self) -> dict:
        return {"type": "LearnedSampler", "dependent": self.dependent, "x_dim": self.model.x_dim, "y_dim": self.model.y_dim}

"""The learned sampler: z ~ N(0, I) through the CVAE decoder, conditioned on the problem.

Decoded states outside the bounds or in collision are rejected and redrawn in
batches, so the planner gets exactly ``n`` valid states; ``rejection_rate``
reports how many decoder draws that cost. A model trained on dependent sample
sets (``k`` states per row, ``x_dim = k·d``) is split back into ``k`` states
per draw (``dependent=k``). :meth:`LearnedSampler.probe` draws one batch and
reports its rejection rate (its valid states are the next ones returned), and
:meth:`LearnedSampler.condition_excess` how far the problem's conditioning lies
outside the training conditions' range: what the out-of-distribution guard
(:mod:`wrappers.ood_guard`) reads.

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
from wrappers.obstacle_sets import model_condition


class LearnedSampler(Sampler):
    """Samples of a trained CVAE for one problem.

    Args:
        model: a :class:`wrappers.learning.cvae.CVAE` (anything with ``x_dim``, ``y_dim`` and
            ``sample_numpy(y, n, rng)``; a model with ``conditioned(y)``, as the CVAE, is asked
            for its decoder for this condition once, and draws come from that).
        conditioning: the problem's conditioning vector y, shape (y_dim,); for a model whose condition is the
            obstacles' set (``model.condition``), the env's vector, which
            :func:`wrappers.obstacle_sets.model_condition` turns into it with the problem's boxes.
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
        y = model_condition(model, conditioning, problem)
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
        self._pending = np.zeros((0, self.dim))  # valid states of a probe, returned first

    def reset(self, seed=None) -> None:
        super().reset(seed)
        self._pending = np.zeros((0, self.dim))

    def probe(self, m: int) -> float:
        """Decode ``m`` states, keep the valid ones for the next :meth:`sample` calls; their rejection rate.

        The draws count in :attr:`rejection_rate` as every other draw does.

        Example:
            >>> import numpy as np
            >>> from planners.core import box_world_problem
            >>> from wrappers.learning.cvae import CVAE
            >>> problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
            >>> model = CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(8,))
            >>> model.fit_normalization(np.full((50, 2), 5.0) + np.random.default_rng(0).random((50, 2)),
            ...                         np.zeros((50, 1)))         # trained on states far outside [0, 1]^2
            >>> LearnedSampler(model, [0.0], problem, rng=0).probe(64)
            1.0
        """
        m = positive_int(m, "m")
        cand = self._draw(m)
        ok = np.asarray(self.problem.is_valid(cand), dtype=bool)
        self.drawn += m
        self.accepted += int(ok.sum())
        self._pending = np.concatenate([self._pending, cand[ok]])
        return 1.0 - float(ok.mean())

    def condition_excess(self) -> np.ndarray | None:
        """How far each feature of the conditioning lies outside the model's training range, (y_dim,).

        0 inside ``[min, max]``; outside, the distance to the nearer end in units of the feature's
        training range ``max - min`` (of 1 where the feature was constant in training). None when the
        model records no range (``model.condition_range``, models trained before it was recorded).
        """
        ranges = getattr(self.model, "condition_range", None)
        if ranges is None:
            return None
        low, high = (np.asarray(r, dtype=np.float64) for r in ranges)
        y = self.y.astype(np.float64)
        width = np.where(high > low, high - low, 1.0)
        return np.maximum(np.maximum(low - y, y - high), 0.0) / width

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
        ready, self._pending = self._pending[:n], self._pending[n:]
        if ready.shape[0] == n:
            return ready
        rest = n - ready.shape[0]
        states, drawn, valid = rejection_fill(self._draw, self.problem.is_valid, rest, max_rounds=self.max_rounds,
                                              what="LearnedSampler",
                                              max_draws=max(self.max_draws_factor * rest, 100_000))
        self.drawn += drawn
        self.accepted += valid
        return np.concatenate([ready, states]) if ready.shape[0] else states

    @property
    def rejection_rate(self) -> float:
        """Fraction of decoded states rejected (out of bounds or in collision)."""
        return 1.0 - self.acceptance_rate

    def get_params(self) -> dict:
        return {"type": "LearnedSampler", "dependent": self.dependent, "x_dim": self.model.x_dim, "y_dim": self.model.y_dim}

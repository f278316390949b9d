"""The hybrid sampler of Hsu et al. (2005): uniform, Gaussian and bridge-test samples.

The paper's non-uniform baseline. Each batch mixes three strategies in fixed
ratios (default 1/3 each):

* **uniform**: uniform over X_free;
* **Gaussian** (Boor et al. 1999): a uniform state ``a`` and ``b = a + N(0, σ²)``;
  keep the free one when exactly one of the pair is in collision — samples near
  obstacle surfaces;
* **bridge test** (Hsu et al. 2003): two states ``a``, ``b = a + N(0, σ²)`` both in
  collision, keep their midpoint when it is free — samples in narrow passages.

σ (``sigma``) is in state units, default 5% of the bounds' diagonal. Gaussian
and bridge draws are rejection processes; when one of them finds nothing in
``max_rounds`` batches (no obstacles, say) its share is filled with uniform
samples and ``shortfall`` records how many.

Example:
    >>> from planners.core import box_world_problem
    >>> from planners.samplers.hybrid import HybridSampler
    >>> problem = box_world_problem(([0, 0], [1, 1]), [([0.3, 0.0], [0.45, 1.0]), ([0.55, 0.0], [0.7, 1.0])],
    ...                             [0.1, 0.5], [0.9, 0.5], 0.05)
    >>> s = HybridSampler(problem, rng=0)
    >>> x = s.sample(300)
    >>> x.shape, bool(problem.is_valid(x).all())
    ((300, 2), True)
"""

from __future__ import annotations

import numpy as np

from planners.core.problem import PlanningProblem
from planners.core.validation import RngLike, positive, positive_int
from planners.errors import InvalidInput
from planners.samplers.base import Sampler, rejection_fill


class HybridSampler(Sampler):
    """Uniform + Gaussian + bridge-test samples in fixed ratios.

    Args:
        problem: the planning problem.
        ratios: shares of (uniform, Gaussian, bridge), non-negative, summing to > 0.
        sigma: standard deviation of the pair offset (default 5% of the bounds' diagonal).
        rng: seed or Generator.
        max_rounds: batches tried per strategy before falling back to uniform.
    """

    def __init__(self, problem: PlanningProblem, ratios=(1 / 3, 1 / 3, 1 / 3), sigma: float | None = None,
                 rng: RngLike = None, max_rounds: int = 50):
        super().__init__(rng)
        ratios = np.asarray(ratios, dtype=np.float64)
        if ratios.shape != (3,) or np.any(ratios < 0) or not np.isfinite(ratios).all() or ratios.sum() <= 0:
            raise InvalidInput("ratios", "three non-negative shares (uniform, gaussian, bridge) with a positive sum",
                               ratios)
        self.problem = problem
        self.dim = problem.dim
        self.ratios = ratios / ratios.sum()
        diag = float(np.linalg.norm(problem.space.extent))
        self.sigma = positive(sigma, "sigma") if sigma is not None else 0.05 * diag
        self.max_rounds = positive_int(max_rounds, "max_rounds")
        self.shortfall = 0
        self.last_kinds: np.ndarray | None = None
        self._uniform_drawn = 0
        self._uniform_accepted = 0

    def reset(self, seed: RngLike = None) -> None:
        super().reset(seed)
        self._uniform_drawn = self._uniform_accepted = 0

    @property
    def free_fraction(self) -> float | None:
        """Acceptance rate of the uniform part (an estimate of μ(X_free)/μ(X))."""
        return self._uniform_accepted / self._uniform_drawn if self._uniform_drawn else None

    def get_params(self) -> dict:
        return {"type": "HybridSampler", "ratios": self.ratios.tolist(), "sigma": self.sigma}

    def _counts(self, n: int) -> np.ndarray:
        counts = np.floor(self.ratios * n).astype(int)
        counts[0] += n - counts.sum()
        return counts

    def _uniform(self, k: int) -> np.ndarray:
        space = self.problem.space
        out, drawn, valid = rejection_fill(lambda m: space.sample_uniform(m, self.rng), self.problem.is_valid, k,
                                           what="HybridSampler uniform", splittable=True)
        self.drawn += drawn
        self._uniform_drawn += drawn
        self._uniform_accepted += valid
        return out.reshape(-1, self.dim)

    def _pairs(self, k: int):
        """Pairs (a, b = a + N(0, σ²)) with both states inside the bounds, and their validity."""
        a = self.problem.space.sample_uniform(k, self.rng)
        b = a + self.rng.normal(scale=self.sigma, size=a.shape)
        self.drawn += 2 * k
        inside = self.problem.space.contains(b)  # the bounds are not obstacles
        a, b = a[inside], b[inside]
        return a, b, self.problem.is_valid(a), self.problem.is_valid(b)

    def _gaussian_keep(self, a, b, va, vb) -> np.ndarray:
        """Gaussian strategy: the free member of pairs with exactly one member in collision."""
        return np.concatenate([a[va & ~vb], b[vb & ~va]])

    def _bridge_keep(self, a, b, va, vb) -> np.ndarray:
        """Bridge test: free midpoints of pairs with both members in collision."""
        both = ~va & ~vb
        mid = 0.5 * (a[both] + b[both])
        return mid[self.problem.is_valid(mid)]

    def _strategy(self, n: int, keep_fn) -> np.ndarray:
        """Draw pairs in batches sized by the observed yield until ``n`` states are kept."""
        got, out, pairs = 0, [], 0
        batch = max(8 * n, 64)
        for _ in range(self.max_rounds):
            if got >= n:
                break
            a, b, va, vb = self._pairs(batch)
            keep = keep_fn(a, b, va, vb)
            out.append(keep)
            got += keep.shape[0]
            pairs += batch
            rate = max(got / pairs, 1e-4)
            batch = int(min(max((n - got) / rate * 1.2, 64), 1 << 18))
        return np.concatenate(out)[:n] if out else np.zeros((0, self.dim))

    def sample(self, n: int) -> np.ndarray:
        n = positive_int(n, "n", minimum=0)
        n_uni, n_gauss, n_bridge = self._counts(n)
        gauss = self._strategy(n_gauss, self._gaussian_keep) if n_gauss else np.zeros((0, self.dim))
        bridge = self._strategy(n_bridge, self._bridge_keep) if n_bridge else np.zeros((0, self.dim))
        missing = (n_gauss - gauss.shape[0]) + (n_bridge - bridge.shape[0])
        self.shortfall += missing
        uni = self._uniform(n_uni + missing)
        self.accepted += n
        kinds = np.concatenate([np.zeros(uni.shape[0], int), np.ones(gauss.shape[0], int), np.full(bridge.shape[0], 2)])
        out = np.concatenate([uni, gauss, bridge])
        order = self.rng.permutation(n)
        self.last_kinds = kinds[order]
        return out[order]

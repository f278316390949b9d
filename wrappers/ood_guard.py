"""The out-of-distribution guard: a λ-mixture that falls back toward uniform where the learned sampler does not fit.

:class:`GuardedMixture` is the paper's λ-mixture of a
:class:`~wrappers.learned_sampler.LearnedSampler` and uniform samples that, before its
first states (at the first ``sample`` or ``expected_coverage`` call, whichever comes first),
runs two tests on the problem:

* **rejection**: the learned sampler decodes a first batch of ``probe`` states
  (:meth:`~wrappers.learned_sampler.LearnedSampler.probe`; its valid states are the first
  learned states returned); the test trips when their rejection rate ``r`` exceeds
  ``max_rejection`` (the learned samples are mostly invalid: the model draws where this
  problem's obstacles are). Learned samples hug obstacles, so a matched model's first batch
  can lose half its states: the default threshold is 0.8;
* **condition**: the test trips when a feature of the problem's conditioning lies outside
  the training conditions' range by more than ``range_margin`` of that feature's range
  (:meth:`~wrappers.learned_sampler.LearnedSampler.condition_excess`); a model that records
  no range (trained before it was recorded) gets only the rejection test.

The rule: when either test trips, ``λ_used = λ · min(shrink, 1 − r)`` (at least a ``1/shrink``-fold
cut, down to 0 as the first batch's states are all invalid); otherwise ``λ_used = λ``. The mixture
then draws ⌊λ_used·N⌋ learned states (λ's decay, if any, runs from ``λ_used``), and the planners
size their radius from its uniform share as for any mixture. :attr:`GuardedMixture.report` says
what was decided (``lambda``, ``lambda_used``, ``ood``: the tests that tripped, ``""`` for none,
``first_rejection_rate``, ``condition_excess``); ``lsd evaluate`` writes ``lambda_used`` and
``ood`` into each row. ``reset`` forgets the decision (the next problem's stream decides again).

Example:
    >>> import numpy as np
    >>> from planners.core import box_world_problem
    >>> from wrappers.learning.cvae import CVAE
    >>> from wrappers.learned_sampler import LearnedSampler
    >>> from wrappers.ood_guard import GuardedMixture
    >>> problem = box_world_problem(([-1e3, -1e3], [1e3, 1e3]), [], [0.1, 0.1], [0.9, 0.9], 0.05)  # all valid
    >>> model = CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(8,))
    >>> model.fit_normalization(np.random.default_rng(0).random((50, 2)), np.zeros((50, 1)))
    >>> model.condition_range = (np.array([0.0]), np.array([1.0]))      # trained on conditions in [0, 1]
    >>> mix = GuardedMixture.with_uniform(LearnedSampler(model, [5.0], problem, rng=0), problem, lam=0.8, seed=0)
    >>> mix.sample(100).shape, mix.report["ood"], mix.report["lambda_used"], mix.last_counts
    ((100, 2), 'condition', 0.2, (20, 80))
"""

from __future__ import annotations

import math

import numpy as np

from planners.core.validation import RngLike, positive, positive_int
from planners.errors import InvalidInput
from planners.samplers import MixtureSampler, UniformSampler
from wrappers.learned_sampler import LearnedSampler

__all__ = ["GUARD_DEFAULTS", "GuardedMixture"]

#: the guard's settings: rejection threshold, range margin, the λ factor when it trips, the first batch's size
GUARD_DEFAULTS = {"max_rejection": 0.8, "range_margin": 0.1, "shrink": 0.25, "probe": 128}


class GuardedMixture(MixtureSampler):
    """The λ-mixture of a learned sampler and another (uniform) sampler, λ shrunk where the model does not fit.

    Args:
        primary: the :class:`~wrappers.learned_sampler.LearnedSampler` that gets the λ share.
        auxiliary: the sampler for the rest (uniform).
        lam: the λ asked for, in [0, 1].
        decay: per-call decay of λ (1.0: constant).
        rng: seed or Generator for the shuffle.
        max_rejection: the rejection test's threshold on the first batch's rejection rate, in [0, 1).
        range_margin: how far outside the training range (in units of each feature's range) the conditioning
            may lie before the condition test trips, >= 0.
        shrink: λ's factor when a test trips, in [0, 1).
        probe: the first learned batch's size (decoded states).
    """

    def __init__(self, primary: LearnedSampler, auxiliary, lam: float = 0.5, decay: float = 1.0,
                 rng: RngLike = None, *, max_rejection: float = GUARD_DEFAULTS["max_rejection"],
                 range_margin: float = GUARD_DEFAULTS["range_margin"], shrink: float = GUARD_DEFAULTS["shrink"],
                 probe: int = GUARD_DEFAULTS["probe"]):
        if not isinstance(primary, LearnedSampler):
            raise InvalidInput("primary", "a wrappers.learned_sampler.LearnedSampler", type(primary).__name__)
        super().__init__(primary, auxiliary, lam=lam, decay=decay, rng=rng)
        self.max_rejection = positive(max_rejection, "max_rejection", allow_zero=True)
        if self.max_rejection >= 1:
            raise InvalidInput("max_rejection", "a rejection rate in [0, 1)", max_rejection)
        self.range_margin = positive(range_margin, "range_margin", allow_zero=True)
        self.shrink = positive(shrink, "shrink", allow_zero=True)
        if self.shrink >= 1:
            raise InvalidInput("shrink", "a factor in [0, 1)", shrink)
        self.probe = positive_int(probe, "probe")
        self.base_lam = self.lam
        self.report: dict | None = None

    @classmethod
    def with_uniform(cls, primary: LearnedSampler, problem, *, lam: float = 0.5, decay: float = 1.0,
                     seed: int | None = 0, **guard) -> GuardedMixture:
        """The guarded mixture of ``primary`` and uniform samples of ``problem``, seeded as
        :meth:`planners.samplers.MixtureSampler.with_uniform` (uniform part ``seed + 1``, shuffle ``seed``);
        ``guard``: the settings of :data:`GUARD_DEFAULTS`."""
        unknown = sorted(set(guard) - set(GUARD_DEFAULTS))
        if unknown:
            raise InvalidInput("guard", f"settings of {sorted(GUARD_DEFAULTS)}", unknown)
        return cls(primary, UniformSampler(problem, rng=None if seed is None else seed + 1), lam=lam, decay=decay,
                   rng=seed, **guard)

    def decide(self) -> dict:
        """Run the two tests once (the first learned batch) and set λ; the :attr:`report`."""
        if self.report is not None:
            return self.report
        rejection, excess, reasons = math.nan, None, []
        if self.base_lam > 0:
            rejection = self.primary.probe(self.probe)
            if rejection > self.max_rejection:
                reasons.append("rejection")
            excess = self.primary.condition_excess()
            if excess is not None and float(excess.max(initial=0.0)) > self.range_margin:
                reasons.append("condition")
        lam = self.base_lam
        if reasons:
            lam = self.base_lam * min(self.shrink, 1.0 - rejection)
        self.lam = float(lam)
        self.report = {
            "guard": True, "lambda": self.base_lam, "lambda_used": self.lam, "ood": "+".join(reasons),
            "first_rejection_rate": rejection,
            "condition_excess": None if excess is None else float(excess.max(initial=0.0)),
            "features_out_of_range": None if excess is None
            else np.flatnonzero(excess > self.range_margin).tolist()[:20],
        }
        return self.report

    def sample(self, n: int) -> np.ndarray:
        self.decide()
        return super().sample(n)

    def expected_coverage(self, n: int) -> int | None:
        self.decide()
        return super().expected_coverage(n)

    def reset(self, seed: RngLike = None) -> None:
        super().reset(seed)
        self.lam, self.report = self.base_lam, None

    def get_params(self) -> dict:
        return {**super().get_params(), "type": "GuardedMixture", "lam": self.base_lam,
                "max_rejection": self.max_rejection, "range_margin": self.range_margin, "shrink": self.shrink,
                "probe": self.probe}

"""``LearnedSampling``: the env offers a learned λ-mixture sampler for its current problem.

Planner-agnostic: the sampler goes through the one sampler hook, so FMT*, PRM*,
RRT* and BIT* all see the learned distribution. Reach it through the wrapper
stack with ``env.get_wrapper_attr("sampler")()``.

Example:
    >>> import gymnasium as gym, numpy as np, torch, lsd_envs
    >>> from wrappers.learning.cvae import CVAE
    >>> _ = torch.manual_seed(0)
    >>> from wrappers.learned_sampling import LearnedSampling
    >>> env = gym.make("lsd/Geometric2D-v0")
    >>> _ = env.reset(seed=0)
    >>> y_dim = env.unwrapped.conditioning_vector().size
    >>> model = CVAE(x_dim=2, y_dim=y_dim, latent_dim=2, hidden=(8,))
    >>> y = np.repeat(env.unwrapped.conditioning_vector()[None], 20, axis=0)
    >>> model.fit_normalization(np.random.default_rng(0).random((20, 2)), y)
    >>> env = LearnedSampling(env, model, lam=0.5)
    >>> _ = env.reset(seed=1)
    >>> sampler = env.get_wrapper_attr("sampler")(seed=0)
    >>> sampler.sample(10).shape, sampler.last_counts
    ((10, 2), (5, 5))
"""

from __future__ import annotations

import gymnasium as gym

from lsd_envs.envs.base import PlanningEnv
from planners.errors import InvalidInput
from planners.samplers import MixtureSampler
from wrappers.samplers import SamplerSpec, check_model_for_env, make_sampler


class LearnedSampling(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Adds ``sampler(seed)`` — λ·N learned + (1−λ)·N uniform samples for the current problem.

    Args:
        env: an lsd planning env (anything whose ``unwrapped`` has ``problem`` and
            ``conditioning_vector()``).
        model: a trained :class:`wrappers.learning.cvae.CVAE`, or a model directory.
        lam: learned fraction λ in [0, 1] (0.5 by default, the paper's choice).
        decay: per-call decay of λ (1.0: constant).
        dependent: states per model row (dependent sample sets); default x_dim / d.
        guard: the out-of-distribution guard (:mod:`wrappers.ood_guard`): True on, False off, None (default)
            on for a model that records its training conditions' range, off for older ones.

    Raises:
        InvalidInput / ModelFileError: the env is not a planning env, or the model is for
            another env id or takes conditions of another size.
    """

    def __init__(self, env: gym.Env, model, lam: float = 0.5, decay: float = 1.0, dependent: int | None = None,
                 guard: bool | None = None):
        gym.utils.RecordConstructorArgs.__init__(self, model=model if isinstance(model, str) else None, lam=lam,
                                                 decay=decay, dependent=dependent, guard=guard)
        gym.Wrapper.__init__(self, env)
        base = env.unwrapped
        if not isinstance(base, PlanningEnv):
            raise InvalidInput("env", "an lsd planning env (with problem and conditioning_vector)", type(base).__name__)
        self.source = "the model"
        self.metadata: dict = {}
        if isinstance(model, str):
            from wrappers.learning.model_io import load_model

            self.source = model
            model, self.metadata = load_model(model)
        if not 0.0 <= float(lam) <= 1.0:
            raise InvalidInput("lam", "a fraction in [0, 1]", lam)
        check_model_for_env(model, env, self.metadata, source=self.source)
        if guard not in (None, True, False):
            raise InvalidInput("guard", "True, False or None (on for models that record their conditions' range)",
                               guard)
        text = f"learned:{float(lam)!r}:{float(decay)!r}" + ("" if guard is None else f":{int(guard)}")
        self.sampler_spec = SamplerSpec.parse(text, field="lam, decay")
        self.guard = guard
        self.model = model
        self.lam = float(lam)
        self.decay = float(decay)
        self.dependent = dependent
        self._checked = False

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        if not self._checked:
            check_model_for_env(self.model, self.env, self.metadata, source=self.source)
            self._checked = True
        return obs, info

    def sampler(self, seed: int | None = 0) -> MixtureSampler:
        """The λ-mixture sampler for the current problem (call after ``reset``)."""
        base = self.env.unwrapped
        if base.problem is None:
            raise InvalidInput("sampler", "reset() to be called first", "no problem drawn")
        return make_sampler(self.sampler_spec, base.problem, seed=seed, model=self.model,
                            conditioning=base.conditioning_vector(), dependent=self.dependent)

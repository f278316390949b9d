"""Samplers by name — the one place that turns ``uniform``, ``hybrid`` or ``learned:λ`` into a sampler.

Spec grammar (as ``lsd evaluate --samplers`` and ``lsd generate --sampler`` spell it):

* ``uniform``, ``hybrid`` — the torch-free samplers of :data:`planners.samplers.registry.SAMPLERS`;
* ``learned:λ[:decay]`` — the λ-mixture of the learned (CVAE) sampler and uniform
  samples (``learned`` alone is λ = 0.5; ``decay`` makes λ shrink per call), built by
  :meth:`planners.samplers.MixtureSampler.with_uniform`;
* ``rl-rollouts:λ`` — the λ-mixture of states from noisy rollouts of an RL policy
  from the start (:class:`~wrappers.rollout_sampler.RolloutSampler`) and uniform
  samples (the caller gives the policy and an env for the problem).

:func:`check_model_for_env` is the one compatibility check between a model and an
env (env id, conditioning size, state dimension); every loader of a model calls it.
A model trained for one id samples for another only within one declared family
(:data:`lsd_envs.registration.ENV_FAMILIES`: the maze complexities).

Example:
    >>> from planners.core import box_world_problem
    >>> from wrappers.samplers import SamplerSpec, make_sampler
    >>> problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
    >>> make_sampler("hybrid", problem, seed=0).sample(4).shape
    (4, 2)
    >>> SamplerSpec.parse("learned:0.9")
    SamplerSpec(text='learned:0.9', kind='learned', lam=0.9, decay=1.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lsd_envs.registration import ENV_FAMILIES, env_family, same_family
from planners.errors import InvalidInput, ModelFileError
from planners.samplers import MixtureSampler
from planners.samplers.registry import SAMPLERS

__all__ = ["SamplerSpec", "cached_model", "check_model_dir", "check_model_for_env", "files_stamp", "make_sampler",
           "set_decoder_threads"]

#: spec kinds beyond the torch-free registry
_LEARNED = "learned"
_ROLLOUTS = "rl-rollouts"


@dataclass(frozen=True)
class SamplerSpec:
    """A parsed sampler spec: ``kind`` (a registry name or ``learned``), λ and its decay."""

    text: str
    kind: str
    lam: float = 0.5
    decay: float = 1.0

    @classmethod
    def parse(cls, text: str, field: str = "sampler") -> SamplerSpec:
        """Parse a spec; a bad one raises :class:`InvalidInput` naming ``field``."""
        if not isinstance(text, str):
            raise InvalidInput(field, "a sampler spec string such as 'uniform' or 'learned:0.5'", text)
        parts = text.strip().split(":")
        kind = parts[0]
        if kind in SAMPLERS and len(parts) == 1:
            return cls(text.strip(), kind)
        if kind == _LEARNED and 1 <= len(parts) <= 3:
            try:
                lam = float(parts[1]) if len(parts) > 1 else 0.5
                decay = float(parts[2]) if len(parts) > 2 else 1.0
            except ValueError:
                raise InvalidInput(field, "learned[:λ[:decay]] with numbers", text) from None
            if not 0.0 <= lam <= 1.0 or not 0.0 < decay <= 1.0:
                raise InvalidInput(field, "learned:λ with λ in [0, 1] (and decay in (0, 1])", text)
            return cls(text.strip(), kind, lam, decay)
        if kind == _ROLLOUTS and len(parts) <= 2:
            try:
                lam = float(parts[1]) if len(parts) > 1 else 0.5
            except ValueError:
                raise InvalidInput(field, "rl-rollouts:λ with a number λ", text) from None
            if not 0.0 <= lam <= 1.0:
                raise InvalidInput(field, "rl-rollouts:λ with λ in [0, 1]", text)
            return cls(text.strip(), kind, lam)
        raise InvalidInput(field, f"one of {', '.join(SAMPLERS)}, learned[:λ[:decay]] or rl-rollouts:λ", text)

    @property
    def learned(self) -> bool:
        """Whether the spec needs a trained model."""
        return self.kind == _LEARNED

    @property
    def needs_policy(self) -> bool:
        """Whether the spec needs an RL policy (``rl-rollouts:λ``)."""
        return self.kind == _ROLLOUTS


_MODEL_CACHE: dict[tuple, tuple] = {}


def files_stamp(folder: Path) -> tuple:
    """(size, mtime_ns) of each file in ``folder``: changes when a model is saved again in place."""
    try:
        stats = [(p.name, p.stat()) for p in folder.iterdir() if p.is_file()]
    except OSError:
        return ()
    return tuple(sorted((name, st.st_size, st.st_mtime_ns) for name, st in stats))


def cached_model(model_dir) -> tuple:
    """``load_model(model_dir)``, loaded once per process: ``(model, config)``.

    The cache is keyed on the folder and its files' sizes and modification times, so a model retrained or
    copied in place (a notebook that trains, then evaluates) is loaded again rather than served stale.
    """
    key = (str(model_dir), files_stamp(Path(model_dir)))
    if key not in _MODEL_CACHE:
        from wrappers.learning.model_io import load_model

        for old in [k for k in _MODEL_CACHE if k[0] == key[0]]:
            del _MODEL_CACHE[old]
        _MODEL_CACHE[key] = load_model(str(model_dir))
    return _MODEL_CACHE[key]


def set_decoder_threads(threads: int | None) -> None:
    """Torch threads for decoding in this process (no-op without torch or for ``None``).

    Decoder batches are small: one thread per process decodes them ~50x faster than
    two busy ones, so pipelines parallelise over problems instead.
    """
    if threads is None:
        return
    try:
        import torch
    except ImportError:  # pragma: no cover - only learned samplers need torch
        return
    torch.set_num_threads(int(threads))


def check_model_for_env(model, env, metadata: dict | None = None, source: str = "the model") -> None:
    """Raise :class:`ModelFileError` unless ``model`` can sample for ``env``'s problems.

    The env id is always checked: the model's own id, or one of its family
    (:func:`lsd_envs.registration.same_family`: a maze model on another maze
    complexity); the conditioning size and state dimension once the env has a
    problem (after ``reset``).

    Args:
        model: a CVAE (anything with ``x_dim`` and ``y_dim``).
        env: a (wrapped) lsd env.
        metadata: the model's saved config (its ``env_id`` is checked against ``env.spec.id``).
        source: how messages name the model (a folder, say).
    """
    env_id = env.spec.id if getattr(env, "spec", None) is not None else None
    trained_for = (metadata or {}).get("env_id")
    if trained_for and env_id and not same_family(trained_for, env_id):
        family = env_family(trained_for)
        within = f" (it carries over to its family only: {', '.join(ENV_FAMILIES[family])})" if family else ""
        raise ModelFileError(f"{source}: a model for {trained_for}, not for {env_id}{within}")
    base = env.unwrapped
    if getattr(base, "problem", None) is None:
        return
    y = base.conditioning_vector()
    if model.y_dim != y.size:
        raise ModelFileError(f"{source}: the model takes conditions of {model.y_dim} values; "
                             f"{env_id or type(base).__name__} gives {y.size}")
    d = base.problem.dim
    if model.x_dim % d:
        raise ModelFileError(f"{source}: the model draws {model.x_dim}-D rows; this env's states are {d}-D")


def check_model_dir(model_dir, env_id: str, env_kwargs: dict | None = None, seed: int = 0) -> dict:
    """Load the model in ``model_dir`` (once per process) and check it against ``env_id``; returns its config.

    Raises:
        ModelFileError: a missing or corrupt model, or one for another env.
    """
    from lsd_envs.registration import make_env

    model, meta = cached_model(model_dir)
    env = make_env(env_id, **(env_kwargs or {}))
    env.reset(seed=seed)
    check_model_for_env(model, env, meta, source=str(model_dir))
    return meta


def make_sampler(spec, problem, *, seed: int | None = 0, model=None, conditioning=None, dependent: int | None = None,
                 policy=None, policy_env=None):
    """The sampler ``spec`` names, for ``problem``.

    Args:
        spec: a spec string or :class:`SamplerSpec`.
        problem: the planning problem.
        seed: the sampler's seed (the mixture's uniform part takes ``seed + 1``).
        model: for ``learned``: a CVAE or a model folder (loaded once per process).
        conditioning: for ``learned``: the problem's conditioning vector.
        dependent: states per model row (default ``model.x_dim // problem.dim``).
        policy: for ``rl-rollouts``: ``policy(obs) -> action``.
        policy_env: for ``rl-rollouts``: an env holding ``problem``, with the observations ``policy`` reads.

    Raises:
        InvalidInput: a bad spec, a learned spec without model or conditioning, or
            ``rl-rollouts`` without policy or env.
    """
    spec = spec if isinstance(spec, SamplerSpec) else SamplerSpec.parse(spec)
    if spec.needs_policy:
        if policy is None or policy_env is None:
            raise InvalidInput("policy", f"an RL policy and its env (sampler {spec.text!r} rolls a policy out)", None)
        from wrappers.rollout_sampler import RolloutSampler

        rollouts = RolloutSampler(problem, policy_env, policy, rng=seed)
        return MixtureSampler.with_uniform(rollouts, problem, lam=spec.lam, seed=seed)
    if not spec.learned:
        return SAMPLERS[spec.kind](problem, rng=seed)
    if model is None:
        raise InvalidInput("model", f"a trained model (sampler {spec.text!r} is learned)", None)
    if conditioning is None:
        raise InvalidInput("conditioning", f"the problem's conditioning vector (sampler {spec.text!r} is learned)", None)
    if isinstance(model, (str, bytes)) or hasattr(model, "__fspath__"):
        model = cached_model(model)[0]
    from wrappers.learned_sampler import LearnedSampler

    learned = LearnedSampler(model, conditioning, problem, rng=seed,
                             dependent=dependent or model.x_dim // problem.dim)
    return MixtureSampler.with_uniform(learned, problem, lam=spec.lam, decay=spec.decay, seed=seed)

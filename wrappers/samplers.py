"""Samplers by name — the one registry that turns ``uniform``, ``hybrid`` or ``learned:λ`` into a sampler.

Spec grammar (as ``lsd evaluate --samplers``, ``lsd generate --sampler`` and ``lsd plan --sampler`` spell it):
``KIND[:p1[:p2 ...]]``, each kind one entry of :data:`SAMPLER_KINDS` with its parameters and what it needs:

* ``uniform``, ``hybrid`` — the torch-free samplers of :data:`planners.samplers.registry.SAMPLERS`;
* ``learned:λ[:decay[:guard]]`` — the λ-mixture of the learned (CVAE) sampler and uniform
  samples (``learned`` alone is λ = 0.5; ``decay`` makes λ shrink per call), built by
  :meth:`planners.samplers.MixtureSampler.with_uniform`; needs a ``model`` and the
  problem's ``conditioning``. ``guard`` 1 turns on the out-of-distribution guard
  (:class:`wrappers.ood_guard.GuardedMixture`: λ shrinks where the first learned batch is
  mostly invalid or the conditioning lies outside the training range), 0 turns it off;
  left out, it is on for models that record their training conditions' range (those
  trained by this version's ``lsd train``) and off for older ones, so results of the
  models trained before it stay as they were;
* ``rl-rollouts:λ`` — the λ-mixture of states from noisy rollouts of an RL policy
  from the start (:class:`~wrappers.rollout_sampler.RolloutSampler`) and uniform
  samples; needs a ``policy`` and its ``policy_env``;
* ``rl-value:λ`` — the λ-mixture of uniform candidates the policy's critic puts on a
  good start→goal route (:class:`~wrappers.value_sampler.ValueSampler`, a learned
  informed set) and uniform samples; needs a ``policy`` with a critic and its ``policy_env``.

A spec is parsed once (:meth:`SamplerSpec.parse`) and carried as an object; a pipeline
asks :meth:`SamplerSpec.require` whether it can serve it before any work, and writes
``str(spec)`` only where text is due (a CSV column). A new kind is one
:func:`register_sampler_kind` call.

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
    >>> spec = SamplerSpec.parse("learned:0.9")
    >>> spec.kind, spec.lam, spec.decay, sorted(spec.needs), str(spec)
    ('learned', 0.9, 1.0, ['conditioning', 'model'], 'learned:0.9')
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from lsd_envs.registration import ENV_FAMILIES, env_family, same_family
from planners.errors import InvalidInput, ModelFileError
from planners.samplers import MixtureSampler, Sampler
from planners.samplers.registry import SAMPLERS
from wrappers.obstacle_sets import model_condition

__all__ = ["GUARD_AUTO", "RESOURCES", "SAMPLER_KINDS", "SamplerKind", "SamplerSpec", "SpecParameter", "cached_model",
           "check_model_dir", "check_model_for_env", "files_stamp", "make_sampler", "register_sampler_kind",
           "set_decoder_threads"]

#: what a sampler kind may need beyond the problem and a seed
RESOURCES = ("model", "conditioning", "dependent", "policy", "policy_env")


@dataclass(frozen=True)
class SpecParameter:
    """A number of a spec (``λ`` in ``learned:λ``): its name, default and the closed or open interval it lies in."""

    name: str
    default: float
    low: float
    high: float
    low_open: bool = False
    integer: bool = False

    def check(self, value: float) -> bool:
        """Whether ``value`` is allowed: the default (which may stand for "not given"), or in the interval."""
        above = value > self.low if self.low_open else value >= self.low
        return value == self.default or (above and value <= self.high and (not self.integer or value == int(value)))

    def describe(self) -> str:
        if self.integer:
            return f"{self.name} one of {list(range(int(self.low), int(self.high) + 1))}"
        return f"{self.name} in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class SamplerKind:
    """One sampler kind of the registry (in the manner of stable-baselines3's ``policy_aliases``).

    Attributes:
        name: the spec's first word.
        build: ``build(spec, problem, seed, **resources) -> Sampler`` (the resources it ``needs``).
        parameters: the numbers after the name, in order (each may be left out from the end).
        needs: the :data:`RESOURCES` it must be given.
        optional: the :data:`RESOURCES` it takes when given (None otherwise).
        summary: one line for help texts.
    """

    name: str
    build: Callable[..., Sampler]
    parameters: tuple[SpecParameter, ...] = ()
    needs: frozenset[str] = field(default_factory=frozenset)
    optional: frozenset[str] = field(default_factory=frozenset)
    summary: str = ""

    def grammar(self) -> str:
        return self.name + "".join(f"[:{p.name}" for p in self.parameters) + "]" * len(self.parameters)


#: name -> :class:`SamplerKind`; :func:`register_sampler_kind` adds one
SAMPLER_KINDS: dict[str, SamplerKind] = {}


def register_sampler_kind(kind: SamplerKind) -> SamplerKind:
    """Add ``kind`` to :data:`SAMPLER_KINDS` (a name taken by another kind is refused)."""
    if not isinstance(kind, SamplerKind):
        raise InvalidInput("kind", "a SamplerKind", type(kind).__name__)
    unknown = (set(kind.needs) | set(kind.optional)) - set(RESOURCES)
    if unknown:
        raise InvalidInput("kind.needs", f"resources of {list(RESOURCES)}", sorted(unknown))
    if kind.name in SAMPLER_KINDS and SAMPLER_KINDS[kind.name] != kind:
        raise InvalidInput("kind.name", f"a name not taken ({sorted(SAMPLER_KINDS)} are)", kind.name)
    if not kind.name or ":" in kind.name:
        raise InvalidInput("kind.name", "a non-empty name without ':'", kind.name)
    SAMPLER_KINDS[kind.name] = kind
    return kind


@dataclass(frozen=True)
class SamplerSpec:
    """A parsed sampler spec: its ``kind`` and the values of the kind's parameters.

    ``str(spec)`` is the text it was parsed from (the ``sampler`` column of results).
    """

    text: str
    kind: str
    values: tuple[tuple[str, float], ...] = ()

    @classmethod
    def parse(cls, text, field: str = "sampler") -> SamplerSpec:
        """Parse a spec (a :class:`SamplerSpec` is returned as it is); a bad one raises :class:`InvalidInput`
        naming ``field``."""
        if isinstance(text, SamplerSpec):
            return text
        if not isinstance(text, str):
            raise InvalidInput(field, "a sampler spec string such as 'uniform' or 'learned:0.5'", text)
        parts = text.strip().split(":")
        kind = SAMPLER_KINDS.get(parts[0])
        if kind is None or len(parts) - 1 > len(kind.parameters):
            grammars = ", ".join(k.grammar() for k in SAMPLER_KINDS.values())
            raise InvalidInput(field, f"one of {grammars}", text)
        values = []
        for param, raw in zip(kind.parameters, parts[1:] + [None] * len(kind.parameters)):
            try:
                value = param.default if raw is None else float(raw)
            except ValueError:
                raise InvalidInput(field, f"{kind.grammar()} with numbers", text) from None
            if not param.check(value):
                raise InvalidInput(field, f"{kind.grammar()} with " + ", ".join(p.describe() for p in kind.parameters),
                                   text)
            values.append((param.name, value))
        return cls(text.strip(), kind.name, tuple(values))

    def __str__(self) -> str:
        return self.text

    @property
    def sampler_kind(self) -> SamplerKind:
        """This spec's registry entry."""
        return SAMPLER_KINDS[self.kind]

    def value(self, name: str) -> float:
        """The value of parameter ``name``."""
        return dict(self.values)[name]

    @property
    def lam(self) -> float:
        """λ, for the kinds that mix (0.0 for those that do not)."""
        return dict(self.values).get("lam", 0.0)

    @property
    def decay(self) -> float:
        """λ's per-call decay (1.0 where the kind has none)."""
        return dict(self.values).get("decay", 1.0)

    @property
    def needs(self) -> frozenset[str]:
        """The resources (:data:`RESOURCES`) building it takes."""
        return self.sampler_kind.needs

    def require(self, names: dict[str, str] | None = None, **available) -> None:
        """Refuse (:class:`InvalidInput` naming the resource) a spec that needs what ``available`` lacks.

        Pass what the pipeline has, e.g. ``spec.require(model=config.model, policy=policy_dirs)``: each of
        :attr:`needs` among the names given must be present (not None, not empty). Resources that a pipeline
        derives per problem (``conditioning``, ``policy_env``, ``dependent``) are not asked for here.
        ``names`` maps a resource to the name the caller's messages use for it (``{"policy": "rl"}``).
        """
        unknown = set(available) - set(RESOURCES)
        if unknown:
            raise InvalidInput("available", f"resources of {list(RESOURCES)}", sorted(unknown))
        for name in sorted(self.needs & set(available)):
            value = available[name]
            if value is None or (isinstance(value, (str, list, tuple, dict)) and not value):
                raise InvalidInput((names or {}).get(name, name), f"a {name} (sampler {self.text!r} needs one)", value)


def _build_registered(spec: SamplerSpec, problem, seed, **resources) -> Sampler:
    return SAMPLERS[spec.kind](problem, rng=seed)


#: ``guard`` of ``learned`` left out: on where the model records its training conditions' range
GUARD_AUTO = -1.0


def _build_learned(spec: SamplerSpec, problem, seed, *, model, conditioning, dependent=None) -> Sampler:
    if isinstance(model, (str, bytes, os.PathLike)):
        model = cached_model(model)[0]
    from wrappers.learned_sampler import LearnedSampler

    learned = LearnedSampler(model, conditioning, problem, rng=seed, dependent=dependent or model.x_dim // problem.dim)
    guard = spec.value("guard")
    if guard == 1 or (guard == GUARD_AUTO and getattr(model, "condition_range", None) is not None):
        from wrappers.ood_guard import GuardedMixture

        return GuardedMixture.with_uniform(learned, problem, lam=spec.lam, decay=spec.decay, seed=seed)
    return MixtureSampler.with_uniform(learned, problem, lam=spec.lam, decay=spec.decay, seed=seed)


def _build_rollouts(spec: SamplerSpec, problem, seed, *, policy, policy_env) -> Sampler:
    from wrappers.rollout_sampler import RolloutSampler

    rollouts = RolloutSampler(problem, policy_env, policy, rng=seed)
    return MixtureSampler.with_uniform(rollouts, problem, lam=spec.lam, seed=seed)


_LAM = SpecParameter("lam", 0.5, 0.0, 1.0)
for _name in SAMPLERS:
    register_sampler_kind(SamplerKind(_name, _build_registered, summary=f"{_name} samples of the free space"))
register_sampler_kind(SamplerKind("learned", _build_learned, (_LAM, SpecParameter("decay", 1.0, 0.0, 1.0, True),
                                                               SpecParameter("guard", GUARD_AUTO, 0, 1, integer=True)),
                                  frozenset({"model", "conditioning"}), frozenset({"dependent"}),
                                  "the λ-mixture of a trained CVAE's samples and uniform ones"))
register_sampler_kind(SamplerKind("rl-rollouts", _build_rollouts, (_LAM,), frozenset({"policy", "policy_env"}),
                                  summary="the λ-mixture of an RL policy's noisy rollout states and uniform ones"))


def _build_value(spec: SamplerSpec, problem, seed, *, policy, policy_env) -> Sampler:
    import numpy as np

    from wrappers.value_sampler import ValueSampler

    if getattr(policy, "critic", None) is None:
        raise InvalidInput("rl", "a policy folder with a critic (rl-value reads it; python -m lsd.rl.critic FOLDER "
                           "fits one)", f"{getattr(policy, 'env_id', policy)}: no critic")
    base = policy_env.unwrapped
    obs = base._observation()
    rays = None
    if "rays" in policy.obs_keys:
        boxes, k = problem.boxes, problem.dim
        rays = (base.ray_directions, boxes.lo if boxes is not None else np.zeros((0, k)),
                boxes.hi if boxes is not None else np.zeros((0, k)), problem.space.low, problem.space.high)
    constants = {k: v for k, v in obs.items() if k not in ("observation", "achieved_goal", "desired_goal", "rays")}
    values = ValueSampler(problem, policy, constants, rays, rng=seed)
    return MixtureSampler.with_uniform(values, problem, lam=spec.lam, seed=seed)


register_sampler_kind(SamplerKind("rl-value", _build_value, (_LAM,), frozenset({"policy", "policy_env"}),
                                  summary="the λ-mixture of uniform samples an RL critic puts on a good start→goal "
                                          "route and uniform ones"))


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
    env_id = env.spec.id if env.spec is not None else None
    trained_for = (metadata or {}).get("env_id")
    if trained_for and env_id and not same_family(trained_for, env_id):
        family = env_family(trained_for)
        within = f" (it carries over to its family only: {', '.join(ENV_FAMILIES[family])})" if family else ""
        raise ModelFileError(f"{source}: a model for {trained_for}, not for {env_id}{within}")
    base = env.unwrapped
    if base.problem is None:
        return
    try:
        y = model_condition(model, base.conditioning_vector(), base.problem)
    except InvalidInput as err:
        kind = (getattr(model, "condition", None) or {}).get("kind")
        raise ModelFileError(f"{source}: the model's condition ({kind!r}) cannot be built for "
                             f"{env_id or type(base).__name__}'s problems: {err}") from None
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
                 policy=None, policy_env=None) -> Sampler:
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
        InvalidInput: a bad spec, or a resource the spec's kind needs left out.
    """
    spec = SamplerSpec.parse(spec)
    given = {"model": model, "conditioning": conditioning, "dependent": dependent, "policy": policy,
             "policy_env": policy_env}
    kind = spec.sampler_kind
    for name in sorted(kind.needs):
        if given[name] is None:
            raise InvalidInput(name, f"a {name} (sampler {spec.text!r} needs one)", None)
    return kind.build(spec, problem, seed, **{k: v for k, v in given.items()
                                              if k in kind.needs or (k in kind.optional and v is not None)})

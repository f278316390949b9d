"""What ``lsd evaluate`` needs from the RL baseline: ``--rl`` rows and the ``rl-rollouts:λ`` sampler's inputs.

``--rl`` takes a policy folder (``policy.safetensors`` + ``config.json``) or a
reference controller (``controller:straight``, ``controller:random``); each adds
one row per problem with ``sampler`` = ``rl:<algo>`` (or the controller's name)
and ``n_samples`` = 0 (:func:`lsd.rl.rollout.rollout_row`). A policy acts on its own env id
and on other versions of the same problem whose observation entries have the sizes it was
trained on (:func:`check_policy_for_env`: a ``-v0`` policy on the ``-v1`` id). The
``rl-rollouts:λ`` sampler rolls out the first policy folder of ``--rl``.

Example:
    >>> from lsd.rl.evaluation import check_rl, rl_rows
    >>> check_rl(["controller:straight"], "lsd/Geometric2D-v0")
    ['controller:straight']
    >>> [r["sampler"] for r in rl_rows(["controller:straight"], "lsd/Geometric2D-v0", seed=100000, index=0)]
    ['controller:straight']
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lsd.rl.controllers import CONTROLLERS, make_controller
from lsd.rl.policy import Policy, load_policy
from lsd.rl.rollout import rollout_row
from lsd_envs.registration import same_family
from planners.errors import InvalidInput, ModelFileError
from wrappers.samplers import files_stamp

__all__ = ["actor", "check_policy_for_env", "check_rl", "rl_digests", "rl_rows", "rollout_policy"]

_POLICIES: dict[tuple, Policy] = {}


def actor(spec: str):
    """The controller ``spec`` names, or the policy in folder ``spec`` (loaded once per process)."""
    if spec.startswith("controller:"):
        return make_controller(spec)
    key = (spec, files_stamp(Path(spec)))  # a policy saved again in place is loaded again
    if key not in _POLICIES:
        _POLICIES[key] = load_policy(spec)
    return _POLICIES[key]


def check_rl(specs, env_id: str) -> list[str]:
    """Check ``--rl`` values against ``env_id`` (loadable, for that env, distinct labels); returns their labels.

    Raises:
        InvalidInput: an unknown controller or two entries with the same label.
        ModelFileError: a pickle, a missing or corrupt policy, or one trained on another env.
    """
    labels = []
    for spec in specs:
        if not isinstance(spec, str):
            raise InvalidInput("rl", "policy folders or controller names", spec)
        if spec.startswith("controller:") and spec not in CONTROLLERS:
            raise InvalidInput("rl", f"a policy folder or one of {sorted(CONTROLLERS)}", spec)
        a = actor(spec)
        if isinstance(a, Policy):
            check_policy_for_env(a, env_id, source=spec)
        labels.append(a.label)
    if len(set(labels)) != len(labels):
        raise InvalidInput("rl", "entries with distinct labels (rl:<algo> per policy)", labels)
    return labels


def check_policy_for_env(policy: Policy, env_id: str, source: str = "policy") -> None:
    """Refuse a policy that cannot act on ``env_id``: trained for another problem (another version of the same
    problem is allowed, :func:`lsd_envs.registration.same_family`), or whose observation entries there differ in
    shape from those it was trained on (checked on the problem of seed 0).

    Raises:
        ModelFileError: naming the policy's env, ``env_id`` and the entries that differ.
    """
    if policy.env_id == env_id:
        return
    if not same_family(policy.env_id, env_id):
        raise ModelFileError(f"{source}: a policy for {policy.env_id}, not for {env_id}")
    try:
        env = policy.make_env(env_id)
        obs, _ = env.reset(seed=0)
    except InvalidInput as err:
        raise ModelFileError(f"{source}: a policy for {policy.env_id}; {env_id} lacks what it reads ({err})") from None
    sizes = {k: int(np.size(obs[k])) for k in policy.obs_keys}
    differ = {k: (policy.obs_sizes[k], sizes[k]) for k in policy.obs_keys if sizes[k] != policy.obs_sizes[k]}
    env.close()
    if differ:
        raise ModelFileError(f"{source}: a policy for {policy.env_id} reads observation entries of other sizes on "
                             f"{env_id} (entry: trained size, size there): {differ}")


def rl_digests(specs) -> list[str | None]:
    """Each ``--rl`` entry's weights sha256 (None for a controller), so a resumed evaluation notices a retrained policy."""
    out = []
    for spec in specs:
        a = actor(spec)
        out.append((a.config.get("tensors") or {}).get("sha256") if isinstance(a, Policy) else None)
    return out


def rl_rows(specs, env_id: str, *, seed: int, index: int, problem: dict | None = None) -> list[dict]:
    """One rollout row per ``--rl`` entry on the problem of ``seed`` (or ``problem``)."""
    return [rollout_row(actor(s), env_id, seed=seed, index=index, problem=problem) for s in specs]


def rollout_policy(specs, env_id: str, problem: dict):
    """``(policy, env)`` for ``rl-rollouts:λ``: the first policy folder of ``specs`` and an env holding ``problem``.

    Raises:
        InvalidInput: no policy folder among ``specs``.
    """
    folders = [s for s in specs if not s.startswith("controller:")]
    if not folders:
        raise InvalidInput("rl", "a policy folder (the rl-rollouts sampler rolls it out)", list(specs))
    policy = actor(folders[0])
    env = policy.make_env(env_id)
    env.reset(options={"problem": problem})
    return policy, env

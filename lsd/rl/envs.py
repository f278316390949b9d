"""The envs RL trains and evaluates on: RL-ready options, the observation entries a policy reads.

:func:`make_rl_env` is ``gym.make`` with the policy's env keyword arguments
(default :data:`DEFAULT_ENV_KWARGS`: sparse reward, ``collision="stay"``, rays) and
:class:`ObservationKeys`, which keeps only the entries the policy reads
(default :func:`default_obs_keys`: the goal-env entries, the rays and the world's
own small conditioning entries) and forwards ``compute_reward`` (for HER).

Example:
    >>> from lsd.rl.envs import make_rl_env
    >>> env = make_rl_env("lsd/NarrowGap2D-v0")
    >>> obs, info = env.reset(seed=50000)
    >>> sorted(obs), obs["rays"].shape
    (['achieved_goal', 'desired_goal', 'gap', 'observation', 'rays'], (16,))
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lsd_envs.registration import make_env
from planners.errors import InvalidInput

__all__ = ["DEFAULT_ENV_KWARGS", "ObservationKeys", "default_obs_keys", "make_rl_env"]

#: the RL-ready options RL trains with unless told otherwise
DEFAULT_ENV_KWARGS = {"reward_type": "sparse", "collision": "stay", "rays": True}
#: observation entries every policy reads (goal env + rays), then the world's own small ones
_BASE_KEYS = ["observation", "achieved_goal", "desired_goal", "rays"]
_WORLD_KEYS = {"lsd/NarrowGap2D-v0": ["gap"], "lsd/NarrowPassage-v0": ["gaps"]}


def default_obs_keys(env_id: str, env_kwargs: dict | None = None) -> list[str]:
    """The observation entries a policy for ``env_id`` reads by default (``rays`` only if the env has them)."""
    kwargs = DEFAULT_ENV_KWARGS if env_kwargs is None else env_kwargs
    keys = [k for k in _BASE_KEYS if k != "rays" or kwargs.get("rays")]
    return keys + _WORLD_KEYS.get(env_id, [])


class ObservationKeys(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Keep only ``keys`` of a Dict observation; ``compute_reward`` stays reachable.

    Args:
        env: an lsd env (as ``gym.make`` returns it).
        keys: the entries to keep (they must include the goal-env ones for HER).
    """

    def __init__(self, env: gym.Env, keys):
        keys = list(keys)
        missing = [k for k in keys if k not in env.observation_space.spaces]
        if missing:
            raise InvalidInput("obs_keys", f"entries of the observation {sorted(env.observation_space.spaces)}",
                               missing)
        gym.utils.RecordConstructorArgs.__init__(self, keys=keys)
        gym.ObservationWrapper.__init__(self, env)
        self.keys = keys
        self.observation_space = spaces.Dict({k: env.observation_space[k] for k in keys})

    def observation(self, observation):
        return {k: observation[k] for k in self.keys}

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """The wrapped env's vectorized ``compute_reward``."""
        return self.env.get_wrapper_attr("compute_reward")(achieved_goal, desired_goal, info)


def make_rl_env(env_id: str, env_kwargs: dict | None = None, obs_keys=None, **make_kwargs) -> gym.Env:
    """``gym.make(env_id, **env_kwargs)`` keeping only ``obs_keys`` (defaults: see the module docstring)."""
    kwargs = dict(DEFAULT_ENV_KWARGS if env_kwargs is None else env_kwargs)
    env = make_env(env_id, **kwargs, **make_kwargs)
    return ObservationKeys(env, obs_keys or default_obs_keys(env_id, kwargs))

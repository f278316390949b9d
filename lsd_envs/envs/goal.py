"""The goal-env interface on ``gym.make``'s outermost wrapper: :class:`ForwardComputeReward`.

Every lsd env is goal-conditioned (``achieved_goal``/``desired_goal`` and a
vectorized ``compute_reward``, for hindsight relabelling). Gymnasium 1.x
wrappers forward no attributes, and stable-baselines3, which takes an env as a
goal env when ``env.unwrapped`` has ``compute_reward``, then calls
``env.compute_reward`` on the env it was handed: on a plain ``gym.make(id)``, a
``TimeLimit``, that fails. Gymnasium-Robotics leaves this to its users
(``env.unwrapped.compute_reward``); here every id is registered with this
wrapper in ``additional_wrappers`` (:mod:`lsd_envs.registration`), which
``gym.make`` applies outside ``TimeLimit``, so ``compute_reward`` is a method of
what ``gym.make`` returns, ``env.spec`` records the wrapper and
``gym.make(env.spec)`` rebuilds the same stack.

Example:
    >>> import gymnasium as gym
    >>> import lsd_envs
    >>> env = gym.make("lsd/Geometric2D-v0")
    >>> type(env).__name__, type(env.env).__name__
    ('ForwardComputeReward', 'TimeLimit')
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> reward == env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
    True
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import PassiveEnvChecker

from planners.errors import InvalidInput


class ForwardComputeReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Expose the wrapped goal env's ``compute_reward`` on this wrapper; nothing else changes.

    Args:
        env: an env (wrapped or not) whose ``unwrapped`` env has ``compute_reward``.
    """

    def __init__(self, env: gym.Env):
        if not callable(getattr(env.unwrapped, "compute_reward", None)):
            raise InvalidInput("env", "a goal-conditioned env (its unwrapped env has compute_reward)",
                               type(env.unwrapped).__name__)
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    def reset(self, *, seed=None, options=None):
        """``reset``; a first reset that raises (a bad ``options["problem"]``) leaves the env usable.

        Works around Gymnasium 1.4's ``PassiveEnvChecker``: after its first ``reset``
        raises, it counts the reset as checked but keeps no data, and every later
        ``step`` fails with ``TypeError: cannot unpack non-iterable NoneType``. Here
        the checker is told to check the next reset again.
        """
        try:
            return self.env.reset(seed=seed, options=options)
        except Exception:
            _recheck_failed_first_reset(self.env)
            raise

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """The wrapped env's ``compute_reward`` (the innermost wrapper or env that defines it)."""
        return self.env.get_wrapper_attr("compute_reward")(achieved_goal, desired_goal, info)


def _recheck_failed_first_reset(env: gym.Env) -> None:
    """Let a ``PassiveEnvChecker`` below ``env`` whose first ``reset`` raised check the next one."""
    while isinstance(env, gym.Wrapper):
        if isinstance(env, PassiveEnvChecker) and env.checked_reset and not env.checked_step:
            if getattr(env, "_previous_data", ()) is None:
                env.checked_reset = False
        env = env.env

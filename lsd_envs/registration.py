"""Registration of every lsd environment with Gymnasium (string entry points, versioned ids).

A new env is one line in :data:`ENVS`. Every id is registered with
:data:`ADDITIONAL_WRAPPERS`, which ``gym.make`` applies outside ``TimeLimit``:
:class:`~lsd_envs.envs.goal.ForwardComputeReward` makes ``compute_reward``
reachable on the env ``gym.make`` returns (for stable-baselines3's goal-env
checks and HER).

Example:
    >>> import gymnasium as gym
    >>> import lsd_envs
    >>> "lsd/Geometric2D-v0" in gym.registry
    True
    >>> [w.name for w in gym.spec("lsd/Geometric2D-v0").additional_wrappers]
    ['ForwardComputeReward']
"""

from __future__ import annotations

import gymnasium as gym
from gymnasium.envs.registration import WrapperSpec

#: id -> (entry point, kwargs, max_episode_steps, one-line description)
ENVS: dict[str, tuple[str, dict, int, str]] = {
    "lsd/Geometric2D-v0": ("lsd_envs.envs.geometric:GeometricEnv", {"dim": 2}, 200,
                           "point robot in [0,1]^2 among 10 random cubes, straight-line connections"),
    "lsd/Geometric3D-v0": ("lsd_envs.envs.geometric:GeometricEnv", {"dim": 3}, 200,
                           "point robot in [0,1]^3 among 10 random cubes, straight-line connections"),
    "lsd/NarrowGap2D-v0": ("lsd_envs.envs.narrow_gap:NarrowGapEnv", {}, 200,
                           "toy: point robot in [0,1]^2, one 0.03-wide gap in a wall (learned sampling must win)"),
    "lsd/NarrowPassage-v0": ("lsd_envs.envs.narrow_passage:NarrowPassageEnv", {}, 200,
                             "3-D double integrator (6-D state) through three narrow passages in two walls"),
    "lsd/MazeLow-v0": ("lsd_envs.envs.maze:MazeEnv", {"complexity": "low"}, 200,
                       "2-D double integrator (4-D state) in a random maze, (n, m) = (2, 2)"),
    "lsd/MazeMedium-v0": ("lsd_envs.envs.maze:MazeEnv", {"complexity": "medium"}, 200,
                          "2-D double integrator (4-D state) in a random maze, (n, m) = (4, 2)"),
    "lsd/MazeHigh-v0": ("lsd_envs.envs.maze:MazeEnv", {"complexity": "high"}, 200,
                        "2-D double integrator (4-D state) in a random maze, (n, m) = (6, 4)"),
}


#: wrappers ``gym.make`` puts around every lsd env, outside ``TimeLimit`` (string entry points)
ADDITIONAL_WRAPPERS: tuple[WrapperSpec, ...] = (
    WrapperSpec(name="ForwardComputeReward", entry_point="lsd_envs.envs.goal:ForwardComputeReward", kwargs={}),
)


def register_envs() -> None:
    """Register every id in :data:`ENVS` (idempotent)."""
    for env_id, (entry, kwargs, steps, _) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, kwargs=dict(kwargs), max_episode_steps=steps,
                         additional_wrappers=ADDITIONAL_WRAPPERS)


def describe_envs() -> list[tuple[str, str]]:
    """``(id, description)`` for every registered lsd env."""
    return [(env_id, spec[3]) for env_id, spec in ENVS.items()]


def make_env(env_id: str, **kwargs) -> gym.Env:
    """``gymnasium.make`` for an lsd id, with a clear error for an unknown one.

    Raises:
        InvalidInput: ``env_id`` is not an lsd id (the message lists them).
    """
    from planners.errors import InvalidInput

    if env_id not in ENVS:
        raise InvalidInput("env_id", f"one of {sorted(ENVS)}", env_id)
    register_envs()
    return gym.make(env_id, **kwargs)

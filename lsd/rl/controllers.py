"""Reference controllers that drive the robot like a policy: ``controller:straight`` and ``controller:random``.

They show what learning adds: :class:`StraightController` heads straight for the
goal at the largest admissible action (geometric envs: a velocity along the line
to the goal, shortened so it does not overshoot; double integrators: a
critically damped PD law towards the goal state, scaled into the action box;
the spacecraft: that PD law for its body, its joints straight to the goal's angles);
:class:`RandomController` draws uniform actions. Both have ``label``, ``start(env,
seed)`` and ``act(obs)``, as a loaded :class:`~lsd.rl.policy.Policy` does.

Example:
    >>> import gymnasium as gym
    >>> import lsd_envs
    >>> from lsd.rl.controllers import make_controller
    >>> env = gym.make("lsd/Geometric2D-v0")
    >>> obs, _ = env.reset(seed=50000)
    >>> c = make_controller("controller:straight")
    >>> c.start(env.unwrapped, seed=0)
    >>> a = c.act(obs)
    >>> c.label, float(abs(a).max())
    ('controller:straight', 1.0)
"""

from __future__ import annotations

import numpy as np

from planners.errors import InvalidInput

__all__ = ["CONTROLLERS", "RandomController", "StraightController", "make_controller"]


class StraightController:
    """Saturated straight line to the goal (PD towards the goal state for double integrators).

    Args:
        omega: natural frequency of the double integrators' PD law (rad/s).
    """

    label = "controller:straight"

    def __init__(self, omega: float = 4.0):
        self.omega = float(omega)
        self.env = None

    def start(self, env, seed: int = 0) -> None:
        """Bind to an env's problem (``env.unwrapped``)."""
        self.env = env

    def act(self, obs: dict) -> np.ndarray:
        env = self.env
        goal = env.problem.goal.center
        state = np.asarray(obs["observation"], np.float64)
        if hasattr(env, "joint_speed"):  # the spacecraft: PD for the body, joints straight to the goal's angles
            acc = self.omega**2 * (goal[:3] - state[:3]) + 2 * self.omega * (goal[3:6] - state[3:6])
            return np.concatenate([_saturate(acc / env.max_accel),
                                   _saturate((goal[6:] - state[6:]) / (env.joint_speed * env.dt))])
        if hasattr(env, "position_dims"):
            k = env.position_dims
            acc = self.omega**2 * (goal[:k] - state[:k]) + 2 * self.omega * (goal[k:] - state[k:])
            raw = acc / env.max_accel
        else:
            raw = (goal - state) / (env.max_speed * env.dt)
        return _saturate(raw)


def _saturate(raw: np.ndarray) -> np.ndarray:
    """``raw`` scaled down (direction kept) into the action box [−1, 1], as float32."""
    peak = float(np.abs(raw).max())
    return (raw / peak if peak > 1 else raw).astype(np.float32)


class RandomController:
    """Uniform random actions, seeded per episode."""

    label = "controller:random"

    def __init__(self):
        self.rng = np.random.default_rng(0)
        self.shape = None

    def start(self, env, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        self.shape = env.action_space.shape

    def act(self, obs: dict) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, self.shape).astype(np.float32)


#: name -> controller class
CONTROLLERS = {"controller:straight": StraightController, "controller:random": RandomController}


def make_controller(name: str):
    """The controller ``name`` (a key of :data:`CONTROLLERS`)."""
    if name not in CONTROLLERS:
        raise InvalidInput("rl", f"a policy folder or one of {sorted(CONTROLLERS)}", name)
    return CONTROLLERS[name]()

"""A batched numpy vector env for the planar box worlds: every env's step, rays and reward in one call.

:class:`BoxWorldVecEnv` is a stable-baselines3 ``VecEnv`` of ``n_envs`` copies of a 2-D
:class:`~lsd_envs.envs.geometric.GeometricEnv` id (``lsd/Geometric2D-v0``/``-v1``,
``lsd/NarrowGap2D-v0``). Each slot keeps one single env only to draw its problems
(``reset`` with the same seeds and streams as ``DummyVecEnv`` over
:func:`~lsd.rl.envs.make_rl_env`), and every step runs for all slots at once in
numpy: the move, the exact segment test against each slot's boxes and the bounds
(the slab method), the rays (:func:`planners.core.rays.ray_distances`' arithmetic with
per-slot boxes; both compiled, :mod:`lsd.rl._ray_kernel`), the goal test and the reward of every ``reward_type`` — for
``"geodesic"`` the exact distance to the goal ball through each slot's visibility
graph (:class:`~lsd_envs.geodesic.VisibilityField`), queried for all slots together.
Its transitions are the single env's (``DummyVecEnv``'s, with ``TimeLimit``'s
truncation at the id's episode limit, ``terminal_observation`` and
``TimeLimit.truncated`` in the infos, auto-reset).

:class:`VecRLObservations` adds ``goal_polar`` and frame stacking to a vector env for
all slots at once, as :func:`~lsd.rl.envs.make_rl_env`'s ``goal_frame`` and
``frame_stack`` do for one env (``terminal_observation`` included), and
:func:`make_batched_env` puts the two together for ``lsd rl train --vec-env batched``.

Example:
    >>> import numpy as np
    >>> from lsd.rl.vector_env import BoxWorldVecEnv
    >>> venv = BoxWorldVecEnv(4, env_kwargs={"reward_type": "sparse", "collision": "stay", "rays": 32})
    >>> venv.seed(0)
    [0, 1, 2, 3]
    >>> obs = venv.reset()
    >>> obs["rays"].shape, obs["observation"].shape
    ((4, 32), (4, 2))
    >>> obs, rewards, dones, infos = venv.step(np.zeros((4, 2), dtype=np.float32))
    >>> rewards.tolist(), bool(dones.any())
    ([-1.0, -1.0, -1.0, -1.0], False)
    >>> keys = ["observation", "achieved_goal", "desired_goal", "rays", "goal_polar"]
    >>> venv = make_batched_env(2, "lsd/Geometric2D-v0", None, keys, goal_frame=True, frame_stack=4)
    >>> venv.reset()["goal_polar"].shape
    (2, 12)
"""

from __future__ import annotations

import math

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvWrapper

from lsd.rl import _ray_kernel
from lsd.rl.curriculum import CurriculumSchedule, draw_within
from lsd.rl.envs import DEFAULT_ENV_KWARGS, default_obs_keys, make_rl_env
from lsd_envs.envs.geometric import GeometricEnv
from lsd_envs.registration import ENVS, make_env
from planners.core.visibility import _INSIDE
from planners.errors import InvalidInput
from wrappers.rl_observations import DEFAULT_STACKED, GoalInRobotFrame, goal_polar

__all__ = ["BoxWorldVecEnv", "VecRLObservations", "is_box_world", "make_batched_env"]


def is_box_world(env_id: str) -> bool:
    """Whether ``env_id``'s env is a 2-D box world (what :class:`BoxWorldVecEnv` steps)."""
    base = make_env(env_id).unwrapped
    try:
        return isinstance(base, GeometricEnv) and base.dim == 2
    finally:
        base.close()


def _segments_hit(a, b, lo, hi):
    """(n, s) True where segment ``a[i] -> b[i, j]`` touches one of slot i's closed boxes ``lo/hi`` (n, m, 2).

    ``a`` (n, 2) or (n, s, 2), ``b`` (n, s, 2): the slab test of :func:`planners.core.boxes.segment_free_one`
    in numpy (the reference of :func:`lsd.rl._ray_kernel.segments_hit`, which the env steps with).
    """
    p0 = a[:, None, None, :] if a.ndim == 2 else a[:, :, None, :]
    dlt = b[:, :, None, :] - p0                                         # (n, s, 1, 2)
    lo, hi = lo[:, None], hi[:, None]                                   # (n, 1, m, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - p0) / dlt, (hi - p0) / dlt
    flat = dlt == 0
    inside = (p0 >= lo) & (p0 <= hi)
    near = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    far = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    enter = np.maximum(near.max(axis=-1), 0.0)
    leave = np.minimum(far.min(axis=-1), 1.0)
    return np.any(enter <= leave, axis=-1)


class BoxWorldVecEnv(VecEnv):
    """``n_envs`` planar box-world envs stepped together (see the module docstring).

    Args:
        n_envs: slots (>= 1).
        env_id: a registered id whose env is a 2-D :class:`~lsd_envs.envs.geometric.GeometricEnv`.
        env_kwargs: the env's keyword arguments (default :data:`lsd.rl.envs.DEFAULT_ENV_KWARGS`).
        obs_keys: the entries returned (default :func:`lsd.rl.envs.default_obs_keys`).
    """

    def __init__(self, n_envs: int, env_id: str = "lsd/Geometric2D-v0", env_kwargs: dict | None = None,
                 obs_keys=None, curriculum: CurriculumSchedule | None = None):
        if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise InvalidInput("n_envs", "an integer >= 1", n_envs)
        kwargs = dict(DEFAULT_ENV_KWARGS if env_kwargs is None else env_kwargs)
        probe = make_rl_env(env_id, kwargs, obs_keys)
        base = probe.unwrapped
        if not isinstance(base, GeometricEnv) or base.dim != 2:
            raise InvalidInput("env_id", "a 2-D geometric box world (lsd/Geometric2D-v0, -v1, lsd/NarrowGap2D-v0)",
                               env_id)
        self.env_id, self.env_kwargs = env_id, kwargs
        self.keys = list(obs_keys or default_obs_keys(env_id, kwargs))
        self.envs = [make_env(env_id, **kwargs).unwrapped for _ in range(int(n_envs))]
        self.max_steps = ENVS[env_id].max_episode_steps
        self.reward_type, self.collision = base.reward_type, base.collision
        self.penalty, self.bonus, self.gamma = base.collision_penalty, base.goal_bonus, base.shaping_gamma
        self.speed_dt, self.scale = (base.max_speed, base.dt), base._potential_scale()
        self.directions = base.ray_directions
        self.low, self.high = np.zeros(2), np.ones(2)  # a geometric world's bounds, [0, 1]^2
        super().__init__(int(n_envs), probe.observation_space, probe.action_space)
        probe.close()
        n, m = self.num_envs, base.n_obstacles
        self.state = np.zeros((n, 2))
        self.lo, self.hi = np.zeros((n, m, 2)), np.zeros((n, m, 2))
        self.center, self.radius = np.zeros((n, 2)), np.zeros(n)
        self.potential = np.zeros(n)
        self.elapsed = np.zeros(n, dtype=np.int64)
        self.returns = np.zeros(n)
        self.static = {k: np.zeros((n,) + self.observation_space[k].shape, np.float32) for k in self.keys}
        self.graphs: list = [None] * n
        self.nodes: np.ndarray | None = None
        self._actions: np.ndarray | None = None
        if curriculum is not None and not isinstance(curriculum, CurriculumSchedule):
            raise InvalidInput("curriculum", "a CurriculumSchedule or None", curriculum)
        self.curriculum = curriculum
        self._curriculum_rngs: list[np.random.Generator | None] = [None] * n

    # --- slots ---------------------------------------------------------------------------------
    def _reset_slot(self, i: int, seed=None, options=None) -> None:
        env = self.envs[i]
        if self.curriculum is None:
            obs, _ = env.reset(seed=seed, options=options)
        else:
            obs = self._reset_within(i, seed, options)
        problem = env.problem
        self.state[i] = env.state
        self.lo[i], self.hi[i] = problem.boxes.lo, problem.boxes.hi
        self.center[i], self.radius[i] = problem.goal.center, problem.goal.radius
        for k in self.keys:
            self.static[k][i] = obs[k]
        self.elapsed[i], self.returns[i] = 0, 0.0
        if self.reward_type == "geodesic":
            self.graphs[i] = env._field
            self.potential[i] = env._potential
            if getattr(self, "nodes", None) is not None and len(env._field.graph.nodes) <= self.nodes.shape[1]:
                self._pack_slot(i)
            else:
                self._pack_graphs()

    def _reset_within(self, i: int, seed, options) -> dict:
        """Reset slot ``i`` to a problem within the curriculum's start–goal limit
        (:func:`lsd.rl.curriculum.draw_within`, the slot's own seeded draws)."""
        env = self.envs[i]
        if seed is not None or self._curriculum_rngs[i] is None:
            self._curriculum_rngs[i] = np.random.default_rng(seed if seed is not None else int(
                env.np_random.integers(2**63)))
        last: dict = {}

        def reset_to(candidate: int) -> float:
            last["obs"] = env.reset(seed=candidate, options=options)[0]
            return float(np.linalg.norm(np.asarray(env.state, np.float64) - env.problem.goal.center))

        draw_within(reset_to, self.curriculum.limit(math.sqrt(2.0)), self._curriculum_rngs[i],
                    self.curriculum.curriculum.max_draws)
        return last["obs"]

    def _pack_slot(self, i: int) -> None:
        g = self.graphs[i]
        v = len(g.graph.nodes)
        self.nodes[i, :v], self.cost[i, :v] = g.graph.nodes, g.graph.cost_to_go
        self.nodes[i, v:], self.cost[i, v:] = (g.graph.nodes[0] if v else 0.5), np.inf
        self.fill[i] = g.fill

    def _pack_graphs(self) -> None:
        """Every slot's visibility-graph nodes and costs to go, padded to one array (for one batched query)."""
        if self.reward_type != "geodesic" or any(g is None for g in self.graphs):
            return
        width = max(len(g.graph.nodes) for g in self.graphs)
        self.nodes = np.zeros((self.num_envs, width, 2))
        self.cost = np.full((self.num_envs, width), np.inf)
        self.fill = np.zeros(self.num_envs)
        for i in range(self.num_envs):
            self._pack_slot(i)

    def _geodesic(self, pts: np.ndarray) -> np.ndarray:
        """Each slot's exact distance (n,) from ``pts[i]`` to its goal ball (:class:`VisibilityField`'s answer)."""
        offset = pts - self.center
        dist = np.linalg.norm(offset, axis=1)
        r = self.radius * (1.0 - _INSIDE)
        inside = dist <= r
        scale = np.where(inside, 1.0, r / np.maximum(dist, 1e-300))
        target = self.center + offset * scale[:, None]
        leg = np.linalg.norm(target - pts, axis=1)
        in_bounds = np.all((target >= self.low) & (target <= self.high), axis=1)
        leg_free = in_bounds & ~_ray_kernel.segments_hit(pts, target[:, None], self.lo, self.hi)[:, 0]
        best = np.where(inside, 0.0, np.where(leg_free, leg, np.inf))
        seen = ~_ray_kernel.segments_hit(pts, self.nodes, self.lo, self.hi)
        total = np.linalg.norm(np.repeat(pts[:, None], self.nodes.shape[1], 1).reshape(-1, 2)
                               - self.nodes.reshape(-1, 2), axis=1).reshape(self.cost.shape) + self.cost
        via = np.where(seen & np.isfinite(self.cost), total, np.inf).min(axis=1)
        best = np.minimum(best, via)
        valid = np.all((pts >= self.low) & (pts <= self.high), axis=1) & ~self._in_boxes(pts)
        best = np.where(valid, best, np.inf)
        return np.where(np.isfinite(best), best, self.fill)

    def _in_boxes(self, pts: np.ndarray) -> np.ndarray:
        p = pts[:, None, :]
        return np.any(np.all((p >= self.lo) & (p <= self.hi), axis=2), axis=1)

    def _rays(self) -> np.ndarray:
        """Ray distances (n, K) from every slot's position against its own boxes and the bounds."""
        return _ray_kernel.ray_distances(self.state, self.directions, self.lo, self.hi, self.low, self.high)

    def _rays_numpy(self) -> np.ndarray:
        """:meth:`_rays` in numpy, (n, K, m, 2) temporaries (the compiled kernel's reference)."""
        o, u = self.state, self.directions
        with np.errstate(divide="ignore", invalid="ignore"):
            exit_t = np.where(u[None] > 0, (self.high - o[:, None]) / u[None],
                              np.where(u[None] < 0, (self.low - o[:, None]) / u[None], np.inf))
        out = np.clip(exit_t.min(axis=-1), 0.0, None)
        if self.lo.shape[1]:
            oo, uu = o[:, None, None, :], u[None, :, None, :]
            lo, hi = self.lo[:, None], self.hi[:, None]
            with np.errstate(divide="ignore", invalid="ignore"):
                t1, t2 = (lo - oo) / uu, (hi - oo) / uu
            parallel = uu == 0
            inside = (oo >= lo) & (oo <= hi)
            near = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)).max(axis=-1)
            far = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)).min(axis=-1)
            hit = (near <= far) & (far >= 0)
            out = np.minimum(out, np.where(hit, np.maximum(near, 0.0), np.inf).min(axis=-1))
        return out

    def _observations(self) -> dict[str, np.ndarray]:
        obs = {}
        for k in self.keys:
            if k in ("observation", "achieved_goal"):
                obs[k] = self.state.astype(np.float32)
            elif k == "rays":
                obs[k] = self._rays().astype(np.float32)
            else:
                obs[k] = self.static[k].copy()
        return obs

    # --- VecEnv API ----------------------------------------------------------------------------
    def reset(self):
        for i in range(self.num_envs):
            self._reset_slot(i, seed=self._seeds[i], options=self._options[i] or None)
        self._reset_seeds()
        self._reset_options()
        return self._observations()

    def step_async(self, actions) -> None:
        acts = np.asarray(actions, dtype=np.float64)
        if acts.shape != (self.num_envs, 2):
            raise InvalidInput("actions", f"an array of shape ({self.num_envs}, 2)", f"shape {acts.shape}")
        if not np.all(np.isfinite(acts)) or np.any(np.abs(acts) > 1 + 1e-6):
            raise InvalidInput("actions", "finite values in [-1, 1]", acts)
        self._actions = acts

    def step_wait(self):
        speed, dt = self.speed_dt
        before = self.state.copy()
        nxt = before + self._actions * speed * dt
        in_bounds = np.all((before >= self.low) & (before <= self.high) & (nxt >= self.low) & (nxt <= self.high),
                           axis=1)
        collided = ~(in_bounds & ~_ray_kernel.segments_hit(before, nxt[:, None], self.lo, self.hi)[:, 0])
        length = np.linalg.norm(nxt - before, axis=1)
        self.state = np.where(collided[:, None], before, nxt)
        diff = (self.state - self.center) / self.radius[:, None]
        reached = np.einsum("ij,ij->i", diff, diff) <= 1.0
        terminated = reached | (collided & (self.collision == "terminate"))
        ag = self.state.astype(np.float32).astype(np.float64)
        dg = self.center.astype(np.float32).astype(np.float64)
        at_goal = np.linalg.norm(ag - dg, axis=-1) <= self.radius
        if self.reward_type == "cost":
            rewards = -length - self.penalty * collided + self.bonus * at_goal
        else:
            rewards = -(~at_goal).astype(np.float64) - self.penalty * collided
            if self.reward_type == "dense":
                prev = before.astype(np.float32).astype(np.float64)
                rewards = rewards + self.gamma * (-np.linalg.norm(ag - dg, axis=-1) / self.scale) \
                    + np.linalg.norm(prev - dg, axis=-1) / self.scale
            elif self.reward_type == "geodesic":
                previous = self.potential
                moved = -self._geodesic(self.state) / self.scale
                self.potential = np.where(collided, previous, moved)
                rewards = rewards + self.gamma * np.where(terminated, 0.0, self.potential) - previous
        self.elapsed += 1
        self.returns += rewards
        truncated = (self.elapsed >= self.max_steps) & ~terminated
        dones = terminated | truncated
        obs = self._observations()
        infos = []
        for i in range(self.num_envs):
            info = {"is_success": bool(reached[i]), "collision": bool(collided[i]), "step_length": float(length[i]),
                    "TimeLimit.truncated": bool(truncated[i])}
            if dones[i]:
                info["terminal_observation"] = {k: v[i].copy() for k, v in obs.items()}
                info["episode"] = {"r": float(self.returns[i]), "l": int(self.elapsed[i])}
                self._reset_slot(i)
                for k in self.keys:
                    obs[k][i] = self._slot_observation(i, k)
            infos.append(info)
        return obs, rewards.astype(np.float32), dones, infos

    def _slot_observation(self, i: int, key: str) -> np.ndarray:
        if key in ("observation", "achieved_goal"):
            return self.state[i].astype(np.float32)
        if key == "rays":
            return _ray_kernel.ray_distances(self.state[i:i + 1], self.directions, self.lo[i:i + 1], self.hi[i:i + 1],
                                             self.low, self.high)[0].astype(np.float32)
        return self.static[key][i]

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None) -> None:
        for i in self._get_indices(indices):
            setattr(self.envs[i], attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        return [getattr(self.envs[i], method_name)(*method_args, **method_kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]


class VecRLObservations(VecEnvWrapper):
    """``goal_polar`` and frame stacking for every slot of ``venv`` (see the module docstring), then ``keys``.

    Args:
        venv: a vector env whose observations hold ``observation`` and ``desired_goal`` (for the goal
            frame) and every entry of ``keys`` but ``goal_polar``.
        env_id, env_kwargs: the env it steps (for the observation space and the goal frame's reach).
        keys: the entries returned.
        goal_frame: add ``goal_polar``.
        frame_stack: frames stacked (1: none) of the entries of ``DEFAULT_STACKED``.
    """

    def __init__(self, venv: VecEnv, env_id: str, env_kwargs: dict, keys, goal_frame: bool = False,
                 frame_stack: int = 1):
        space = make_rl_env(env_id, env_kwargs, keys, goal_frame=goal_frame, frame_stack=frame_stack).observation_space
        super().__init__(venv, observation_space=space)
        self.keys, self.goal_frame, self.frame_stack = list(keys), goal_frame, int(frame_stack)
        if goal_frame:
            probe = GoalInRobotFrame(make_env(env_id, **env_kwargs))
            self.k, self.reach = probe.k, float(probe.observation_space["goal_polar"].high[0])
            probe.close()
        self.stacked = [k for k in DEFAULT_STACKED if k in self.keys] if self.frame_stack > 1 else []
        self.frames: dict[str, np.ndarray] = {}

    def _with_goal(self, obs: dict) -> dict:
        if not self.goal_frame:
            return obs
        position, goal = np.atleast_2d(obs["observation"]), np.atleast_2d(obs["desired_goal"])
        polar = goal_polar(position[:, : self.k], goal[:, : self.k], self.reach)
        return {**obs, "goal_polar": polar if np.ndim(obs["observation"]) == 2 else polar[0]}

    def _select(self, obs: dict) -> dict:
        out = {k: obs[k] for k in self.keys}
        for k in self.stacked:
            out[k] = self.frames[k].reshape(self.num_envs, -1).copy()
        return out

    def reset(self):
        obs = self._with_goal(self.venv.reset())
        for k in self.stacked:
            self.frames[k] = np.repeat(np.asarray(obs[k])[:, None], self.frame_stack, axis=1)
        return self._select(obs)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        obs = self._with_goal(obs)
        for i in np.flatnonzero(dones):
            if "terminal_observation" in infos[i]:
                last = self._with_goal(infos[i]["terminal_observation"])
                for k in self.stacked:
                    last[k] = np.concatenate([self.frames[k][i, 1:].ravel(), np.ravel(last[k])])
                infos[i]["terminal_observation"] = {k: last[k] for k in self.keys}
        for k in self.stacked:
            self.frames[k][:, :-1] = self.frames[k][:, 1:]
            self.frames[k][:, -1] = obs[k]
            self.frames[k][dones] = np.asarray(obs[k])[dones][:, None]
        return self._select(obs), rewards, dones, infos


def make_batched_env(n_envs: int, env_id: str, env_kwargs: dict | None, obs_keys, goal_frame: bool = False,
                     frame_stack: int = 1, curriculum: CurriculumSchedule | None = None) -> VecEnv:
    """A :class:`BoxWorldVecEnv` of ``n_envs`` slots returning what ``make_rl_env(env_id, env_kwargs, obs_keys,
    goal_frame=..., frame_stack=...)`` returns, for every slot at once (its resets under ``curriculum``)."""
    kwargs = dict(DEFAULT_ENV_KWARGS if env_kwargs is None else env_kwargs)
    keys = list(obs_keys or default_obs_keys(env_id, kwargs, goal_frame))
    if not goal_frame and frame_stack == 1:
        return BoxWorldVecEnv(n_envs, env_id, kwargs, keys, curriculum)
    inner = [k for k in keys if k != "goal_polar"]
    inner += [k for k in ("observation", "desired_goal") if goal_frame and k not in inner]
    return VecRLObservations(BoxWorldVecEnv(n_envs, env_id, kwargs, inner, curriculum), env_id, kwargs, keys, goal_frame,
                             frame_stack)

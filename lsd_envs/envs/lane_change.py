"""Two cars swapping lanes to reach their exits (the paper's human-demonstration system), as a Gymnasium env."""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from lsd_envs.envs.base import PlanningEnv, saturate
from lsd_envs.worlds.lane_change import (
    AX,
    GOAL_SAMPLES,
    LANE_WIDTH,
    LANES,
    RESOLUTION,
    RESOLUTION_RANGE,
    ROAD_LENGTH,
    SYSTEM,
    VX,
    WHEELBASE,
    LaneChangeSpec,
    X,
    car_poses,
    check_goal_samples,
    lane_change_bounds,
    random_lane_change_world,
)
from planners.core.problem import PlanningProblem
from planners.core.validation import positive
from planners.errors import InvalidInput
from planners.systems.bicycle import flat_to_bicycle

#: per car in ``achieved_goal``: (min(x − exit, 0), y, ẏ, ẍ, ÿ)
GOAL_PER_CAR = 5
#: the bicycle quantities the 12 flat states determine, per car (the ``bicycle`` entry)
BICYCLE_NAMES = ("heading", "speed", "accel", "curvature", "steer")
#: values of ``observation_layout``: ``observation`` all 22 (the default), or the 12 flat states (and ``bicycle`` the other 10)
LAYOUTS = ("flat", "full")


def _flat(state: np.ndarray, c: int) -> np.ndarray:
    """Car ``c``'s flat state (x, y, ẋ, ẏ, ẍ, ÿ) (n, 6) of joint states (n, 12)."""
    return state[:, [X[c], X[c] + 1, VX[c], VX[c] + 1, AX[c], AX[c] + 1]]


def bicycle_observation(states) -> np.ndarray:
    """The 22 values of ``observation``: the joint flat state (12), then per car (red, blue) its heading ψ,
    speed v, longitudinal acceleration, curvature κ and steering angle δ (:func:`~planners.systems.bicycle.flat_to_bicycle`).

    Example:
        >>> import numpy as np
        >>> from lsd_envs.envs.lane_change import bicycle_observation
        >>> s = np.zeros(12); s[[4, 6]] = 30.0, 25.0; s[9] = 0.9          # red turning left at 30 m/s
        >>> o = bicycle_observation(s[None])[0]
        >>> o.shape, round(float(o[13]), 6), round(float(o[15]), 6), float(o[18])   # v_r, κ_r = 0.9/30², v_b
        ((22,), 30.0, 0.001, 25.0)
    """
    x = np.atleast_2d(np.asarray(states, dtype=np.float64))
    cars = [flat_to_bicycle(_flat(x, c), WHEELBASE)[:, 2:] for c in range(2)]   # (ψ, v, a, δ) per car
    extra = []
    for car in cars:
        psi, v, a, delta = car.T
        extra.append(np.stack([psi, v, a, np.tan(delta) / WHEELBASE, delta], axis=1))
    return np.hstack([x] + extra)


def _bicycle_bounds() -> tuple[np.ndarray, np.ndarray]:
    """Bounds (22,) of :func:`bicycle_observation` over every state in the box (loose for the bicycle part)."""
    lo, hi = lane_change_bounds()
    v_min = float(lo[4])
    v_max = math.hypot(hi[4], hi[5])
    a_max = math.hypot(max(-lo[8], hi[8]), max(-lo[9], hi[9]))
    psi = math.atan2(hi[5], lo[4])
    kappa = a_max / v_min**2
    delta = math.atan(WHEELBASE * kappa)
    car_lo, car_hi = [-psi, v_min, -a_max, -kappa, -delta], [psi, v_max, a_max, kappa, delta]
    return np.concatenate([lo, car_lo, car_lo]), np.concatenate([hi, car_hi, car_hi])


class LaneChangeEnv(PlanningEnv):
    """## Description

    Two cars, red and blue, on a straight two-lane road (lanes of 3.75 m, 400 m) must swap lanes and
    each pass its own exit, settled in its target lane, without touching each other or the road's
    edges (:mod:`lsd_envs.worlds.lane_change`: the cars, the exact state check, the conservative
    motion check, the goal region, the problem distribution and the JSON). Each car is a kinematic
    bicycle about its rear axle, exactly a triple integrator in ``(x, y)``; the planning state (12)
    is ``(x_r, y_r, x_b, y_b)``, their velocities, then their accelerations. Planners connect states
    by the exact free-final-time 2PBVP of the triple integrator (cost ``T + Σ w∫j²``,
    :mod:`planners.systems.triple_integrator`).

    ## Action Space

    ``Box(-1, 1, (4,))``: the jerks ``(j_x, j_y)`` of red, then blue, scaled by ``max_jerk_x``
    (8 m/s³) and ``max_jerk_y`` (4 m/s³), held for ``dt`` (0.05 s) and integrated exactly
    (``p += v dt + a dt²/2 + j dt³/6``, ``v += a dt + j dt²/2``, ``a += j dt``).

    ## Observation Space

    A flat ``Dict`` of float32 arrays:

    * ``observation`` (22, the default ``observation_layout="full"``): the state, the planners' 12
      flat states, then per car (red, blue) its heading ψ, speed v, longitudinal acceleration,
      curvature κ and steering angle δ, which the flat state determines — the 22 values of
      :func:`bicycle_observation`: the paper gives its lane change "a total of 22 states" without
      listing them, and this is our reading of that number (the data source logs the 12 flat ones).
      With ``observation_layout="flat"``, ``observation`` holds the 12 and a ``bicycle`` entry the
      other 10. Planners plan in the 12.
    * ``achieved_goal`` (10): per car ``(min(x − x_exit, 0), y, ẏ, ẍ, ÿ)``; ``desired_goal`` (10):
      per car ``(0, y_target, 0, 0, 0)``. The goal is reached when, per car, the first entry is at
      least the desired one and the others are within the goal tolerances (0.4 m, 0.3 m/s,
      2 m/s², 0.5 m/s²): the goal region's test (the joint state is valid on every state the env
      keeps).
    * ``start`` (12); ``exits`` (2) the exits' x; ``targets`` (2) the target lanes' centre y.
    * ``rays`` (with ``rays=True`` or K): per car (red's K, then blue's), the distance from the
      car's body centre along K fixed directions in the road plane to the other car's rectangle or
      the road's edges (exact ray–rectangle intersections).

    ## Rewards

    ``reward_type="cost"`` (default): ``−(dt + Σ w_i j_i² dt)`` (the planners' cost of the step),
    ``−collision_penalty`` on a collision, ``+goal_bonus`` on reaching the goal; ``"sparse"`` and
    ``"dense"`` as the base env; ``"geodesic"`` is ``"dense"`` here (no obstacles but the cars).
    ``compute_reward`` is vectorized (HER).

    ## Starting State

    The problem's start state (red behind and faster, each car at its lane centre).

    ## Episode End

    Terminated on reaching the goal or on a colliding step (``collision="terminate"``): a step
    whose constant-jerk trajectory fails the planners' motion check (the cars' rectangles grown by
    ``resolution / 2``, the road, the speed and acceleration bounds, ``|a_lat| <= 4``). Truncated
    after 400 steps (20 s, registered).

    ## Arguments

    ``gym.make("lsd/LaneChange-v0", render_mode="rgb_array")``; ``resolution`` (in [1e-4, 0.5] m),
    ``observation_layout`` (``"flat"`` or ``"full"``, above), ``goal_samples`` (8: the goal states drawn
    from the goal region, not chosen from the start, that planners add; the JSON's ``goal_states``),
    ``dt``, ``max_jerk_x``, ``max_jerk_y``, ``collision_penalty``, ``goal_bonus`` and the base env's
    RL options. ``reset(options={"problem": spec_or_json_dict})`` sets a given problem.

    ## Version History

    * v0: initial version (its goal states drawn from the goal region, ``goal_samples``, before any results).

    Example:
        >>> import gymnasium as gym
        >>> import lsd_envs
        >>> env = gym.make("lsd/LaneChange-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs["observation"].shape, obs["achieved_goal"].shape
        ((22,), (10,))
        >>> flat = gym.make("lsd/LaneChange-v0", observation_layout="flat").reset(seed=0)[0]
        >>> env.unwrapped.conditioning_vector().shape, flat["observation"].shape, flat["bicycle"].shape
        ((16,), (12,), (10,))
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0)
        >>> reward == env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info), info["collision"]
        (True, False)
    """

    def __init__(self, render_mode: str | None = None, resolution: float = RESOLUTION, dt: float = 0.05,
                 max_jerk_x: float = 8.0, max_jerk_y: float = 4.0, collision_penalty: float = 1.0,
                 goal_bonus: float = 1.0, reward_type: str = "cost", collision: str = "terminate",
                 rays: int | bool = 0, shaping_gamma: float = 1.0, nontrivial: bool = False,
                 observation_layout: str = "full", goal_samples: int = GOAL_SAMPLES):
        self.goal_samples = check_goal_samples(goal_samples)
        if observation_layout not in LAYOUTS:
            raise InvalidInput("observation_layout", f"one of {list(LAYOUTS)}", observation_layout)
        self.observation_layout = observation_layout
        super().__init__(render_mode, dt=dt, collision_penalty=collision_penalty, goal_bonus=goal_bonus,
                         reward_type=reward_type, collision=collision, rays=rays, shaping_gamma=shaping_gamma,
                         nontrivial=nontrivial)
        self.resolution = positive(resolution, "resolution")
        if not RESOLUTION_RANGE[0] <= self.resolution <= RESOLUTION_RANGE[1]:
            raise InvalidInput("resolution", f"a number in [{RESOLUTION_RANGE[0]:g}, {RESOLUTION_RANGE[1]:g}] (m)",
                               resolution)
        self.max_jerk_x = positive(max_jerk_x, "max_jerk_x")
        self.max_jerk_y = positive(max_jerk_y, "max_jerk_y")
        self.state_dim = 12
        lo, hi = lane_change_bounds()
        self.action_space = spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        goal_lo = np.tile([-ROAD_LENGTH, lo[1], lo[5], lo[8], lo[9]], 2)
        goal_hi = np.tile([0.0, hi[1], hi[5], hi[8], hi[9]], 2)
        obs_space = self._build_observation_space(lo, hi, goal_lo, goal_hi)
        obs_lo, obs_hi = _bicycle_bounds()
        entries = dict(obs_space.spaces)
        if self.observation_layout == "full":
            entries["observation"] = spaces.Box(obs_lo.astype(np.float32), obs_hi.astype(np.float32), dtype=np.float32)
        else:
            entries["bicycle"] = spaces.Box(obs_lo[12:].astype(np.float32), obs_hi[12:].astype(np.float32),
                                            dtype=np.float32)
        if self.rays:
            entries["rays"] = spaces.Box(0.0, math.hypot(ROAD_LENGTH, LANES * LANE_WIDTH),
                                         (2 * len(self.ray_directions),), dtype=np.float32)
        self.observation_space = spaces.Dict(entries)

    def _position_dims(self) -> int:
        return 2   # rays are cast in the road plane, from each car's body centre

    def _extra_observation_spaces(self):
        f32 = np.float32
        return {"exits": spaces.Box(0.0, ROAD_LENGTH, (2,), dtype=f32),
                "targets": spaces.Box(0.0, LANES * LANE_WIDTH, (2,), dtype=f32)}

    def _extra_observation(self):
        return {"exits": self.world.exit_x, "targets": self.world.targets()}

    def _observation(self) -> dict[str, np.ndarray]:
        obs = super()._observation()
        full = bicycle_observation(self.state[None])[0].astype(np.float32)
        if self.observation_layout == "full":
            obs["observation"] = full
        else:
            obs["bicycle"] = full[12:]
        obs["desired_goal"] = self._desired_goal().astype(np.float32)
        return obs

    # --- worlds --------------------------------------------------------------------------------
    def _draw_world(self, rng):
        return random_lane_change_world(rng, resolution=self.resolution, goal_samples=self.goal_samples)

    def _world_from_options(self, problem):
        if isinstance(problem, dict):
            if problem.get("system") != SYSTEM:
                raise InvalidInput("options['problem']", f"a LaneChangeSpec or its JSON dict (system '{SYSTEM}')",
                                   problem.get("system"))
            problem = LaneChangeSpec.from_dict(problem)
        if not isinstance(problem, LaneChangeSpec):
            raise InvalidInput("options['problem']", "a LaneChangeSpec or its JSON dict", type(problem).__name__)
        return problem

    def _make_problem(self, world: LaneChangeSpec) -> PlanningProblem:
        return world.to_problem()

    def problem_dict(self) -> dict:
        """The current problem as its JSON object (schema: :mod:`lsd_envs.worlds.lane_change`)."""
        return self.world.to_dict()

    def conditioning_vector(self) -> np.ndarray:
        """y = [start (12), the exits' x (2), the target lanes' centre y (2)] as float32 (16 values)."""
        return self.world.conditioning_vector().astype(np.float32)

    def reference_action(self, state: np.ndarray, omega: float) -> np.ndarray:
        """Per car the triple integrator's critically damped laws at frequency ``omega`` towards the goal state:
        laterally to its ``(y, ẏ, ÿ)`` (``j = ω³Δy + 3ω²Δẏ + 3ωΔÿ``), along the road to its speed and
        acceleration only (``j = 3ω²Δẋ + 3ωΔẍ``: the goal is a half-line in ``x``), scaled into the action box."""
        goal, state = self.problem.goal.center, np.asarray(state, np.float64)[:12]   # the state (or the full layout's)
        d = goal - state
        jerk = omega**3 * d[:4] * [0, 1, 0, 1] + 3 * omega**2 * d[4:8] + 3 * omega * d[8:]
        return saturate(jerk / self._jerk_scale())

    # --- goal ----------------------------------------------------------------------------------
    def _achieved_goal(self, state: np.ndarray) -> np.ndarray:
        s = np.asarray(state, dtype=np.float64)
        exits = self.world.exit_x
        return np.concatenate([[min(s[X[c]] - exits[c], 0.0), s[X[c] + 1], s[VX[c] + 1], s[AX[c]], s[AX[c] + 1]]
                               for c in range(2)])

    def _desired_goal(self) -> np.ndarray:
        t = self.world.targets()
        return np.array([0.0, t[0], 0.0, 0.0, 0.0, 0.0, t[1], 0.0, 0.0, 0.0])

    def _goal_reached(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        tol = self.world.goal_tolerance
        width = np.array([tol["y"], tol["vy"], tol["ax"], tol["ay"]])
        ok = np.ones(achieved.shape[:-1], dtype=bool)
        for c in range(2):
            a, d = achieved[..., GOAL_PER_CAR * c:GOAL_PER_CAR * (c + 1)], desired[..., GOAL_PER_CAR * c:GOAL_PER_CAR * (c + 1)]
            ok &= (a[..., 0] >= d[..., 0]) & np.all(np.abs(a[..., 1:] - d[..., 1:]) <= width * (1 + 1e-6), axis=-1)
        return ok

    def _potential_scale(self) -> float:
        lo, hi = lane_change_bounds()
        per_car = np.array([hi[4], hi[5], max(-lo[9], hi[9]), self.max_jerk_x, self.max_jerk_y]) * self.dt
        return float(np.sqrt(2.0) * np.linalg.norm(per_car))

    def _distance_field(self):
        return None   # no obstacles but the cars: the goal-space distance, as "dense"

    # --- motion --------------------------------------------------------------------------------
    def _jerk_scale(self) -> np.ndarray:
        return np.array([self.max_jerk_x, self.max_jerk_y, self.max_jerk_x, self.max_jerk_y])

    def _jerk(self, action) -> np.ndarray:
        return np.asarray(action, dtype=np.float64) * self._jerk_scale()

    def _move(self, state, action):
        """Exact constant-jerk step of both cars."""
        j, dt = self._jerk(action), self.dt
        p, v, a = state[:4], state[4:8], state[8:]
        return np.concatenate([p + v * dt + a * dt**2 / 2 + j * dt**3 / 6, v + a * dt + j * dt**2 / 2, a + j * dt])

    def _segment_free(self, a, b) -> np.ndarray:
        """The planners' motion check of the executed step (the fixed-time connection of duration dt is that step)."""
        return self.problem.motion.check_fixed_time(a, b, self.dt)

    def step_cost(self, action) -> float:
        """The planners' cost of one step: ``dt + Σ_i w_i j_i² dt``."""
        j = self._jerk(action)
        w = self.problem.connection.weights
        return float(self.dt * (1.0 + w @ (j * j)))

    def _step_cost(self, state, nxt, action) -> float:
        return self.step_cost(action)

    # --- rays ----------------------------------------------------------------------------------
    def ray_distances(self, state: np.ndarray | None = None) -> np.ndarray:
        """Distances (2K,) from each car's body centre (red's K, then blue's) along the fixed rays to the other
        car's rectangle or the road's edges (the rectangle [0, 400] × [0, 7.5]); 0 from inside the other car."""
        if self.ray_directions is None:
            raise InvalidInput("rays", "an env made with rays=True or rays=K", self.rays)
        s = (self.state if state is None else np.asarray(state, dtype=np.float64))[None]
        center, u = car_poses(s)
        validity = self.problem.validity
        half = np.array([validity.half_l, validity.half_w])
        d = self.ray_directions
        out = []
        for c in range(2):
            o = center[0, c]
            with np.errstate(divide="ignore", invalid="ignore"):
                road_hi = np.array([ROAD_LENGTH, LANES * LANE_WIDTH])
                to_edge = np.where(d > 0, (road_hi - o) / d, np.where(d < 0, -o / d, np.inf)).min(axis=1)
                best = np.maximum(to_edge, 0.0)
                oc, ou = center[0, 1 - c], u[0, 1 - c]
                axes = np.array([ou, [-ou[1], ou[0]]])                       # the other car's frame
                rel, dl = axes @ (o - oc), d @ axes.T                        # (2,), (K, 2)
                t1, t2 = (-half - rel) / dl, (half - rel) / dl
                lo = np.where(dl == 0, np.where(np.abs(rel) <= half, -np.inf, np.inf), np.minimum(t1, t2))
                hi = np.where(dl == 0, np.where(np.abs(rel) <= half, np.inf, -np.inf), np.maximum(t1, t2))
            enter, leave = lo.max(axis=1), hi.min(axis=1)
            hit = (enter <= leave) & (leave >= 0)
            best = np.where(hit, np.minimum(best, np.maximum(enter, 0.0)), best)
            out.append(best)
        return np.concatenate(out)

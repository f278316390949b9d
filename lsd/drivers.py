"""Scripted human-like drivers for the lane change: demonstrations that can ship (no human data in them).

Both cars of a lane-change problem (:mod:`lsd_envs.worlds.lane_change`) are driven by the same
scripted driver with its own parameters, drawn per episode from ``SeedSequence([seed])``:

* **Longitudinal**: IDM (Treiber et al. 2000), ``a_cmd = a[1 − (v/v₀)⁴ − (s*/s)²]`` with
  ``s* = s₀ + vT + vΔv/(2√(ab))`` and ``s`` the bumper gap to the leader (the other car when it is
  ahead in the car's lane or in the lane either car is moving into), plus OU noise (σ 0.2 m/s²,
  τ 2 s); actuation through a first-order lag, jerk ``(a_cmd − ẍ)/τ_a`` (|j| <= 8 m/s³).
* **Lane decision** (MOBIL, Kesting et al. 2007), every 0.5 s after a reaction delay: change to the
  target lane when the incentive ``ã_self − a_self + p(ã_other − a_other) + a_bias(x) > 0.2 m/s²``
  with the exit bias ``a_bias = 3·clip(1 − (x_exit − x)/D_mand, 0, 1)`` growing toward the exit, and
  when safe (the new follower's and the car's own IDM accelerations >= −4 m/s², the bumper gap at
  least ``s₀``; a car changing lanes counts as in both lanes).
* **Passing order**: once a car is within ``D_mand`` of its exit while the cars are still in their
  start lanes within 30 m of each other, the car ahead in ``Δx + 2Δv`` (a logistic draw, scale 5 m)
  raises its desired speed by U[2, 5] m/s and the other lowers it by U[1, 4] (kept in [20, 34.5]):
  both orders occur. The yielding car follows the other while it is still in the other lane,
  braking at most its comfortable ``b``.
* **Taking the exit**: a car past its exit and settled in its target lane slows toward an exit
  speed U[18, 24] m/s, braking at most U[0.8, 1.5] m/s², so it stays on the road while the other
  car reaches its own exit.
* **Lateral**: a minimum-jerk quintic from the current ``(y, ẏ, ÿ)`` to the target lane's centre
  at rest over ``T_lc ~ clip(N(5.5, 1.5), 3.5, 8)`` s (human lane changes take about 6 s);
  otherwise lane keeping, a critically damped jerk law to the lane centre plus an OU offset
  (σ 0.15 m, τ 4 s).

Every step (20 Hz) is a constant-jerk motion integrated exactly, so a demonstration is a
trajectory of the joint triple integrator; it is accepted when every step passes the planners'
motion check (:meth:`~lsd_envs.worlds.lane_change.LaneChangeMotionValidator.check_fixed_time`) and
the joint state reaches the goal region within 20 s. A rejected episode has one reason
(:data:`REASONS`): ``collision`` (a state fails the exact state check), ``left the bounds`` (with
the first coordinate out of its bounds: ``x`` past the road's end, a speed or an acceleration),
``timeout`` (20 s without the goal) or ``motion check`` (a step fails it). Rejections are counted,
never tuned away; the acceptance rule is the planners' checks.

Example:
    >>> from lsd.drivers import drive, lane_change_world
    >>> episode = drive(lane_change_world(0), seed=0)
    >>> episode.accepted, episode.states.shape[1], bool(episode.cost > episode.duration)
    (True, 12, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lsd_envs.worlds.lane_change import CAR_LENGTH, LANE_WIDTH, LaneChangeSpec, lane_centers
from planners.errors import InvalidInput

__all__ = ["DriverEpisode", "PARAMETER_RANGES", "REASONS", "demonstrations", "drive", "draw_parameters", "driver_record",
           "episode_states_at", "lane_change_world"]

#: simulation step (s), recording step (s), the episode limit (s)
DT, RECORD_DT, HORIZON = 0.05, 0.1, 20.0
#: per driver, drawn per episode: (low, high) of uniform draws (``T_lc``: mean, sd, low, high of a clipped normal)
PARAMETER_RANGES = {
    "v0": (30.0, 36.0), "T": (1.0, 1.8), "a": (1.0, 2.0), "b": (1.5, 3.0), "tau_a": (0.4, 0.8),
    "politeness": (0.0, 0.5), "D_mand": (250.0, 350.0), "reaction": (0.3, 0.8), "T_lc": (5.5, 1.5, 3.5, 8.0),
    "boost": (2.0, 5.0), "yield": (1.0, 4.0), "v_exit": (18.0, 24.0), "b_exit": (0.8, 1.5),
}
S0, DELTA, B_SAFE, A_TH, A_MAND, MAX_JERK = 2.0, 4.0, 4.0, 0.2, 3.0, 8.0
#: the commanded acceleration's range (m/s²; inside the state bounds [−6, 4] with room for the noise)
A_CMD = (-5.0, 3.0)
#: the desired speeds' range after the passing-order rule (m/s; the state bounds are [15, 36])
V0_RANGE = (20.0, 34.5)
#: rejection reasons, in the order they are tested each step
REASONS = ("collision", "left the bounds", "timeout", "motion check")
DECISION_DT = 0.5
ACC_NOISE, ACC_TAU, LAT_NOISE, LAT_TAU = 0.2, 2.0, 0.15, 4.0
LANE_GAIN = 1.2          #: the lane-keeping law's frequency ω (jerk = ω³Δy − 3ω²ẏ − 3ωÿ)
ORDER_RANGE = 30.0       #: the passing-order rule applies while the cars are this close (m)
YIELD_HEADWAY = 0.5      #: the yielding car follows the other, still in the other lane, at this time gap (s)


@dataclass
class DriverEpisode:
    """One simulated episode: the joint states every 0.1 s (and the last, goal, state), the drivers' parameters."""

    states: np.ndarray
    times: np.ndarray
    accepted: bool
    reason: str
    params: dict
    cost: float
    red_leads: bool
    duration: float
    jerks: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 4)))

    def evenly(self, k: int) -> np.ndarray:
        """``k`` recorded states evenly spaced in time, the start and the last state included: (k, 12)."""
        idx = np.round(np.linspace(0, len(self.states) - 1, int(k))).astype(int)
        return self.states[idx]


def lane_change_world(seed: int) -> LaneChangeSpec:
    """The problem ``lsd/LaneChange-v0`` draws at ``reset(seed=seed)``."""
    import gymnasium as gym

    import lsd_envs  # noqa: F401

    env = gym.make("lsd/LaneChange-v0")
    env.reset(seed=int(seed))
    return env.unwrapped.world


def draw_parameters(rng: np.random.Generator) -> dict:
    """Both drivers' parameters (each value a list [red, blue]), from ``rng``."""
    out = {}
    for name, rg in PARAMETER_RANGES.items():
        if name == "T_lc":
            mean, sd, lo, hi = rg
            out[name] = np.clip(rng.normal(mean, sd, 2), lo, hi).tolist()
        else:
            out[name] = rng.uniform(rg[0], rg[1], 2).tolist()
    return out


def _idm(v, v0, T, a, b, gap, dv):
    """IDM acceleration; ``gap`` None means no leader."""
    free = a * (1.0 - (max(v, 0.0) / v0) ** DELTA)
    if gap is None:
        return free
    s_star = S0 + max(0.0, v * T + v * dv / (2.0 * math.sqrt(a * b)))
    return free - a * (s_star / max(gap, 0.1)) ** 2


def _quintic_jerk(y0, v0, a0, y1, T, t):
    """Jerk at time ``t`` of the minimum-jerk quintic from (y0, v0, a0) to (y1, 0, 0) over ``T``."""
    d = np.array([y1 - y0 - v0 * T - 0.5 * a0 * T * T, -v0 - a0 * T, -a0])
    M = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4], [6 * T, 12 * T**2, 20 * T**3]])
    c3, c4, c5 = np.linalg.solve(M, d)
    return 6 * c3 + 24 * c4 * t + 60 * c5 * t * t


def drive(spec: LaneChangeSpec, seed: int) -> DriverEpisode:
    """Simulate both drivers on ``spec`` with parameters and noise from ``SeedSequence([seed])``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**63:
        raise InvalidInput("seed", "an integer in [0, 2**63)", seed)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed)]))
    prm = draw_parameters(rng)
    order_u = float(rng.random())
    problem = spec.to_problem()
    centers = lane_centers()
    targets = spec.targets()
    target_lane = np.asarray(spec.exit_lane, dtype=int)
    v0 = np.array(prm["v0"], dtype=float)
    s = spec.start.astype(np.float64).copy()
    lane = np.array([int(s[1] > LANE_WIDTH), int(s[3] > LANE_WIDTH)])
    change = [None, None]            # (start time, T_lc, y0, vy0, ay0, target y) while changing
    next_decision = np.array(prm["reaction"], dtype=float)
    acc_noise, lat_off = np.zeros(2), np.zeros(2)
    ordered, yielding = False, -1
    goal_lo, goal_hi = problem.goal._box()
    n_steps = int(round(HORIZON / DT))
    every = int(round(RECORD_DT / DT))
    traj, jerks = [s.copy()], []
    reason, done = "timeout", False
    for k in range(n_steps):
        t = k * DT
        x, y = s[[0, 2]], s[[1, 3]]
        vx, vy, ax, ay = s[[4, 6]], s[[5, 7]], s[[8, 10]], s[[9, 11]]
        if not ordered and min(spec.exit_x - x) < max(prm["D_mand"]) and abs(x[0] - x[1]) < ORDER_RANGE and \
                change[0] is None and change[1] is None and np.all(lane != target_lane):
            dx, dv = x[0] - x[1], vx[0] - vx[1]
            red_first = order_u < 1.0 / (1.0 + math.exp(-(dx + 2.0 * dv) / 5.0))
            lead, follow = (0, 1) if red_first else (1, 0)
            v0[lead] = min(v0[lead] + prm["boost"][lead], V0_RANGE[1])
            v0[follow] = max(v0[follow] - prm["yield"][follow], V0_RANGE[0])
            ordered = True
            yielding = follow
        acc = np.zeros(2)
        for c in range(2):
            o = 1 - c
            lanes_c = {lane[c]} | ({int(round((change[c][5] - centers[0]) / LANE_WIDTH))} if change[c] else set())
            lanes_o = {lane[o]} | ({int(round((change[o][5] - centers[0]) / LANE_WIDTH))} if change[o] else set())
            ahead = x[o] > x[c]
            follows = ahead and (lanes_c & lanes_o or (c == yielding and lane[c] != target_lane[c]))
            gap = x[o] - x[c] - CAR_LENGTH if follows else None
            virtual = c == yielding and not lanes_c & lanes_o
            headway = YIELD_HEADWAY if virtual else prm["T"][c]
            exiting = x[c] >= spec.exit_x[c] and change[c] is None and lane[c] == target_lane[c]
            acc[c] = _idm(vx[c], prm["v_exit"][c] if exiting else v0[c], headway, prm["a"][c], prm["b"][c], gap,
                          vx[c] - vx[o])
            if virtual:
                acc[c] = max(acc[c], -prm["b"][c])       # following a car in the other lane: comfortable braking
            if exiting:
                acc[c] = max(acc[c], -prm["b_exit"][c])
            if change[c] is None and lane[c] != target_lane[c] and t >= next_decision[c]:
                next_decision[c] = t + DECISION_DT
                if _wants_change(c, s, lane, target_lane, change, prm, v0, spec.exit_x[c], acc[c]):
                    tlc = prm["T_lc"][c]
                    change[c] = (t, tlc, y[c], vy[c], ay[c], targets[c])
        jx = np.clip((np.clip(acc + acc_noise, *A_CMD) - ax) / np.array(prm["tau_a"]), -MAX_JERK, MAX_JERK)
        jy = np.zeros(2)
        for c in range(2):
            if change[c] is not None:
                t0, tlc, yc0, vyc0, ayc0, yt = change[c]
                tau = t - t0 + 0.5 * DT
                if tau < tlc:
                    jy[c] = _quintic_jerk(yc0, vyc0, ayc0, yt, tlc, tau)
                    continue
                lane[c] = int(yt > LANE_WIDTH)
                change[c] = None
            w = LANE_GAIN
            jy[c] = w**3 * (centers[lane[c]] + lat_off[c] - y[c]) - 3 * w * w * vy[c] - 3 * w * ay[c]
        jy = np.clip(jy, -4.0, 4.0)
        j = np.array([jx[0], jy[0], jx[1], jy[1]])
        p, v, a = s[:4], s[4:8], s[8:]
        s = np.concatenate([p + v * DT + a * DT**2 / 2 + j * DT**3 / 6, v + a * DT + j * DT**2 / 2, a + j * DT])
        jerks.append(j)
        traj.append(s.copy())
        acc_noise += -acc_noise * DT / ACC_TAU + ACC_NOISE * math.sqrt(2 * DT / ACC_TAU) * rng.normal(size=2)
        lat_off += -lat_off * DT / LAT_TAU + LAT_NOISE * math.sqrt(2 * DT / LAT_TAU) * rng.normal(size=2)
        out = np.flatnonzero((s < problem.space.low) | (s > problem.space.high))
        if out.size:
            reason = f"left the bounds ({problem.space.names[out[0]]})"
            break
        if np.all((s >= goal_lo) & (s <= goal_hi)):           # the goal box; the state check follows, batched
            reason, done = "goal", True
            break
    traj_arr, jerk_arr = np.array(traj), np.array(jerks)
    invalid = np.flatnonzero(~problem.validity(traj_arr))
    if invalid.size:                  # the first invalid state ends the episode, before any later event
        done, reason = False, "collision"
    accepted = done
    if done:
        ok = problem.motion.check_fixed_time(traj_arr[:-1], traj_arr[1:], DT)
        if not ok.all():
            accepted, reason = False, f"motion check (step {int(np.argmin(ok))})"
    keep = np.r_[np.arange(0, len(traj_arr), every), [len(traj_arr) - 1]]
    keep = np.unique(keep)
    w = np.tile(np.asarray(spec.weights, dtype=float), 2)
    duration = DT * len(jerk_arr)
    cost = float(duration + DT * np.sum((jerk_arr**2) @ w)) if len(jerk_arr) else 0.0
    params = {**prm, "order_u": order_u}
    return DriverEpisode(states=traj_arr[keep], times=keep * DT, accepted=accepted, reason=reason, params=params,
                         cost=cost, red_leads=bool(traj_arr[-1, 0] > traj_arr[-1, 2]), duration=duration,
                         jerks=jerk_arr)


def _wants_change(c, s, lane, target_lane, change, prm, v0, exit_x, a_self) -> bool:
    """MOBIL with the exit bias (module docstring), for car ``c`` moving into its target lane."""
    o = 1 - c
    x, vx = s[[0, 2]], s[[4, 6]]
    other_in_target = lane[o] == target_lane[c] or change[o] is not None    # a changing car is in both lanes
    gap = abs(x[o] - x[c]) - CAR_LENGTH
    a_new_self, a_new_other, a_other = _idm(vx[c], v0[c], prm["T"][c], prm["a"][c], prm["b"][c], None, 0.0), 0.0, 0.0
    if other_in_target:
        if gap < S0:
            return False
        if x[o] > x[c]:
            a_new_self = _idm(vx[c], v0[c], prm["T"][c], prm["a"][c], prm["b"][c], gap, vx[c] - vx[o])
        else:
            a_other = _idm(vx[o], v0[o], prm["T"][o], prm["a"][o], prm["b"][o], None, 0.0)
            a_new_other = _idm(vx[o], v0[o], prm["T"][o], prm["a"][o], prm["b"][o], gap, vx[o] - vx[c])
            if a_new_other < -B_SAFE:
                return False
            a_new_other -= a_other
    if a_new_self < -B_SAFE:
        return False
    bias = A_MAND * min(max(1.0 - (exit_x - x[c]) / prm["D_mand"][c], 0.0), 1.0)
    return a_new_self - a_self + prm["politeness"][c] * a_new_other + bias > A_TH


def demonstrations(seeds, states_per_problem: int = 20) -> dict:
    """Driver demonstrations for the problems ``lsd/LaneChange-v0`` draws at ``seeds`` (episode seed = problem seed).

    Returns:
        ``{"states": (M·K, 12), "conditioning": (M·K, 16) float32, "seeds": accepted seeds (M,),
        "rejected": {seed: reason}, "params": {seed: parameters}, "costs": (M,), "red_leads": (M,)}``
        with K = ``states_per_problem`` states per accepted episode, evenly in time.
    """
    states, cond, kept, rejected, params, costs, leads = [], [], [], {}, {}, [], []
    for seed in seeds:
        spec = lane_change_world(int(seed))
        ep = drive(spec, int(seed))
        if not ep.accepted:
            rejected[int(seed)] = ep.reason
            continue
        x = ep.evenly(states_per_problem)
        states.append(x)
        cond.append(np.repeat(spec.conditioning_vector()[None].astype(np.float32), len(x), axis=0))
        kept.append(int(seed))
        params[int(seed)] = ep.params
        costs.append(ep.cost)
        leads.append(ep.red_leads)
    return {"states": np.concatenate(states) if states else np.zeros((0, 12)),
            "conditioning": np.concatenate(cond) if cond else np.zeros((0, 16), np.float32),
            "seeds": np.array(kept, dtype=np.int64), "rejected": rejected, "params": params,
            "costs": np.array(costs), "red_leads": np.array(leads, dtype=bool)}


def episode_states_at(episode: DriverEpisode, phases) -> np.ndarray:
    """The episode's exact states at the time fractions ``phases`` (k,) of its duration, (k, 12): the 20 Hz
    constant-jerk steps rebuilt from the start and the recorded jerks, then propagated within the step."""
    phases = np.asarray(phases, dtype=np.float64)
    s = episode.states[0].astype(np.float64).copy()
    traj = [s.copy()]
    for j in episode.jerks:
        p, v, a = s[:4], s[4:8], s[8:]
        s = np.concatenate([p + v * DT + a * DT**2 / 2 + j * DT**3 / 6, v + a * DT + j * DT**2 / 2, a + j * DT])
        traj.append(s.copy())
    n = len(episode.jerks)
    out = np.empty((phases.size, 12))
    for i, t in enumerate(phases * episode.duration):
        k = min(int(t // DT), max(n - 1, 0))
        if n == 0:
            out[i] = traj[0]
            continue
        tau, j, x = t - k * DT, episode.jerks[k], traj[k]
        p, v, a = x[:4], x[4:8], x[8:]
        out[i] = np.concatenate([p + v * tau + a * tau**2 / 2 + j * tau**3 / 6, v + a * tau + j * tau**2 / 2,
                                 a + j * tau])
    return out


def driver_record(env_id: str, env_kwargs: dict, seed: int, states_per_problem: int, phases: str = "even",
                  dependent: int = 1, store_paths: bool = True) -> dict:
    """One problem of ``lsd generate --source drivers``: the drivers' episode on the problem the env draws at
    ``seed`` (episode seed = problem seed), as a record of :mod:`lsd.dataset_format` (``solved`` = accepted;
    ``x`` the states at the placed phases of its duration, ``path`` its 10 Hz states) plus ``driver``: the
    parameters, the outcome and who leads at the end."""
    import json
    import time

    from lsd.demonstrations import placed_phases
    from lsd_envs.nontrivial import direct_connection_free
    from lsd_envs.registration import make_env

    t0 = time.perf_counter()
    env = make_env(env_id, **env_kwargs)
    _, info = env.reset(seed=int(seed))
    unwrapped = env.unwrapped
    spec = unwrapped.world
    if not isinstance(spec, LaneChangeSpec):
        raise InvalidInput("env_id", "a lane-change env (the drivers drive lane-change problems)", env_id)
    ep = drive(spec, int(seed))
    phase = placed_phases(int(states_per_problem), phases, int(dependent))
    out = {"seed": int(seed), "solved": bool(ep.accepted), "run_costs": [ep.cost if ep.accepted else math.inf],
           "y": np.asarray(unwrapped.conditioning_vector(), dtype=np.float32),
           "problem_json": json.dumps(unwrapped.problem_dict(), separators=(",", ":")),
           "cost": ep.cost if ep.accepted else math.inf, "path": ep.states if ep.accepted and store_paths else None,
           "x": np.zeros((0, 12), np.float32), "phase": np.zeros(0, np.float32), "spacing": None, "n_invalid": 0,
           "rejected_draws": int(info.get("rejected_draws", 0)), "trivial": direct_connection_free(unwrapped.problem),
           "driver": {"seed": int(seed), "accepted": bool(ep.accepted), "reason": ep.reason,
                      "red_leads": bool(ep.red_leads), "duration": round(float(ep.duration), 6),
                      "cost": float(ep.cost), "params": ep.params}}
    if ep.accepted:
        out["x"] = episode_states_at(ep, phase).astype(np.float32)
        out["phase"] = phase.astype(np.float32)
    out["time_s"] = time.perf_counter() - t0
    return out

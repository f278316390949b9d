"""``RLConfig``: what ``lsd rl train`` trains, validated on construction, with documented defaults.

Hyperparameters start from rl-baselines3-zoo's goal-conditioned settings
(``hyperparams/tqc.yml``: FetchReach/PandaReach — batch 256, γ 0.95, learning
rate 1e-3, HER ``future`` with k = 4; τ 0.05 as for Push) with a smaller network
([128, 128] instead of zoo's [64, 64] for Reach and [512, 512, 512] for Push, a
CPU-sized middle), a 200k replay buffer and 1000 random steps first. PPO (no
HER) uses SB3's defaults with 8 envs × 256 steps per update, [64, 64] and
normalised observations. ``algo_kwargs`` overrides any of them.

With a shaped reward (``reward_type`` ``"dense"`` or ``"geodesic"``) the env's
``shaping_gamma`` defaults to the learner's γ, the value for which potential shaping
leaves the optimal policy unchanged. Hindsight relabelling needs the sparse reward
(a shaped reward's potential belongs to the episode's own goal) and no ``goal_polar``
(it is computed from the goal HER would relabel). ``vec_env="batched"`` steps every env
in one numpy call (:class:`lsd.rl.vector_env.BoxWorldVecEnv`), for the 2-D box worlds only.

Example:
    >>> from lsd.rl.config import RLConfig
    >>> cfg = RLConfig(env_id="lsd/Geometric2D-v0", algo="sac", steps=1000, out="runs/x", her=True)
    >>> cfg.hyperparameters()["gamma"], cfg.env_kwargs["collision"], cfg.obs_keys[-1]
    (0.95, 'stay', 'rays')
    >>> cfg = RLConfig(env_id="lsd/Geometric2D-v0", algo="ppo", env_kwargs={"reward_type": "geodesic", "rays": 64},
    ...                goal_frame=True, frame_stack=4, vec_env="batched", algo_kwargs={"gamma": 0.99})
    >>> cfg.env_kwargs["shaping_gamma"], cfg.obs_keys[-1]
    (0.99, 'goal_polar')
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from lsd.rl.curriculum import Curriculum
from lsd.rl.envs import DEFAULT_ENV_KWARGS, default_obs_keys, make_rl_env
from lsd_envs.registration import ENVS
from planners.core import memory
from planners.core.validation import positive_int, seed_int
from planners.errors import InvalidInput

__all__ = ["ALGOS", "DEFAULTS", "HYPERPARAMETER_RANGES", "RLConfig", "SEED_LIMIT", "SHAPED_REWARDS", "VALIDATION_FIRST_SEED",
           "VEC_ENVS", "check_hyperparameter"]

#: algorithms and the package each comes from
ALGOS = {"sac": "stable_baselines3", "tqc": "sb3_contrib", "ppo": "stable_baselines3"}
#: vector envs: ``dummy`` (SB3's DummyVecEnv over single envs), ``batched`` (one numpy step for all; 2-D box worlds)
VEC_ENVS = ("dummy", "batched")
#: reward types with potential shaping (their ``shaping_gamma`` defaults to the learner's γ; no HER)
SHAPED_REWARDS = ("dense", "geodesic")
#: validation problems during training (evaluation uses 100000+; never these)
VALIDATION_FIRST_SEED = 50_000

_OFF_POLICY = {"learning_rate": 1e-3, "batch_size": 256, "gamma": 0.95, "tau": 0.05, "buffer_size": 200_000,
               "learning_starts": 1000, "net_arch": [128, 128], "n_sampled_goal": 4}
#: per-algorithm defaults (``algo_kwargs`` overrides)
DEFAULTS = {
    "sac": dict(_OFF_POLICY),
    "tqc": dict(_OFF_POLICY),
    "ppo": {"learning_rate": 3e-4, "n_steps": 256, "batch_size": 256, "n_epochs": 10, "gamma": 0.99,
            "gae_lambda": 0.95, "ent_coef": 0.0, "net_arch": [64, 64]},
}
#: seeds of a training run are in [0, 2**32): numpy's legacy seeding (SB3's ``set_random_seed``) takes 32 bits
SEED_LIMIT = 2**32
#: the largest count accepted for a size hyperparameter (buffer and batch sizes, steps, layer widths)
_MAX_COUNT = 2**31 - 1
#: hyperparameters that size what the run allocates (its memory is estimated when one is given)
_SIZE_KEYS = {"buffer_size", "batch_size", "net_arch", "n_steps"}

#: what each key of :data:`DEFAULTS` accepts, in words (checked by :func:`check_hyperparameter`)
HYPERPARAMETER_RANGES = {
    "learning_rate": "a finite number > 0",
    "batch_size": f"an integer in [1, {_MAX_COUNT}] (ppo: [2, {_MAX_COUNT}])",
    "gamma": "a number in (0, 1]",
    "tau": "a number in (0, 1]",
    "buffer_size": f"an integer in [1, {_MAX_COUNT}]",
    "learning_starts": f"an integer in [0, {_MAX_COUNT}]",
    "net_arch": f"a non-empty list of layer widths, integers in [1, {_MAX_COUNT}]",
    "n_sampled_goal": f"an integer in [1, {_MAX_COUNT}]",
    "n_steps": f"an integer in [1, {_MAX_COUNT}]",
    "n_epochs": f"an integer in [1, {_MAX_COUNT}]",
    "gae_lambda": "a number in [0, 1]",
    "ent_coef": "a finite number >= 0",
}


def _is_number(value) -> bool:
    return (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
            and math.isfinite(float(value)))


def _is_count(value, minimum: int) -> bool:
    return (isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
            and minimum <= value <= _MAX_COUNT)


def check_hyperparameter(key: str, value, algo: str):
    """Validate one ``algo_kwargs`` value against :data:`HYPERPARAMETER_RANGES` (bools are not numbers).

    Raises:
        InvalidInput: naming ``algo_kwargs``, the key, its range and the value.
    """
    if key in ("learning_rate", "ent_coef"):
        ok = _is_number(value) and (value > 0 if key == "learning_rate" else value >= 0)
    elif key in ("gamma", "tau"):
        ok = _is_number(value) and 0 < value <= 1
    elif key == "gae_lambda":
        ok = _is_number(value) and 0 <= value <= 1
    elif key == "net_arch":
        ok = isinstance(value, (list, tuple)) and len(value) > 0 and all(_is_count(w, 1) for w in value)
    else:
        ok = _is_count(value, 0 if key == "learning_starts" else 2 if key == "batch_size" and algo == "ppo" else 1)
    if not ok:
        raise InvalidInput("algo_kwargs", f"{key} to be {HYPERPARAMETER_RANGES[key]}", value)


@dataclass
class RLConfig:
    """A training run.

    Attributes:
        env_id: registered env id.
        algo: ``sac``, ``tqc`` (sb3-contrib) or ``ppo``.
        steps: environment steps in all.
        out: the run's folder (checkpoints, learning curve, the policy files).
        her: hindsight relabelling (``HerReplayBuffer``; off-policy algorithms only).
        env_kwargs: the env's keyword arguments (default: sparse reward, ``collision="stay"``, rays).
        obs_keys: observation entries the policy reads (default: :func:`lsd.rl.envs.default_obs_keys`).
        n_envs: parallel envs (``DummyVecEnv``; PPO's default 8).
        seed: the run's seed, in [0, 2**32) (:data:`SEED_LIMIT`).
        device: ``auto``, ``cpu`` or ``cuda``.
        eval_every: steps between validation evaluations and checkpoints.
        eval_episodes: validation problems (seeds 50000, 50001, ...).
        algo_kwargs: hyperparameter overrides (see :data:`DEFAULTS`; each value is checked against
            :data:`HYPERPARAMETER_RANGES`).
        torch_threads: torch threads (default 1).
        goal_frame: add the observation entry ``goal_polar`` (the goal's distance and direction from the
            robot; :class:`wrappers.rl_observations.GoalInRobotFrame`) and read it.
        frame_stack: the policy reads the last ``frame_stack`` values of ``observation``, ``rays`` and
            ``goal_polar`` (:class:`wrappers.rl_observations.StackFrames`; 1: no stacking).
        vec_env: one of :data:`VEC_ENVS`.
        curriculum: a start–goal distance curriculum for training (:mod:`lsd.rl.curriculum`):
            ``{"start": fraction, "steps": n}`` (and optionally ``"max_draws"``), or None (off).
    """

    env_id: str
    algo: str = "sac"
    steps: int = 50_000
    out: str = "runs/rl"
    her: bool = False
    env_kwargs: dict | None = None
    obs_keys: list[str] | None = None
    n_envs: int | None = None
    seed: int = 0
    device: str = "cpu"
    eval_every: int = 5000
    eval_episodes: int = 50
    algo_kwargs: dict = field(default_factory=dict)
    torch_threads: int = 1
    goal_frame: bool = False
    frame_stack: int = 1
    vec_env: str = "dummy"
    curriculum: dict | None = None

    def __post_init__(self) -> None:
        if self.env_id not in ENVS:
            raise InvalidInput("env_id", f"one of {sorted(ENVS)}", self.env_id)
        if self.algo not in ALGOS:
            raise InvalidInput("algo", f"one of {sorted(ALGOS)}", self.algo)
        if self.her and self.algo == "ppo":
            raise InvalidInput("her", "off (HER needs an off-policy algorithm: sac or tqc)", self.her)
        positive_int(self.steps, "steps")
        seed_int(self.seed, "seed", limit=SEED_LIMIT)
        positive_int(self.eval_every, "eval_every")
        positive_int(self.eval_episodes, "eval_episodes")
        positive_int(self.torch_threads, "torch_threads")
        if self.device not in ("auto", "cpu", "cuda"):
            raise InvalidInput("device", "auto, cpu or cuda", self.device)
        if self.device == "cuda":  # stable-baselines3 would fall back to the CPU without a word
            import torch

            if not torch.cuda.is_available():
                raise InvalidInput("device", "a device this machine has (torch.cuda.is_available() is False here; "
                                   "use 'cpu' or 'auto')", self.device)
        if self.env_kwargs is None:
            self.env_kwargs = dict(DEFAULT_ENV_KWARGS)
        if not isinstance(self.env_kwargs, dict):
            raise InvalidInput("env_kwargs", "a dict of keyword arguments", self.env_kwargs)
        reward = self.env_kwargs.get("reward_type", "cost")
        if self.her and reward != "sparse":
            why = ("potential shaping rewards a relabelled goal with the episode's own goal's potential"
                   if reward in SHAPED_REWARDS else "the 'cost' reward makes standing still nearly optimal")
            raise InvalidInput("her", f"off with reward_type {reward!r} (HER needs reward_type 'sparse': {why})",
                               self.her)
        if not isinstance(self.goal_frame, bool):
            raise InvalidInput("goal_frame", "true or false", self.goal_frame)
        if self.her and self.goal_frame:
            raise InvalidInput("her", "off with goal_frame (goal_polar is computed from the episode's goal, "
                               "which HER relabels)", self.her)
        positive_int(self.frame_stack, "frame_stack")
        if self.vec_env not in VEC_ENVS:
            raise InvalidInput("vec_env", f"one of {list(VEC_ENVS)}", self.vec_env)
        if self.vec_env == "batched":
            from lsd.rl.vector_env import is_box_world

            if not is_box_world(self.env_id):
                raise InvalidInput("vec_env", f"'dummy' for {self.env_id} (the batched env steps the 2-D box "
                                   "worlds only: lsd/Geometric2D-v0, -v1, lsd/NarrowGap2D-v0)", self.vec_env)
        if self.curriculum is not None:
            self.curriculum = self.training_curriculum().record()
        self.obs_keys = list(self.obs_keys or default_obs_keys(self.env_id, self.env_kwargs, self.goal_frame))
        if self.n_envs is None:
            self.n_envs = 8 if self.algo == "ppo" else 1
        positive_int(self.n_envs, "n_envs")
        if not isinstance(self.algo_kwargs, dict):
            raise InvalidInput("algo_kwargs", "a dict of hyperparameters", self.algo_kwargs)
        unknown = set(self.algo_kwargs) - set(DEFAULTS[self.algo])
        if unknown:
            raise InvalidInput("algo_kwargs", f"keys of {sorted(DEFAULTS[self.algo])}", sorted(unknown))
        for key, value in self.algo_kwargs.items():
            check_hyperparameter(key, value, self.algo)
        if reward in SHAPED_REWARDS and "shaping_gamma" not in self.env_kwargs:
            self.env_kwargs = {**self.env_kwargs, "shaping_gamma": float(self.hyperparameters()["gamma"])}
        if self.algo == "ppo" and self.hyperparameters()["n_steps"] * self.n_envs < 2:
            raise InvalidInput("algo_kwargs", "n_steps x n_envs >= 2 (PPO normalises the advantages of each "
                               "rollout)", self.algo_kwargs)
        if _SIZE_KEYS & set(self.algo_kwargs):  # the defaults fit; larger buffers, batches or networks may not
            self.check_memory()

    def check_memory(self) -> None:
        """Refuse, before anything is allocated, buffers and networks estimated not to fit in memory.

        Raises:
            MemoryLimitExceeded: naming ``algo_kwargs``, the estimate and the limit.
        """
        env = make_rl_env(self.env_id, self.env_kwargs, self.obs_keys, **self.observation_wrappers())
        try:
            space = env.observation_space
            obs = sum(int(np.prod(space[k].shape)) for k in self.obs_keys if k in space.spaces)
            action = int(np.prod(env.action_space.shape))
        finally:
            env.close()
        memory.check_memory("algo_kwargs", self.algo_kwargs, self.memory_estimate(obs, action))

    def memory_estimate(self, obs_size: int, action_size: int) -> float:
        """Bytes the run's replay (or rollout) buffer, networks and one gradient step need, roughly (float32).

        Args:
            obs_size: floats in one observation (the :attr:`obs_keys` entries).
            action_size: floats in one action.
        """
        hp = self.hyperparameters()
        widths = [int(w) for w in hp["net_arch"]]

        def params(n_in: int, n_out: int) -> int:
            layers = [n_in, *widths, n_out]
            return sum((a + 1) * b for a, b in zip(layers, layers[1:]))

        if self.algo == "ppo":
            rows = int(hp["n_steps"]) * self.n_envs
            buffer = rows * (obs_size + action_size + 6)
            nets = params(obs_size, action_size) + params(obs_size, 1)
            n_nets = 2
        else:
            rows = int(hp["buffer_size"])
            buffer = rows * (2 * obs_size + action_size + 3 + (4 if self.her else 0))
            outputs = 25 if self.algo == "tqc" else 1  # TQC's critics predict 25 quantiles each
            nets = params(obs_size, 2 * action_size) + 4 * params(obs_size + action_size, outputs)  # 2 critics, 2 targets
            n_nets = 5
        # off-policy batches are drawn with replacement, so they can be larger than the buffer
        batch = min(int(hp["batch_size"]), rows) if self.algo == "ppo" else int(hp["batch_size"])
        step = batch * (2 * (2 * obs_size + action_size + 3) + 3 * n_nets * (sum(widths) + obs_size + action_size))
        return 4.0 * (buffer + 4 * nets + step)  # weights, gradients and Adam's two moments

    def training_curriculum(self) -> Curriculum | None:
        """:attr:`curriculum` as a :class:`~lsd.rl.curriculum.Curriculum` (None: off).

        Raises:
            InvalidInput: not a dict of ``start``, ``steps`` and optionally ``max_draws``, or out of range.
        """
        if self.curriculum is None:
            return None
        if isinstance(self.curriculum, Curriculum):
            return self.curriculum
        keys = {"start", "steps", "max_draws"}
        if not isinstance(self.curriculum, dict) or not {"start", "steps"} <= set(self.curriculum) <= keys:
            raise InvalidInput("curriculum", 'a dict {"start": fraction, "steps": n} (optionally "max_draws")',
                               self.curriculum)
        return Curriculum(**self.curriculum)

    def observation_wrappers(self) -> dict:
        """The :func:`lsd.rl.envs.make_rl_env` options that build the observation (``goal_frame``, ``frame_stack``)."""
        return {"goal_frame": self.goal_frame, "frame_stack": int(self.frame_stack)}

    def hyperparameters(self) -> dict:
        """The algorithm's hyperparameters: :data:`DEFAULTS` with ``algo_kwargs`` on top."""
        return {**DEFAULTS[self.algo], **self.algo_kwargs}

    def record(self) -> dict:
        """What defines the run (``run.json``): everything but where and how fast."""
        out = {k: v for k, v in asdict(self).items() if k not in ("out", "device", "torch_threads")}
        for key, default in (("goal_frame", False), ("frame_stack", 1), ("vec_env", "dummy"), ("curriculum", None)):
            if out[key] == default:  # a run made before these options reads the same
                del out[key]
        out["hyperparameters"] = self.hyperparameters()
        return out

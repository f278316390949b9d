"""``RLConfig``: what ``lsd rl train`` trains, validated on construction, with documented defaults.

Hyperparameters start from rl-baselines3-zoo's goal-conditioned settings
(``hyperparams/tqc.yml``: FetchReach/PandaReach — batch 256, γ 0.95, learning
rate 1e-3, HER ``future`` with k = 4; τ 0.05 as for Push) with a smaller network
([128, 128] instead of zoo's [64, 64] for Reach and [512, 512, 512] for Push, a
CPU-sized middle), a 200k replay buffer and 1000 random steps first. PPO (no
HER) uses SB3's defaults with 8 envs × 256 steps per update, [64, 64] and
normalised observations. ``algo_kwargs`` overrides any of them.

Example:
    >>> from lsd.rl.config import RLConfig
    >>> cfg = RLConfig(env_id="lsd/Geometric2D-v0", algo="sac", steps=1000, out="runs/x", her=True)
    >>> cfg.hyperparameters()["gamma"], cfg.env_kwargs["collision"], cfg.obs_keys[-1]
    (0.95, 'stay', 'rays')
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from lsd.rl.envs import DEFAULT_ENV_KWARGS, default_obs_keys
from lsd_envs.registration import ENVS
from planners.core.validation import positive_int
from planners.errors import InvalidInput

__all__ = ["ALGOS", "DEFAULTS", "RLConfig", "VALIDATION_FIRST_SEED"]

#: algorithms and the package each comes from
ALGOS = {"sac": "stable_baselines3", "tqc": "sb3_contrib", "ppo": "stable_baselines3"}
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
        seed: the run's seed.
        device: ``auto``, ``cpu`` or ``cuda``.
        eval_every: steps between validation evaluations and checkpoints.
        eval_episodes: validation problems (seeds 50000, 50001, ...).
        algo_kwargs: hyperparameter overrides (see :data:`DEFAULTS`).
        torch_threads: torch threads (default 1).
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

    def __post_init__(self) -> None:
        if self.env_id not in ENVS:
            raise InvalidInput("env_id", f"one of {sorted(ENVS)}", self.env_id)
        if self.algo not in ALGOS:
            raise InvalidInput("algo", f"one of {sorted(ALGOS)}", self.algo)
        if self.her and self.algo == "ppo":
            raise InvalidInput("her", "off (HER needs an off-policy algorithm: sac or tqc)", self.her)
        positive_int(self.steps, "steps")
        positive_int(self.seed, "seed", minimum=0)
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
        if self.her and self.env_kwargs.get("reward_type", "cost") == "cost":
            raise InvalidInput("env_kwargs", "reward_type 'sparse' or 'dense' with HER (the 'cost' reward "
                               "makes standing still nearly optimal)", self.env_kwargs)
        self.obs_keys = list(self.obs_keys or default_obs_keys(self.env_id, self.env_kwargs))
        if self.n_envs is None:
            self.n_envs = 8 if self.algo == "ppo" else 1
        positive_int(self.n_envs, "n_envs")
        unknown = set(self.algo_kwargs) - set(DEFAULTS[self.algo])
        if unknown:
            raise InvalidInput("algo_kwargs", f"keys of {sorted(DEFAULTS[self.algo])}", sorted(unknown))

    def hyperparameters(self) -> dict:
        """The algorithm's hyperparameters: :data:`DEFAULTS` with ``algo_kwargs`` on top."""
        return {**DEFAULTS[self.algo], **self.algo_kwargs}

    def record(self) -> dict:
        """What defines the run (``run.json``): everything but where and how fast."""
        out = {k: v for k, v in asdict(self).items() if k not in ("out", "device", "torch_threads")}
        out["hyperparameters"] = self.hyperparameters()
        return out

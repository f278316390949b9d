"""RL policy files: ``policy.safetensors`` + ``config.json``, loaded without unpickling.

A policy folder holds

* ``policy.safetensors`` — the deterministic actor's weights as named arrays:
  ``layers.<i>.weight`` (out, in) and ``layers.<i>.bias`` for each hidden layer,
  ``head.weight``/``head.bias`` for the action output, and, when observations
  were normalised in training, ``obs_mean.<key>`` and ``obs_var.<key>``;
* ``config.json`` — ``format`` (``"lsd-rl-policy"``), ``format_version``,
  ``algo`` (sac, tqc or ppo), ``env_id``, ``env_kwargs`` (the RL-ready options the
  policy was trained with), ``obs_keys`` and ``obs_sizes`` (the observation entries
  the actor reads, in the order they are concatenated), ``net_arch``,
  ``activation`` (relu or tanh), ``output`` (``tanh``: SAC/TQC's squashed mean;
  ``clip``: PPO's mean clipped to the action bounds), ``action_low``/``action_high``,
  ``normalization`` (null or ``{"epsilon", "clip_obs"}``), ``observation_wrappers``
  (optional, ``{"goal_frame": bool, "frame_stack": n}``: the observation as
  :func:`lsd.rl.envs.make_rl_env` builds it, rebuilt the same way for rollouts; absent:
  neither), ``max_episode_steps``,
  ``steps``, ``wall_time_s``, ``versions`` and ``tensors`` (the weights file's sha256);
* optionally (``format_version`` 2) ``critic.safetensors`` — a value network of the actor,
  ``critic.layers.<i>.weight``/``.bias`` and ``critic.head.weight``/``.bias``, on the same
  input as the actor, described by ``config.json``'s ``critic`` (``file``, ``sha256``,
  ``net_arch``, ``gamma``, how it was fitted): its output v in [0, 1] is 1 − γ^T for T
  steps to the goal (1: the actor does not reach it), read as steps by
  :meth:`Policy.steps_to_goal` (:mod:`lsd.rl.critic` fits one). Folders of format 1 (no
  critic) load as before.

:func:`load_policy` reads the weights with ``safetensors.numpy`` and rebuilds the
actor as a small numpy MLP (:class:`Policy`); nothing is unpickled, and a
stable-baselines3 ``.zip``, a ``.pkl`` or a ``.pt`` given as a policy is refused
(training checkpoints are pickle-free too: :mod:`lsd.rl.checkpoint`).

Example:
    >>> import tempfile, numpy as np
    >>> from lsd.rl.policy import Policy, load_policy, save_policy
    >>> rng = np.random.default_rng(0)
    >>> weights = {"layers.0.weight": rng.normal(size=(8, 4)), "layers.0.bias": np.zeros(8),
    ...            "head.weight": rng.normal(size=(2, 8)), "head.bias": np.zeros(2)}
    >>> config = {"algo": "sac", "env_id": "lsd/Geometric2D-v0", "env_kwargs": {}, "obs_keys": ["observation",
    ...           "desired_goal"], "obs_sizes": {"observation": 2, "desired_goal": 2}, "net_arch": [8],
    ...           "activation": "relu", "output": "tanh", "action_low": [-1, -1], "action_high": [1, 1]}
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = save_policy(d, weights, config)
    ...     policy = load_policy(d)
    >>> a = policy.act({"observation": np.array([0.1, 0.2]), "desired_goal": np.array([0.9, 0.9])})
    >>> a.shape, bool(np.all(np.abs(a) <= 1))
    ((2,), True)
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from planners.core.files import atomic_write_bytes
from planners.core.validation import parse_json
from planners.errors import InvalidInput, MissingDependency, ModelFileError

__all__ = ["CONFIG_FILE", "CRITIC_FILE", "FORMAT", "POLICY_FILE", "Policy", "load_policy", "save_critic", "save_policy"]

FORMAT = "lsd-rl-policy"
FORMAT_VERSION = 2
#: the format versions :func:`load_policy` reads (1: no critic)
READ_VERSIONS = (1, 2)
POLICY_FILE = "policy.safetensors"
CRITIC_FILE = "critic.safetensors"
CONFIG_FILE = "config.json"
#: suffixes of pickled files (SB3 zips, pickles, torch saves): never loaded as a policy
PICKLE_SUFFIXES = (".zip", ".pkl", ".pickle", ".pt", ".pth")
_REQUIRED = ("algo", "env_id", "obs_keys", "obs_sizes", "net_arch", "activation", "output", "action_low",
             "action_high")


def _safetensors_numpy():
    try:
        from safetensors import numpy as st_numpy
    except ImportError:  # pragma: no cover - safetensors comes with the learn and rl extras
        raise MissingDependency("safetensors", "rl", "RL policy files") from None
    return st_numpy


class Policy:
    """A deterministic actor rebuilt from its weights: an MLP on the concatenated observation entries.

    Args:
        weights: name -> array (see the module docstring).
        config: the policy's ``config.json`` as a dict.
        critic: the critic's arrays (``critic.*``), or None.
    """

    def __init__(self, weights: dict[str, np.ndarray], config: dict, critic: dict[str, np.ndarray] | None = None):
        self.config = dict(config)
        self.algo = config["algo"]
        self.env_id = config["env_id"]
        self.env_kwargs = dict(config.get("env_kwargs") or {})
        self.obs_keys = list(config["obs_keys"])
        self.obs_sizes = {k: int(v) for k, v in config["obs_sizes"].items()}
        self.max_episode_steps = config.get("max_episode_steps")
        wrappers = config.get("observation_wrappers") or {}
        goal_frame, frame_stack = wrappers.get("goal_frame", False), wrappers.get("frame_stack", 1)
        if (not isinstance(wrappers, dict) or set(wrappers) - {"goal_frame", "frame_stack"}
                or not isinstance(goal_frame, bool) or isinstance(frame_stack, bool)
                or not isinstance(frame_stack, int) or frame_stack < 1):
            raise ModelFileError(f"policy: observation_wrappers {wrappers!r:.200} is not "
                                 "{'goal_frame': bool, 'frame_stack': integer >= 1}")
        #: keyword arguments of :func:`lsd.rl.envs.make_rl_env` that rebuild the observation the actor reads
        self.env_options = {"goal_frame": goal_frame, "frame_stack": frame_stack}
        self.layers = []
        for i in range(len(config["net_arch"])):
            self.layers.append((np.asarray(weights[f"layers.{i}.weight"], np.float64),
                                np.asarray(weights[f"layers.{i}.bias"], np.float64)))
        self.head = (np.asarray(weights["head.weight"], np.float64), np.asarray(weights["head.bias"], np.float64))
        self.activation = {"relu": lambda x: np.maximum(x, 0.0), "tanh": np.tanh}[config["activation"]]
        self.output = config["output"]
        self.low = np.asarray(config["action_low"], np.float64)
        self.high = np.asarray(config["action_high"], np.float64)
        norm = config.get("normalization")
        self.norm = None
        if norm:
            self.norm = ({k: np.asarray(weights[f"obs_mean.{k}"], np.float64) for k in self.obs_keys},
                         {k: np.asarray(weights[f"obs_var.{k}"], np.float64) for k in self.obs_keys},
                         float(norm["epsilon"]), float(norm["clip_obs"]))
        width = sum(self.obs_sizes[k] for k in self.obs_keys)
        if (self.layers[0][0] if self.layers else self.head[0]).shape[1] != width:
            raise ModelFileError(f"policy: the first layer takes {self.layers[0][0].shape[1]} inputs; "
                                 f"obs_keys give {width}")
        self.critic = None
        if critic is not None:
            spec = config.get("critic") or {}
            layers = [(np.asarray(critic[f"critic.layers.{i}.weight"], np.float64),
                       np.asarray(critic[f"critic.layers.{i}.bias"], np.float64)) for i in range(len(spec["net_arch"]))]
            head = (np.asarray(critic["critic.head.weight"], np.float64), np.asarray(critic["critic.head.bias"], np.float64))
            if (layers[0][0] if layers else head[0]).shape[1] != width or head[0].shape[0] != 1:
                raise ModelFileError(f"policy: the critic takes {(layers[0][0] if layers else head[0]).shape[1]} "
                                     f"inputs and gives {head[0].shape[0]}; expected {width} and 1")
            self.critic = (layers, head, float(spec["gamma"]))

    def make_env(self, env_id: str | None = None):
        """The env this actor reads (its env options, entries and observation wrappers) for ``env_id``
        (default: the one it was trained on)."""
        from lsd.rl.envs import make_rl_env

        return make_rl_env(env_id or self.env_id, self.env_kwargs, self.obs_keys, **self.env_options)

    @property
    def label(self) -> str:
        """The ``sampler`` column of its evaluation rows: ``rl:<algo>``."""
        return f"rl:{self.algo}"

    def features(self, obs: dict) -> np.ndarray:
        """The actor's input (n, width) from an observation dict of (size,) or (n, size) arrays."""
        parts = []
        for key in self.obs_keys:
            value = np.asarray(obs[key], np.float64).reshape(-1, self.obs_sizes[key])
            if self.norm is not None:
                mean, var, eps, clip = self.norm
                value = np.clip((value - mean[key]) / np.sqrt(var[key] + eps), -clip, clip)
            parts.append(value)
        return np.concatenate(parts, axis=1)

    def act_batch(self, obs: dict) -> np.ndarray:
        """Deterministic actions (n, a) for a batch of observations."""
        x = self.features(obs)
        for w, b in self.layers:
            x = self.activation(x @ w.T + b)
        mean = x @ self.head[0].T + self.head[1]
        if self.output == "tanh":
            return self.low + 0.5 * (np.tanh(mean) + 1.0) * (self.high - self.low)
        return np.clip(mean, self.low, self.high)

    def value_batch(self, obs: dict) -> np.ndarray:
        """The critic's v (n,) in [0, 1] (1 − γ^T for T steps to the goal) for a batch of observations.

        Raises:
            InvalidInput: a policy without a critic.
        """
        if self.critic is None:
            raise InvalidInput("policy", f"a policy with a critic ({CRITIC_FILE}; lsd.rl.critic fits one)",
                               f"{self.env_id} {self.label} without one")
        layers, head, _ = self.critic
        x = self.features(obs)
        for w, b in layers:
            x = np.maximum(x @ w.T + b, 0.0)
        return np.clip(1.0 / (1.0 + np.exp(-(x @ head[0].T + head[1])[:, 0])), 0.0, 1.0)

    def steps_to_goal(self, obs: dict) -> np.ndarray:
        """The critic's estimate (n,) of the steps the actor takes to the goal (inf where v rounds to 1)."""
        v = self.value_batch(obs)
        gamma = self.critic[2]
        with np.errstate(divide="ignore"):
            return np.where(v < 1.0 - 1e-9, np.log1p(-np.minimum(v, 1.0 - 1e-9)) / math.log(gamma), np.inf)

    def start(self, env, seed: int = 0) -> None:
        """Nothing to prepare before a rollout (the actor is a fixed function); controllers plan here."""

    def act(self, obs: dict) -> np.ndarray:
        """The deterministic action (a,) for one observation (SB3's ``predict(obs, deterministic=True)``)."""
        return self.act_batch(obs)[0]

    __call__ = act


def _check_not_pickle(path: Path) -> None:
    if path.suffix.lower() in PICKLE_SUFFIXES:
        raise ModelFileError(f"{path}: a {path.suffix} file is a pickle (stable-baselines3 zips, torch saves): "
                             f"it is never loaded as a policy; give a folder with {POLICY_FILE} and {CONFIG_FILE} "
                             "(`lsd rl train` writes one)")


def load_policy(path) -> Policy:
    """Load the policy in folder ``path`` (or ``path/policy.safetensors``); nothing is unpickled.

    Raises:
        ModelFileError: a pickle (.zip, .pkl, .pt), a missing or corrupt policy, or a weights file
            that is not the one ``config.json`` names.
    """
    path = Path(path)
    _check_not_pickle(path)
    folder = path.parent if path.name in (POLICY_FILE, CONFIG_FILE) else path
    weights_path, config_path = folder / POLICY_FILE, folder / CONFIG_FILE
    if not folder.is_dir() or not weights_path.is_file() or not config_path.is_file():
        raise ModelFileError(f"{folder}: not a policy folder (expected {POLICY_FILE} and {CONFIG_FILE})")
    try:
        config = parse_json(config_path.read_text(encoding="utf-8"), "file")
    except (OSError, UnicodeDecodeError, InvalidInput) as err:
        raise ModelFileError(f"{config_path}: not a readable JSON file ({err})") from None
    if not isinstance(config, dict) or config.get("format") != FORMAT:
        raise ModelFileError(f"{config_path}: not an lsd RL policy (format {FORMAT!r} expected)")
    if config.get("format_version") not in READ_VERSIONS:
        raise ModelFileError(f"{config_path}: format_version {config.get('format_version')!r}; "
                             f"this version reads {list(READ_VERSIONS)}")
    missing = [k for k in _REQUIRED if k not in config]
    if missing:
        raise ModelFileError(f"{config_path}: missing {missing}")
    data = weights_path.read_bytes()
    expected = (config.get("tensors") or {}).get("sha256")
    if expected and hashlib.sha256(data).hexdigest() != expected:
        raise ModelFileError(f"{weights_path}: its sha256 is not the one {CONFIG_FILE} records (another save or damage)")
    st_numpy = _safetensors_numpy()
    try:
        weights = st_numpy.load(data)
    except Exception as err:  # noqa: BLE001 - safetensors raises several types on a damaged file
        raise ModelFileError(f"{weights_path}: not a safetensors file ({type(err).__name__})") from None
    critic = None
    spec = config.get("critic")
    if spec is not None:
        critic_path = folder / CRITIC_FILE
        if not isinstance(spec, dict) or not critic_path.is_file():
            raise ModelFileError(f"{config_path}: names a critic, but {critic_path} is missing")
        critic_data = critic_path.read_bytes()
        if hashlib.sha256(critic_data).hexdigest() != spec.get("sha256"):
            raise ModelFileError(f"{critic_path}: its sha256 is not the one {CONFIG_FILE} records")
        try:
            critic = st_numpy.load(critic_data)
        except Exception as err:  # noqa: BLE001 - safetensors raises several types on a damaged file
            raise ModelFileError(f"{critic_path}: not a safetensors file ({type(err).__name__})") from None
    try:
        return Policy(weights, config, critic)
    except KeyError as err:
        raise ModelFileError(f"{weights_path}: missing tensor or critic entry {err.args[0]!r}") from None


def _finite_or_null(value):
    """``value`` with every NaN or infinity replaced by None (config.json stays strict JSON)."""
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_null(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def save_policy(folder, weights: dict[str, np.ndarray], config: dict) -> Path:
    """Write ``policy.safetensors`` and ``config.json`` into ``folder`` (atomically, weights first).

    Args:
        folder: output folder (created).
        weights: name -> array (float32 on disk).
        config: the policy's description; ``format``, ``format_version`` and ``tensors`` are added.

    Returns:
        The folder.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    st_numpy = _safetensors_numpy()
    data = st_numpy.save({k: np.ascontiguousarray(v, dtype=np.float32) for k, v in sorted(weights.items())})
    full = {"format": FORMAT, "format_version": FORMAT_VERSION, **_finite_or_null(config),
            "tensors": {"file": POLICY_FILE, "sha256": hashlib.sha256(data).hexdigest()}}
    Policy(st_numpy.load(data), full)  # what is written must load
    atomic_write_bytes(folder / POLICY_FILE, data)
    atomic_write_bytes(folder / CONFIG_FILE, (json.dumps(full, indent=2, sort_keys=True, allow_nan=False) + "\n").encode())
    return folder


def save_critic(folder, critic: dict[str, np.ndarray], spec: dict) -> Path:
    """Add a critic to the policy in ``folder``: write ``critic.safetensors`` and record it (``spec`` plus its
    sha256) as ``config.json``'s ``critic``, with ``format_version`` 2; the actor's files are kept.

    Raises:
        ModelFileError: ``folder`` holds no loadable policy, or the critic does not fit its actor.
    """
    folder = Path(folder)
    load_policy(folder)
    st_numpy = _safetensors_numpy()
    data = st_numpy.save({k: np.ascontiguousarray(v, dtype=np.float32) for k, v in sorted(critic.items())})
    config = json.loads((folder / CONFIG_FILE).read_text(encoding="utf-8"))
    config = {**config, "format_version": FORMAT_VERSION,
              "critic": {**_finite_or_null(spec), "file": CRITIC_FILE, "sha256": hashlib.sha256(data).hexdigest()}}
    Policy(st_numpy.load((folder / POLICY_FILE).read_bytes()), config, st_numpy.load(data))  # it must load
    atomic_write_bytes(folder / CRITIC_FILE, data)
    atomic_write_bytes(folder / CONFIG_FILE, (json.dumps(config, indent=2, sort_keys=True, allow_nan=False) + "\n").encode())
    return folder

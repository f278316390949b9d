"""``lsd rl train``: stable-baselines3 on an lsd env, validated on fixed seeds, resumable, exported to safetensors.

The run's folder holds

* ``run.json`` — the run's :meth:`RLConfig.record <lsd.rl.config.RLConfig.record>`;
* ``checkpoints/`` — pickle-free checkpoints (:mod:`lsd.rl.checkpoint`: the model's
  tensors as safetensors, the replay buffer and normalisation statistics as
  ``.npz``, counters, curve rows and the best policy as JSON and policy files);
  nothing of stable-baselines3's pickled ``save``/``load`` is used;
* ``learning_curve.csv`` (``steps, wall_s, success_rate, mean_cost, mean_steps``
  on the validation seeds 50000+) and ``learning_curve.png``;
* ``policy.safetensors`` + ``config.json`` — the policy (:mod:`lsd.rl.policy`) with
  the best validation success so far (later wins ties): what ``lsd evaluate --rl``
  and the shipped policies use.

Training runs in chunks of ``eval_every`` steps; after each, the exported policy
is evaluated (so the curve measures the file that ships), and the curve row,
the best policy so far and the model state are committed as one checkpoint
(Ctrl-C and SIGTERM wait for that commit); the curve, the plot and the policy
files are then written from it. Ctrl-C or SIGTERM saves a checkpoint of the
steps done and exits 130/143; ``--resume`` builds a fresh model from the run's
configuration, loads the last checkpoint into it and rewrites the outputs from it.

Example:
    >>> import tempfile
    >>> from lsd.rl.config import RLConfig
    >>> from lsd.rl.train import train_policy
    >>> with tempfile.TemporaryDirectory() as d:
    ...     cfg = RLConfig(env_id="lsd/Geometric2D-v0", algo="sac", her=True, steps=300, out=d, eval_every=300,
    ...                    eval_episodes=2, algo_kwargs={"learning_starts": 250, "batch_size": 16, "net_arch": [8],
    ...                                                  "buffer_size": 1000})
    ...     summary = train_policy(cfg, progress=False)
    >>> summary["steps"], summary["curve"][-1]["steps"]
    (300, 300)
"""

from __future__ import annotations

import csv
import io
import json
import math
import platform
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from lsd.directory_lock import DirectoryLock
from lsd.jobs import JobInterrupted
from lsd.rl.checkpoint import BEST, BEST_STAGING, LATEST, latest_checkpoint, load_checkpoint, write_checkpoint
from lsd.rl.config import ALGOS, VALIDATION_FIRST_SEED, RLConfig
from lsd.rl.curriculum import CurriculumSchedule, StartGoalCurriculum
from lsd.rl.envs import make_rl_env
from lsd.rl.policy import CONFIG_FILE, POLICY_FILE, Policy, load_policy, save_policy
from lsd.rl.rollout import rollout
from lsd_envs.registration import ENVS
from planners.core.files import atomic_write_bytes, write_json_atomic
from planners.core.validation import parse_json
from planners.errors import InvalidInput, MissingDependency, ModelFileError

__all__ = ["CURVE_COLUMNS", "export_weights", "new_model", "plot_learning_curve", "train_policy", "validate"]

CURVE_COLUMNS = ["steps", "wall_s", "success_rate", "mean_cost", "mean_steps"]


def _algo_class(algo: str):
    try:
        if ALGOS[algo] == "sb3_contrib":
            import sb3_contrib

            return sb3_contrib.TQC
        import stable_baselines3

        return {"sac": stable_baselines3.SAC, "ppo": stable_baselines3.PPO}[algo]
    except ImportError as err:
        raise MissingDependency(getattr(err, "name", None) or ALGOS[algo], "rl", f"lsd rl train --algo {algo}") from None


def _make_vec_env(config: RLConfig, schedule: CurriculumSchedule | None = None):
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    options = config.observation_wrappers()
    if config.vec_env == "batched":
        from lsd.rl.vector_env import make_batched_env

        venv = make_batched_env(config.n_envs, config.env_id, config.env_kwargs, config.obs_keys, **options,
                                curriculum=schedule)
        venv.seed(config.seed)
        return venv

    def factory(i):
        def make():
            env = make_rl_env(config.env_id, config.env_kwargs, config.obs_keys, **options)
            env = Monitor(env if schedule is None else StartGoalCurriculum(env, schedule))
            env.reset(seed=config.seed + i)
            return env
        return make

    return DummyVecEnv([factory(i) for i in range(config.n_envs)])


def new_model(config: RLConfig, schedule: CurriculumSchedule | None = None):
    """A fresh stable-baselines3 model for ``config`` on its vector env: ``(model, vec_normalize or None)``.

    PPO trains on normalised observations and rewards (a ``VecNormalize``, returned
    second so its statistics can be exported and checkpointed); SAC and TQC on the
    raw env, with ``HerReplayBuffer`` when ``config.her``. With ``schedule`` (the run's
    :class:`~lsd.rl.curriculum.CurriculumSchedule`) every env's resets follow it.
    """
    env = _make_vec_env(config, schedule)
    cls = _algo_class(config.algo)
    hp = config.hyperparameters()
    policy_kwargs = {"net_arch": list(hp.pop("net_arch"))}
    kwargs = {"seed": config.seed, "device": config.device, "verbose": 0, "policy_kwargs": policy_kwargs}
    if config.algo == "ppo":
        from stable_baselines3.common.vec_env import VecNormalize

        env = VecNormalize(env, norm_obs=True, norm_reward=True, gamma=hp["gamma"])
        return cls("MultiInputPolicy", env, **hp, **kwargs), env
    k = hp.pop("n_sampled_goal")
    if config.her:
        from stable_baselines3.her import HerReplayBuffer

        kwargs.update(replay_buffer_class=HerReplayBuffer,
                      replay_buffer_kwargs={"n_sampled_goal": k, "goal_selection_strategy": "future"})
    return cls("MultiInputPolicy", env, **hp, **kwargs), None


def export_weights(model, vec_normalize=None) -> tuple[dict, dict]:
    """The deterministic actor of an SB3 SAC/TQC/PPO model as ``(weights, config part)`` for :func:`save_policy`."""
    import torch

    policy = model.policy
    if hasattr(policy, "actor") and hasattr(policy.actor, "mu"):  # SAC, TQC
        hidden, head, output = policy.actor.latent_pi, policy.actor.mu, "tanh"
    else:  # PPO (ActorCriticPolicy)
        hidden, head, output = policy.mlp_extractor.policy_net, policy.action_net, "clip"
    linear = [m for m in hidden if isinstance(m, torch.nn.Linear)]
    acts = {type(m).__name__ for m in hidden if not isinstance(m, torch.nn.Linear)}
    activation = {"ReLU": "relu", "Tanh": "tanh"}[acts.pop()] if acts else "relu"
    weights = {}
    for i, layer in enumerate(linear):
        weights[f"layers.{i}.weight"] = layer.weight.detach().cpu().numpy()
        weights[f"layers.{i}.bias"] = layer.bias.detach().cpu().numpy()
    weights["head.weight"] = head.weight.detach().cpu().numpy()
    weights["head.bias"] = head.bias.detach().cpu().numpy()
    space = model.observation_space
    keys = list(space.spaces)
    part = {"obs_keys": keys, "obs_sizes": {k: int(np.prod(space[k].shape)) for k in keys},
            "net_arch": [int(layer.out_features) for layer in linear], "activation": activation, "output": output,
            "action_low": model.action_space.low.tolist(), "action_high": model.action_space.high.tolist(),
            "normalization": None}
    if vec_normalize is not None and vec_normalize.norm_obs:
        for k in keys:
            weights[f"obs_mean.{k}"] = np.asarray(vec_normalize.obs_rms[k].mean)
            weights[f"obs_var.{k}"] = np.asarray(vec_normalize.obs_rms[k].var)
        part["normalization"] = {"epsilon": float(vec_normalize.epsilon), "clip_obs": float(vec_normalize.clip_obs)}
    return weights, part


def _versions() -> dict:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for name in ("lsd", "stable-baselines3", "sb3-contrib", "torch", "gymnasium", "numpy"):
        try:
            out[name] = md.version("lsd-motion-planning" if name == "lsd" else name)  # lsd: the distribution's name
        except md.PackageNotFoundError:
            pass
    return out


def validate(policy, env_id: str, episodes: int, first_seed: int = VALIDATION_FIRST_SEED) -> dict:
    """Success rate, mean cost (solved) and mean steps of ``policy`` on seeds ``first_seed, first_seed + 1, ...``."""
    env = policy.make_env(env_id) if isinstance(policy, Policy) else make_rl_env(env_id)
    results = [rollout(policy, env, seed=first_seed + i, max_steps=ENVS[env_id].max_episode_steps) for i in range(episodes)]
    costs = [r.cost for r in results if r.success]
    return {"success_rate": float(np.mean([r.success for r in results])),
            "mean_cost": float(np.mean(costs)) if costs else math.nan,
            "mean_steps": float(np.mean([r.steps for r in results]))}


def _write_curve(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=CURVE_COLUMNS)
    writer.writeheader()
    for r in rows:
        writer.writerow({k: r[k] for k in CURVE_COLUMNS})
    atomic_write_bytes(path, buf.getvalue().encode())


def plot_learning_curve(rows: list[dict], out=None, title: str | None = None):
    """Validation success rate against environment steps (a plain Figure, written to ``out`` if given)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.5), dpi=100)
    ax = fig.subplots()
    ax.plot([r["steps"] for r in rows], [r["success_rate"] for r in rows], "-o", ms=3)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("validation success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    if out is not None:
        fig.savefig(out)
    return fig


@contextmanager
def _signals_deferred():
    """SIGINT and SIGTERM wait until the block is done, then arrive as they would have: for writes that go together.

    Python runs signal handlers in the main thread only, so holding them there holds
    them for the process (a thread mask would not: the kernel hands a process's signal
    to any thread that does not block it).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: pending.append(signum)) for s in (signal.SIGINT,
                                                                                             signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if pending:
            handler = previous[pending[0]]
            if callable(handler):
                handler(pending[0], None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(pending[0])


@contextmanager
def _sigterm_raises():
    def handler(signum, frame):
        raise JobInterrupted(signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class _Progress:
    """A tqdm bar over environment steps, as an SB3 callback factory."""

    def __init__(self, total: int, initial: int, enabled: bool, desc: str):
        from tqdm import tqdm

        self.bar = tqdm(total=total, initial=initial, disable=not enabled, desc=desc, unit="step", dynamic_ncols=True)

    def callback(self):
        from stable_baselines3.common.callbacks import BaseCallback

        bar = self.bar

        class _Cb(BaseCallback):
            def _on_step(self) -> bool:
                bar.n = self.model.num_timesteps
                bar.refresh() if bar.n % 200 == 0 else None
                return True

        return _Cb()


def _follow(schedule: CurriculumSchedule):
    """An SB3 callback keeping ``schedule.steps_done`` at the model's step count."""
    from stable_baselines3.common.callbacks import BaseCallback

    class _Cb(BaseCallback):
        def _on_step(self) -> bool:
            schedule.steps_done = int(self.model.num_timesteps)
            return True

    return _Cb()


def train_policy(config: RLConfig, progress: bool = True, resume: bool = False) -> dict:
    """Train (or resume) a policy into ``config.out``; returns ``{"steps", "wall_s", "curve", "best"}``.

    Raises:
        InvalidInput: ``out`` holds another run, or a run without ``resume``.
        MissingDependency: stable-baselines3 (or sb3-contrib for TQC) is not installed.
        JobInterrupted: SIGINT or SIGTERM (a checkpoint of the steps done is kept).
    """
    out = Path(config.out)
    if out.exists() and not out.is_dir():
        raise InvalidInput("out", "a folder", str(out))
    out.mkdir(parents=True, exist_ok=True)
    with DirectoryLock(out, "lsd rl train"):
        return _train(config, out, progress, resume)


def _read_run_record(path: Path):
    try:
        return parse_json(path.read_text(encoding="utf-8"), "file")
    except (OSError, UnicodeDecodeError, InvalidInput) as err:
        raise InvalidInput("out", f"a run folder whose {path.name} is the JSON lsd rl train wrote", type(err).__name__) \
            from None


def _check_curve(rows: list[dict], where: Path) -> list[dict]:
    for row in rows:
        ok = set(CURVE_COLUMNS) <= set(row) and isinstance(row["steps"], int) and not isinstance(row["steps"], bool)
        if not ok or not all(isinstance(row[k], (int, float)) and not isinstance(row[k], bool) for k in CURVE_COLUMNS):
            raise ModelFileError(f"{where}: a curve row {row!r:.200} is not {CURVE_COLUMNS} numbers")
    return [{k: row[k] for k in CURVE_COLUMNS} for row in rows]


def _publish(out: Path, curve: list[dict], best_policy: Path | None, title: str) -> None:
    """The run's outputs from its committed checkpoint: the best policy's files, the curve CSV and plot."""
    if best_policy is not None:
        for name in (POLICY_FILE, CONFIG_FILE):  # weights first: config.json holds their sha256
            atomic_write_bytes(out / name, (best_policy / name).read_bytes())
    _write_curve(out / "learning_curve.csv", curve)
    plot_learning_curve(curve, out / "learning_curve.png", title=title)


def _train(config: RLConfig, out: Path, progress: bool, resume: bool) -> dict:
    import torch

    torch.set_num_threads(config.torch_threads)
    record = json.loads(json.dumps(config.record()))
    run_path, ckpt = out / "run.json", out / "checkpoints"
    if run_path.exists():
        if not resume:
            raise InvalidInput("out", "a fresh folder (it holds a run; pass --resume to go on with it)", str(out))
        previous = _read_run_record(run_path)
        if not isinstance(previous, dict) or {k: v for k, v in previous.items() if k != "steps"} != {
                k: v for k, v in record.items() if k != "steps"}:
            raise InvalidInput("out", f"a folder of the same run (see {run_path})", str(out))
    checkpoint = latest_checkpoint(ckpt) if resume else None  # refuses old pickled checkpoints before any work
    write_json_atomic(run_path, record)
    curriculum = config.training_curriculum()
    schedule = None if curriculum is None else CurriculumSchedule(curriculum)
    model, vec_norm = new_model(config, schedule)
    title = f"{config.env_id} {config.algo}" + ("+HER" if config.her else "")
    curve, best, best_policy = [], None, None
    if checkpoint is not None:
        state = load_checkpoint(checkpoint, model, vec_norm)
        curve, best, best_policy = _check_curve(state.curve, checkpoint), state.best, state.best_policy_folder
        if best is not None and (best not in curve or best_policy is None):
            raise ModelFileError(f"{checkpoint}: its best row is not one of its curve rows, or has no policy files")
        if best_policy is not None:
            load_policy(best_policy)  # what will be published must load
        _publish(out, curve, best_policy, title)  # outputs as the checkpoint has them (a later write may be torn)
    wall0 = curve[-1]["wall_s"] if curve else 0.0
    bar = _Progress(config.steps, model.num_timesteps, progress, f"rl train {config.env_id} {config.algo}")
    t0 = time.perf_counter()

    def validation_due() -> bool:
        n = model.num_timesteps
        return n > 0 and (n % config.eval_every == 0 or n >= config.steps) and (not curve or curve[-1]["steps"] < n)

    committed = (model.num_timesteps, len(curve))

    def commit() -> None:
        nonlocal best_policy, committed
        if committed == (model.num_timesteps, len(curve)) and ckpt.joinpath(LATEST).exists():
            return
        folder = write_checkpoint(ckpt, model, vec_norm, curve, best, best_policy)
        best_policy = folder / BEST if (folder / BEST).is_dir() else None
        committed = (model.num_timesteps, len(curve))
        _publish(out, curve, best_policy, title)

    try:
        with _sigterm_raises():
            while True:
                if validation_due():
                    weights, part = export_weights(model, vec_norm)
                    wall = wall0 + time.perf_counter() - t0
                    meta = {"algo": config.algo, "env_id": config.env_id, "env_kwargs": config.env_kwargs,
                            "max_episode_steps": ENVS[config.env_id].max_episode_steps, "steps": int(model.num_timesteps),
                            "wall_time_s": round(wall, 1), "her": config.her, "seed": config.seed,
                            "hyperparameters": config.hyperparameters(), "versions": _versions(),
                            "observation_wrappers": config.observation_wrappers(), "vec_env": config.vec_env,
                            "selection": f"best validation success on seeds {VALIDATION_FIRST_SEED}+ "
                                         f"({config.eval_episodes} problems) among the evaluations every "
                                         f"{config.eval_every} steps", **part}
                    if config.curriculum is not None:
                        meta["curriculum"] = config.curriculum
                    scores = validate(Policy(weights, meta), config.env_id, config.eval_episodes)
                    row = {"steps": int(model.num_timesteps), "wall_s": round(wall, 1), **scores}
                    with _signals_deferred():  # the row, the best so far and the model state take effect together
                        if best is None or row["success_rate"] >= best["success_rate"]:
                            best, best_policy = row, save_policy(ckpt / BEST_STAGING, weights,
                                                                 {**meta, "validation": scores})
                        curve.append(row)
                        commit()
                if model.num_timesteps >= config.steps:
                    break
                chunk = min(config.eval_every - model.num_timesteps % config.eval_every,
                            config.steps - model.num_timesteps)
                if schedule is not None:  # resets before the first step (a resumed run's too) read the steps done
                    schedule.steps_done = int(model.num_timesteps)
                callbacks = [bar.callback()] if schedule is None else [bar.callback(), _follow(schedule)]
                model.learn(chunk, reset_num_timesteps=False, callback=callbacks, progress_bar=False)
    except KeyboardInterrupt as stop:
        with _signals_deferred():
            commit()
        signum = stop.signum if isinstance(stop, JobInterrupted) else signal.SIGINT
        raise JobInterrupted(signum, f"checkpoint of {model.num_timesteps} steps kept in {ckpt}; run the same "
                             "command with --resume to go on") from None
    finally:
        bar.bar.close()
    return {"steps": int(model.num_timesteps), "wall_s": curve[-1]["wall_s"] if curve else 0.0, "curve": curve,
            "best": best}

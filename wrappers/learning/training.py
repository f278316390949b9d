"""Training the CVAE: Adam on the β-weighted ELBO, resumable checkpoints, logging.

:func:`train_cvae` splits the data (the last ``val_fraction`` of the rows is
held out, without shuffling, as in the reference notebook — order rows by
problem so that held-out rows come from unseen problems), fits the
normalisation on the training rows, and runs ``steps`` Adam steps on batches
drawn with replacement.

Determinism: ``torch.manual_seed(seed)`` fixes the initial weights and the
dropout masks (global torch RNG), and one ``torch.Generator`` seeded with
``seed`` draws batch indices and the reparameterisation noise. Validation uses
its own generator (seed + 1, fresh at each evaluation), so evaluating never
changes the training run.

Checkpoints (with ``out_dir``): every ``checkpoint_every`` steps and at the end,
``checkpoint-<step>.safetensors`` (model tensors as ``model.<name>``, Adam state
as ``optim.<param index>.<key>``) is written, then ``checkpoint.json`` (step,
config, data hash, history, running sums, both RNG states as lists of bytes,
the tensors file's sha256) — each to a temporary file moved into place with
``os.replace``; the JSON is the commit point, older tensor files are removed
after it. With ``resume=True`` a run picks up the latest checkpoint, and on the
CPU ends with the same weights, bit for bit, as an uninterrupted run. The final
model also goes to ``out_dir/model`` (:func:`wrappers.learning.model_io.save_model`).
Nothing is pickled.

Example:
    >>> import numpy as np
    >>> from wrappers.learning.training import TrainConfig, train_cvae
    >>> rng = np.random.default_rng(0)
    >>> y = rng.choice([-1.0, 1.0], size=(200, 1))
    >>> x = 2 * y + 0.3 * rng.normal(size=(200, 2))
    >>> config = TrainConfig(steps=20, batch_size=32, hidden=(16,), log_every=10, lr=1e-3)
    >>> result = train_cvae(x, y, config, progress=False)
    >>> [entry["step"] for entry in result.history], result.model.sample_numpy([1.0], 3, rng=0).shape
    ([10, 20], (3, 2))
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from planners.core import memory
from planners.core.validation import positive_int
from planners.errors import InvalidInput, LsdError, MissingDependency
from wrappers.learning.checkpoints import (
    CHECKPOINT_FILE,
    CHECKPOINT_VERSION,
    read_checkpoint,
    restore_checkpoint,
    write_checkpoint,
)
from wrappers.learning.config import TrainConfig
from wrappers.learning.cvae import CVAE
from wrappers.learning.loss import negative_elbo, objective
from wrappers.learning.model_io import save_model

__all__ = ["TrainConfig", "TrainResult", "TrainingDiverged", "train_cvae", "condition_range", "CHECKPOINT_FILE",
           "CHECKPOINT_VERSION", "TRAIN_EVAL_ROWS"]


class TrainingDiverged(LsdError, ArithmeticError):
    """The training loss became NaN or infinite."""

#: Config fields that may change between an interrupted run and its resumption.
_RESUMABLE_CHANGES = frozenset({"steps", "checkpoint_every", "log_every", "tensorboard_dir", "device", "num_threads",
                                "early_stopping"})
_EVAL_CHUNK = 8192
#: training rows evaluated at each log step, as the held-out ones are (``train_eval_*`` in the history)
TRAIN_EVAL_ROWS = 4096


@dataclass
class TrainResult:
    """What :func:`train_cvae` returns.

    Attributes:
        model: the trained model, in eval mode, on ``config.device``.
        history: one dict per ``log_every`` steps: ``step``, ``train_loss``,
            ``train_recon``, ``train_kl`` (means over those steps) and, with a
            validation split, ``val_loss``, ``val_recon``, ``val_kl`` and
            ``val_nelbo`` (see :func:`wrappers.learning.loss.negative_elbo`), and ``train_eval_loss``,
            ``train_eval_recon``, ``train_eval_kl``: the same measure on a fixed subset of at most
            :data:`TRAIN_EVAL_ROWS` training rows (eval mode, the same fixed noise), so the two curves
            compare like with like.
        final: the validation metrics of the final model (empty without a split).
        final_train: the same on the fixed training subset (``train_eval_loss``, ``_recon``, ``_kl``; empty
            without a split).
        wall_time: seconds spent in this call.
        steps_run: Adam steps taken in this call.
        resumed_from: the checkpoint step this call started from, or None.
        config: the configuration used.
        out_dir: where checkpoints and ``model/`` were written, or None.
        early_stopping: with ``config.early_stopping``: ``patience``, ``best_step`` and ``best_val_loss``
            (the evaluation whose weights the model holds), ``stopped_at`` (the step training stopped at,
            None when it ran every step); None without early stopping.
        condition_range: per-feature ``{"min": [...], "max": [...]}`` of the training rows' conditions.
    """

    model: CVAE
    history: list[dict]
    final: dict
    wall_time: float
    steps_run: int
    resumed_from: int | None
    config: TrainConfig
    out_dir: Path | None = None
    early_stopping: dict | None = None
    condition_range: dict | None = None
    final_train: dict | None = None

    @property
    def steps_per_second(self) -> float:
        """Adam steps per second in this call (0 when none were taken: a rerun of a finished run)."""
        return self.steps_run / self.wall_time if self.steps_run and self.wall_time > 0 else 0.0


def _as_data(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(name, "a numeric array of shape (N, dim)", value) from None
    if arr.ndim != 2:
        raise InvalidInput(name, "an array of shape (N, dim)", f"shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInput(name, "finite values (no NaN or inf)", arr)
    return arr


def _data_hash(x: np.ndarray, y: np.ndarray) -> str:
    h = hashlib.sha256()
    for arr in (x, y):
        h.update(str(arr.shape).encode())
        h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
    return h.hexdigest()


def _summary_writer(logdir: str):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        raise MissingDependency("tensorboard", "tensorboard", "TensorBoard logging (TrainConfig.tensorboard_dir)") from None
    return SummaryWriter(log_dir=logdir)


def _evaluate(model: CVAE, x_val, y_val, config: TrainConfig, weights, device, prefix: str = "val") -> dict:
    """Metrics of rows ``x_val, y_val`` with fixed noise (generator seeded seed + 1), keys ``<prefix>_loss``,
    ``_recon``, ``_kl``, ``_nelbo``."""
    if x_val is None:
        return {}
    was_training = model.training
    model.eval()
    gen = torch.Generator().manual_seed(config.seed + 1)
    n = x_val.shape[0]
    recon_sum = kl_sum = 0.0
    with torch.no_grad():
        for start in range(0, n, _EVAL_CHUNK):
            xb, yb = x_val[start : start + _EVAL_CHUNK], y_val[start : start + _EVAL_CHUNK]
            eps = torch.randn((xb.shape[0], config.latent_dim), generator=gen)
            recon, kl = model.loss_terms(xb.to(device), yb.to(device), eps.to(device), weights)
            recon_sum += float(recon.double().sum())
            kl_sum += float(kl.double().sum())
    model.train(was_training)
    recon, kl = recon_sum / n, kl_sum / n
    loss = recon + config.beta * kl
    return {
        f"{prefix}_loss": loss,
        f"{prefix}_recon": recon,
        f"{prefix}_kl": kl,
        f"{prefix}_nelbo": negative_elbo(loss, model, config.beta, config.recon_weights),
    }


def _metrics(model: CVAE, held, fit, config: TrainConfig, weights, device) -> dict:
    """The held-out metrics (``val_*``) and the same on the fixed training subset (``train_eval_*``, no NELBO)."""
    out = _evaluate(model, *held, config, weights, device)
    train = _evaluate(model, *fit, config, weights, device, prefix="train_eval")
    train.pop("train_eval_nelbo", None)
    return {**out, **train}


def condition_range(y: np.ndarray) -> dict:
    """Per-feature ``{"min": [...], "max": [...]}`` of conditions ``y`` (rows, y_dim), as JSON lists.

    Example:
        >>> import numpy as np
        >>> condition_range(np.array([[0.0, 5.0], [2.0, 1.0]]))
        {'min': [0.0, 1.0], 'max': [2.0, 5.0]}
    """
    y = np.asarray(y, dtype=np.float64)
    return {"min": y.min(axis=0).tolist(), "max": y.max(axis=0).tolist()}


class _EarlyStopping:
    """The best held-out loss seen, its step and weights, and how many evaluations since it."""

    def __init__(self, patience: int, state: dict | None = None, best: dict | None = None):
        self.patience = patience
        state = state or {}
        self.best_loss = state.get("best_val_loss", math.inf)
        self.best_loss = math.inf if self.best_loss is None else float(self.best_loss)
        self.best_step = state.get("best_step")
        self.since = int(state.get("evaluations_since_best", 0))
        self.stopped_at = state.get("stopped_at")
        self.best = best  # {name: tensor} of the best weights (CPU copies)

    def update(self, step: int, val_loss: float, model: CVAE) -> bool:
        """Record an evaluation; True when training should stop."""
        if val_loss < self.best_loss:
            self.best_loss, self.best_step, self.since = val_loss, step, 0
            self.best = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
        else:
            self.since += 1
        if self.since >= self.patience:
            self.stopped_at = step
        return self.stopped_at is not None

    def record(self) -> dict:
        return {"patience": self.patience, "best_step": self.best_step,
                "best_val_loss": self.best_loss if math.isfinite(self.best_loss) else None,
                "evaluations_since_best": self.since, "stopped_at": self.stopped_at}


def _check_compatible(record: dict, config: TrainConfig, data_sha: str, path: Path, n_val: int | None = None) -> None:
    saved = record["config"]
    now = config.record()
    now.update({key: None for key in saved if key not in now})  # the set encoder's fields, where this run has none
    for key, value in now.items():
        if key in _RESUMABLE_CHANGES:
            continue
        if saved.get(key) != value:
            raise InvalidInput(
                f"config.{key}",
                f"{saved.get(key)!r} as in the checkpoint {path} (or delete that checkpoint folder to start afresh)",
                value,
            )
    if record["data_sha256"] != data_sha:
        raise InvalidInput(
            "x, y",
            f"the data the checkpoint {path} was trained on (sha256 {record['data_sha256'][:16]}...)",
            f"data with sha256 {data_sha[:16]}...",
        )
    if n_val is not None and record.get("n_val") is not None and record["n_val"] != n_val:
        raise InvalidInput("n_val", f"{record['n_val']} held-out rows as in the checkpoint {path}", n_val)
    if record["step"] > config.steps:
        raise InvalidInput("config.steps", f"at least the checkpoint's step {record['step']} ({path})", config.steps)


# ----------------------------------------------------------------- training
def train_cvae(
    x: Any,
    y: Any,
    config: TrainConfig,
    out_dir: str | os.PathLike | None = None,
    progress: bool = True,
    resume: bool = True,
    metadata: dict | None = None,
    n_val: int | None = None,
    model_dir: str | os.PathLike | None = None,
) -> TrainResult:
    """Train a :class:`wrappers.learning.cvae.CVAE` on states ``x`` given conditions ``y``.

    Args:
        x: states, shape (N, x_dim).
        y: conditions, shape (N, y_dim), row ``i`` belonging to ``x[i]``.
        config: the run's :class:`TrainConfig`.
        out_dir: folder for checkpoints and the final model (``out_dir/model``);
            None = keep nothing on disk.
        progress: show a tqdm bar with the running loss.
        resume: continue from a checkpoint in ``out_dir`` if there is one (the
            config may differ only in ``steps``, ``checkpoint_every``,
            ``log_every``, ``tensorboard_dir``, ``device``, ``num_threads``; the
            data must be the same). A damaged checkpoint raises
            :class:`planners.errors.ModelFileError` rather than starting over.
        metadata: extra JSON facts for the saved model (``env_id``,
            ``data_manifest_hash``, ...); the training config is added.
        n_val: hold out exactly the last ``n_val`` rows instead of the last ``config.val_fraction``
            of them (a caller that ordered its rows so that whole problems are held out).
        model_dir: where the final model is written (default ``out_dir/model``; needs ``out_dir``).

    Returns:
        A :class:`TrainResult`.

    Note:
        Sets the global torch seed (``torch.manual_seed(config.seed)``) and, on
        resumption, the global torch RNG state.
    """
    if not isinstance(config, TrainConfig):
        raise InvalidInput("config", "a TrainConfig", type(config).__name__)
    previous = torch.get_num_threads()
    if config.num_threads is not None:
        torch.set_num_threads(config.num_threads)
    try:
        return _train(x, y, config, out_dir, progress, resume, metadata, n_val, model_dir)
    except (MemoryError, RuntimeError) as err:
        if not _out_of_memory(err):
            raise
        raise InvalidInput("batch_size", f"a batch size whose training fits in memory (training ran out of memory: "
                           f"{_allocation_text(err)}; a smaller batch size or narrower hidden layers need less)",
                           config.batch_size) from None
    finally:
        if config.num_threads is not None:
            torch.set_num_threads(previous)


def _out_of_memory(err: BaseException) -> bool:
    """Whether ``err`` is an allocation failure: ``MemoryError`` (numpy's included), torch's ``OutOfMemoryError``
    or the ``RuntimeError`` of torch's CPU allocator."""
    if isinstance(err, MemoryError) or isinstance(err, getattr(torch, "OutOfMemoryError", MemoryError)):
        return True
    text = str(err)
    return isinstance(err, RuntimeError) and ("can't allocate memory" in text or "out of memory" in text)


def _allocation_text(err: BaseException) -> str:
    """A one-line account of an allocation failure: the size asked for where the message gives it."""
    match = re.search(r"tried to allocate (\d+) bytes", str(err))
    if match:
        return f"an allocation of {memory.format_bytes(int(match.group(1)))} failed"
    text = " ".join(str(err).split()) or type(err).__name__
    return text if len(text) <= 160 else text[:157] + "..."


def _train(x, y, config: TrainConfig, out_dir, progress: bool, resume: bool, metadata,
           n_val: int | None = None, model_dir=None) -> TrainResult:
    t0 = time.perf_counter()
    x = _as_data(x, "x")
    y = _as_data(y, "y")
    if x.shape[0] != y.shape[0]:
        raise InvalidInput("y", f"{x.shape[0]} rows, one per row of x", f"shape {y.shape}")
    n_total, x_dim = x.shape
    y_dim = y.shape[1]
    if config.recon_weights is not None and len(config.recon_weights) != x_dim:
        raise InvalidInput("config.recon_weights", f"{x_dim} weights (one per dimension of x)", config.recon_weights)
    if n_val is None:
        n_val = int(math.floor(n_total * config.val_fraction))
    else:
        n_val = positive_int(n_val, "n_val", minimum=0)
    n_train = n_total - n_val
    if n_train < 1:
        raise InvalidInput("x", "at least one training row after the validation split", f"{n_total} rows")
    device = torch.device(config.device)
    data_sha = _data_hash(x, y)

    torch.manual_seed(config.seed)
    model = CVAE(
        x_dim, y_dim, config.latent_dim, config.hidden, config.dropout,
        grid_shape=config.grid_shape, grid_channels=config.grid_channels, grid_features=config.grid_features,
        set_shape=config.set_shape, set_hidden=config.set_hidden, set_features=config.set_features,
    )
    memory.check_memory("batch_size", config.batch_size,
                        config.memory_estimate(x_dim, y_dim, model.cond_dim, n_total)[1])
    model.fit_normalization(x[:n_train], y[:n_train])
    model.to(device)
    model.train()
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    gen = torch.Generator().manual_seed(config.seed)
    weights = None
    if config.recon_weights is not None:
        weights = torch.tensor(config.recon_weights, dtype=torch.float32, device=device)

    x_tr = torch.from_numpy(x[:n_train].astype(np.float32)).to(device)
    y_tr = torch.from_numpy(y[:n_train].astype(np.float32)).to(device)
    x_val = torch.from_numpy(x[n_train:].astype(np.float32)) if n_val else None
    y_val = torch.from_numpy(y[n_train:].astype(np.float32)) if n_val else None

    if config.early_stopping is not None and not n_val:
        raise InvalidInput("early_stopping", "held-out rows to stop on (n_val > 0 or val_fraction > 0)",
                           config.early_stopping)
    fit_rows = np.linspace(0, n_train - 1, min(n_train, TRAIN_EVAL_ROWS)).round().astype(np.int64)
    held = (x_val, y_val)
    pick = torch.from_numpy(fit_rows).to(device)
    fit = (x_tr[pick].cpu(), y_tr[pick].cpu()) if n_val else (None, None)
    stopper = _EarlyStopping(config.early_stopping) if config.early_stopping is not None else None
    step, history, sums = 0, [], [0.0, 0.0, 0.0, 0]
    resumed_from = None
    out_path = Path(out_dir) if out_dir is not None else None
    if out_path is not None:
        out_path.mkdir(parents=True, exist_ok=True)
        found = read_checkpoint(out_path) if resume else None
        if found is not None:
            record, tensors = found
            ckpt = out_path / CHECKPOINT_FILE
            _check_compatible(record, config, data_sha, ckpt, n_val)
            restore_checkpoint(record, tensors, model, optimizer, gen, ckpt)
            step, history, sums = int(record["step"]), list(record["history"]), list(record["sums"])
            resumed_from = step
            if stopper is not None:
                best = {k[len("best."):]: v for k, v in tensors.items() if k.startswith("best.")}
                stopper = _EarlyStopping(config.early_stopping, record.get("early_stopping"), best or None)

    writer = _summary_writer(config.tensorboard_dir) if config.tensorboard_dir is not None else None
    meta = {"config": config.record(), "data_sha256": data_sha, "n_train": n_train, "n_val": n_val}

    def checkpoint() -> None:
        extra = {}
        if stopper is not None:
            extra = {"early_stopping": stopper.record()}
        best = {f"best.{k}": v for k, v in stopper.best.items()} if stopper is not None and stopper.best else None
        write_checkpoint(out_path, step, model, optimizer, gen, {**meta, **extra, "history": history, "sums": sums},
                         extra_tensors=best)

    start_step = step
    bar = tqdm(total=config.steps, initial=step, desc="train cvae", unit="step", disable=not progress)
    try:
        while step < config.steps and (stopper is None or stopper.stopped_at is None):
            idx = torch.randint(n_train, (config.batch_size,), generator=gen)
            eps = torch.randn((config.batch_size, config.latent_dim), generator=gen)
            idx_d = idx.to(device)
            recon, kl = model.loss_terms(x_tr[idx_d], y_tr[idx_d], eps.to(device), weights)
            loss = objective(recon, kl, config.beta)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            step += 1
            value = float(loss.detach())
            if not math.isfinite(value):
                raise TrainingDiverged(f"training diverged: the loss became {value} at step {step} (lr {config.lr}, "
                                       f"beta {config.beta}); lower the learning rate and start afresh (delete "
                                       f"{out_path if out_path is not None else 'the checkpoint folder'})")
            sums[0] += value
            sums[1] += float(recon.detach().mean())
            sums[2] += float(kl.detach().mean())
            sums[3] += 1
            bar.update(1)
            if step % config.log_every == 0:
                count = sums[3]
                entry = {"step": step, "train_loss": sums[0] / count, "train_recon": sums[1] / count,
                         "train_kl": sums[2] / count}
                entry.update(_metrics(model, held, fit, config, weights, device))
                history.append(entry)
                if stopper is not None:
                    stopper.update(step, entry["val_loss"], model)
                sums = [0.0, 0.0, 0.0, 0]
                postfix = {"loss": f"{entry['train_loss']:.4g}"}
                if "val_loss" in entry:
                    postfix["val"] = f"{entry['val_loss']:.4g}"
                bar.set_postfix(postfix, refresh=False)
                if writer is not None:
                    for key, value in entry.items():
                        if key != "step" and math.isfinite(value):
                            writer.add_scalar(f"cvae/{key}", value, step)
            elif step % 100 == 0 and sums[3]:
                bar.set_postfix({"loss": f"{sums[0] / sums[3]:.4g}"}, refresh=False)
            if out_path is not None and config.checkpoint_every and step % config.checkpoint_every == 0:
                checkpoint()
        if out_path is not None and step != resumed_from:
            if not (config.checkpoint_every and step % config.checkpoint_every == 0):
                checkpoint()
    finally:
        bar.close()
        if writer is not None:
            writer.close()

    model.eval()
    stopping = None
    if stopper is not None:
        if stopper.best is not None:  # the best held-out evaluation's weights
            model.load_state_dict({k: v.to(device) for k, v in stopper.best.items()}, strict=True)
        stopping = {k: v for k, v in stopper.record().items() if k != "evaluations_since_best"}
    ranges = condition_range(y[:n_train])
    model.condition_range = (np.asarray(ranges["min"]), np.asarray(ranges["max"]))
    model.condition = (metadata or {}).get("condition")
    final = _metrics(model, held, fit, config, weights, device)
    final_train = {k: final.pop(k) for k in list(final) if k.startswith("train_eval_")}
    result = TrainResult(model=model, history=history, final=final, wall_time=time.perf_counter() - t0,
                         steps_run=step - start_step, resumed_from=resumed_from, config=config, out_dir=out_path,
                         early_stopping=stopping, condition_range=ranges, final_train=final_train)
    if out_path is not None:  # the one save of the final model, with everything known about its training
        clean = {k: (v if math.isfinite(v) else None) for k, v in final.items()}
        info = {**(metadata or {}), "train_config": config.record(), "train_data_sha256": data_sha,
                "train_steps": step, "final": clean, "final_train": final_train, "condition_range": ranges,
                "training": {"wall_time_s": result.wall_time, "steps": config.steps, "steps_run": result.steps_run,
                             "steps_per_second": result.steps_per_second, "final": clean}}
        if stopping is not None:
            info["early_stopping"] = stopping
        save_model(model, Path(model_dir) if model_dir is not None else out_path / "model", info)
    return result

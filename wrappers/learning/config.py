"""The configuration of a CVAE training run: :class:`TrainConfig`, validated on construction.

Everything that defines a run is one flat, JSON-friendly dataclass: its
:meth:`~TrainConfig.record` is what checkpoints and model files store, and
:meth:`~TrainConfig.from_dict` reads it back. Memory estimates refuse a network
or a batch that cannot fit before anything is allocated.

Example:
    >>> from wrappers.learning.config import TrainConfig
    >>> config = TrainConfig(steps=100, hidden=(32, 32))
    >>> config.record()["hidden"], TrainConfig.from_dict(config.record()) == config
    ([32, 32], True)
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import torch

from planners.core import memory
from planners.core.validation import positive, positive_int
from planners.errors import InvalidInput
from wrappers.learning.layers import cvae_parameters, int_tuple
from wrappers.learning.loss import DEFAULT_BETA

__all__ = ["TrainConfig"]


@dataclass
class TrainConfig:
    """Everything that defines a training run (flat, JSON-friendly).

    Args:
        steps: Adam steps in total (the reference ran 500k).
        batch_size: rows per step (drawn with replacement).
        lr: Adam learning rate.
        beta: weight of the KL term (see :data:`wrappers.learning.cvae.DEFAULT_BETA`).
        recon_weights: per-dimension reconstruction weights, length ``x_dim``
            (e.g. :data:`wrappers.learning.cvae.REFERENCE_RECON_WEIGHTS`); None = ones.
        latent_dim: dimension of ``z``.
        hidden: hidden layer widths of encoder and decoder.
        dropout: dropout probability while training.
        seed: seed of weights, batches, noise and dropout.
        val_fraction: fraction of rows (the last ones) held out, in [0, 1).
        checkpoint_every: steps between checkpoints (needs ``out_dir``); None = only at the end.
        log_every: steps between history entries (train loss averaged over them, validation metrics).
        tensorboard_dir: write TensorBoard scalars here (needs the ``tensorboard`` package).
        device: torch device, e.g. ``"cpu"`` or ``"cuda"``.
        grid_shape: occupancy-grid shape of the last entries of ``y`` to encode
            with a small CNN (see :class:`wrappers.learning.cvae.CVAE`); None = plain MLP.
        grid_channels: convolution channels of the grid encoder.
        grid_features: number of grid features.
        set_shape: ``(K, F)`` of a padded set at the end of ``y`` (K slots of F values, the last of each a
            mask) to encode with a DeepSets encoder (see :class:`wrappers.learning.cvae.CVAE`); None = no set.
        set_hidden: hidden widths of the set encoder's per-element MLP.
        set_features: number of set features.
        num_threads: torch intra-op threads during training (restored after);
            None = leave torch's setting. One thread is often as fast for small
            models and far steadier on a busy machine. Bit-for-bit resumption
            assumes the same thread count.
        early_stopping: patience, in logged evaluations: stop once the held-out loss has not improved
            on its best for this many evaluations in a row, and keep the best evaluation's weights
            (needs held-out rows); None = run every step and keep the last weights.

    Example:
        >>> TrainConfig(steps=10, hidden=[32, 32]).hidden
        (32, 32)
        >>> TrainConfig(steps=0)
        Traceback (most recent call last):
        ...
        planners.errors.InvalidInput: steps: expected an integer >= 1, got 0
    """

    steps: int = 500_000
    batch_size: int = 256
    lr: float = 1e-4
    beta: float = DEFAULT_BETA
    recon_weights: tuple[float, ...] | None = None
    latent_dim: int = 3
    hidden: tuple[int, ...] = (512, 512)
    dropout: float = 0.0
    seed: int = 0
    val_fraction: float = 0.2
    checkpoint_every: int | None = 10_000
    log_every: int = 1_000
    tensorboard_dir: str | None = None
    device: str = "cpu"
    grid_shape: tuple[int, ...] | None = None
    grid_channels: tuple[int, ...] = (8, 16)
    grid_features: int = 32
    set_shape: tuple[int, ...] | None = None
    set_hidden: tuple[int, ...] = (64, 64)
    set_features: int = 32
    num_threads: int | None = None
    early_stopping: int | None = None

    def memory_estimate(self, x_dim: int = 1, y_dim: int = 0, cond_dim: int = 0, rows: int = 0) -> tuple[float, float]:
        """Estimated bytes of training: ``(weights, peak)``.

        ``weights``: float32 weights with their gradients and Adam's two moments. ``peak`` adds each step's
        activations and their gradients (two networks, pre- and post-activation), the batch's gathered and
        normalised inputs (``x_dim + y_dim`` values a row, four copies, and the networks' ``cond_dim``-wide
        conditions, two) and a float32 copy of the ``rows`` data rows. The defaults give the estimate from the
        architecture alone (before any data).
        """
        weights = 16.0 * cvae_parameters(x_dim, cond_dim, self.latent_dim, self.hidden)
        activations = 4.0 * 4 * 2 * self.batch_size * (sum(self.hidden) + 2 * self.latent_dim + 2)
        inputs = 4.0 * self.batch_size * (4 * (x_dim + y_dim) + 2 * cond_dim)
        return weights, weights + activations + inputs + 4.0 * rows * (x_dim + y_dim)

    def _check_memory(self) -> None:
        """Refuse widths or a batch size whose training cannot fit, from the architecture alone (before any data)."""
        weights, peak = self.memory_estimate()
        memory.check_memory("hidden", list(self.hidden), weights)
        memory.check_memory("batch_size", self.batch_size, peak)

    def __post_init__(self) -> None:
        self.steps = positive_int(self.steps, "steps")
        self.batch_size = positive_int(self.batch_size, "batch_size")
        self.lr = positive(self.lr, "lr")
        self.beta = positive(self.beta, "beta", allow_zero=True)
        if self.recon_weights is not None:
            try:
                weights = tuple(float(w) for w in self.recon_weights)
            except (TypeError, ValueError):
                raise InvalidInput("recon_weights", "a sequence of numbers >= 0 or None", self.recon_weights) from None
            if not weights or not all(math.isfinite(w) and w >= 0 for w in weights):
                raise InvalidInput("recon_weights", "a non-empty sequence of finite numbers >= 0", self.recon_weights)
            self.recon_weights = weights
        self.latent_dim = positive_int(self.latent_dim, "latent_dim")
        self.hidden = int_tuple(self.hidden, "hidden")
        self._check_memory()
        dropout = positive(self.dropout, "dropout", allow_zero=True)
        if dropout >= 1:
            raise InvalidInput("dropout", "a probability in [0, 1)", self.dropout)
        self.dropout = dropout
        self.seed = positive_int(self.seed, "seed", minimum=0)
        if self.seed >= 2**63:
            raise InvalidInput("seed", "an integer in [0, 2**63) (torch's seed range)", self.seed)
        val = positive(self.val_fraction, "val_fraction", allow_zero=True)
        if val >= 1:
            raise InvalidInput("val_fraction", "a fraction in [0, 1)", self.val_fraction)
        self.val_fraction = val
        if self.checkpoint_every is not None:
            self.checkpoint_every = positive_int(self.checkpoint_every, "checkpoint_every")
        self.log_every = positive_int(self.log_every, "log_every")
        if self.tensorboard_dir is not None:
            self.tensorboard_dir = os.fspath(self.tensorboard_dir)
        try:
            dev = torch.device(self.device)
        except (RuntimeError, TypeError):
            raise InvalidInput("device", "a torch device such as 'cpu' or 'cuda'", self.device) from None
        if dev.type == "cuda" and not torch.cuda.is_available():
            raise InvalidInput("device", "a device this machine has (torch.cuda.is_available() is False here; "
                               "use 'cpu')", self.device)
        self.device = str(self.device)
        if self.grid_shape is not None:
            self.grid_shape = int_tuple(self.grid_shape, "grid_shape")
        self.grid_channels = int_tuple(self.grid_channels, "grid_channels")
        self.grid_features = positive_int(self.grid_features, "grid_features")
        if self.set_shape is not None:
            self.set_shape = int_tuple(self.set_shape, "set_shape")
            if self.grid_shape is not None:
                raise InvalidInput("set_shape", "None with a grid_shape (one encoder of the condition's tail)",
                                   self.set_shape)
        self.set_hidden = int_tuple(self.set_hidden, "set_hidden")
        self.set_features = positive_int(self.set_features, "set_features")
        if self.num_threads is not None:
            self.num_threads = positive_int(self.num_threads, "num_threads")
        if self.early_stopping is not None:
            self.early_stopping = positive_int(self.early_stopping, "early_stopping")
            if self.val_fraction == 0:
                raise InvalidInput("early_stopping", "no patience (None) when nothing is held out (val_fraction 0)",
                                   self.early_stopping)

    def record(self) -> dict:
        """JSON-friendly dictionary (tuples as lists); the set encoder's fields only where there is a set."""
        out = dataclasses.asdict(self)
        if self.set_shape is None:
            for key in ("set_shape", "set_hidden", "set_features"):
                del out[key]
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}

    @classmethod
    def from_dict(cls, data: dict) -> TrainConfig:
        """Inverse of :meth:`record`; unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise InvalidInput("TrainConfig", f"only the fields {sorted(names)}", f"unknown keys {unknown}")
        return cls(**data)

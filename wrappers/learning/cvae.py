"""The conditional variational autoencoder that learns where to sample (paper Sec. 4).

The model learns ``p(x | y)``: ``x`` is a state on a (near-)optimal trajectory,
``y`` encodes the planning problem (initial state, goal, occupancy grid, ...).
Training maximises a β-weighted ELBO; planning draws ``z ~ N(0, I)`` and maps
it through the decoder.

Architecture (the authors' public narrow-passage notebook)::

    encoder q(z | x, y):  [x, c(y)] -> 512 ReLU -> 512 ReLU -> (mu, log sigma^2)
    decoder p(x | z, y):  [z, c(y)] -> 512 ReLU -> 512 ReLU -> x

``c(y)`` is ``y`` itself, or, with ``grid_shape`` set, ``y`` whose trailing
occupancy-grid entries are replaced by the features of a small convolutional
network (shared by encoder and decoder), or, with ``set_shape`` set, ``y`` whose
trailing entries are a padded set (the obstacles' boxes, say) replaced by the
features of a DeepSets encoder (:class:`~wrappers.learning.layers.SetEncoder`,
shared likewise).

Units and normalisation: ``x`` and ``y`` are standardised with a mean and std
computed from training data (:meth:`CVAE.fit_normalization`); the statistics are
buffers, so they are saved with the weights. Every public method takes and
returns *raw* (de-normalised) values; only :meth:`CVAE.loss_terms` reports its
reconstruction error in normalised units.

Loss: per sample, ``recon = mean_d w_d (x̂_d - x_d)^2`` (normalised units, per
dimension weights ``w``) and ``kl = KL(q(z|x,y) || N(0, I))`` in nats; the
objective is ``mean(recon + beta * kl)``. The notebook adds
``1e-4 * 2 * sum(exp(logvar) + mu^2 - 1 - logvar)`` to a weighted MSE; since
the standard KL is ``0.5 * sum(...)``, that is ``4e-4 * KL``, hence
:data:`DEFAULT_BETA` = 4e-4. (The notebook trains on raw states; states in
[0, 1]^3 x [-1, 1]^3 have std of order 0.3-0.6, so its MSE is ~2-10x smaller
than ours in standardised units and the same β weighs the KL somewhat less
here. The paper tuned β per problem in [1e-4, 1e-2].)

Read as a Gaussian decoder ``p(x|z,y) = N(f(z,y), diag(sigma^2 / w))`` with
``sigma^2 = beta * D / 2`` (D = x_dim), the objective is ``beta`` times the
negative ELBO up to a constant; :func:`wrappers.learning.loss.negative_elbo` turns a loss into that
negative ELBO in nats (raw units of x).

Dependent sample sets (paper Sec. 5.2): ``x`` may hold ``k`` consecutive
trajectory states concatenated, ``x_dim = k * d``; the model is unchanged.
``wrappers.learning.dependent`` builds such rows from trajectories and splits drawn
rows back into ``k`` states each.

Example:
    >>> import numpy as np, torch
    >>> from wrappers.learning.cvae import CVAE
    >>> _ = torch.manual_seed(0)
    >>> model = CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(16, 16))
    >>> x = np.random.default_rng(0).normal(size=(100, 2))
    >>> y = np.ones((100, 1))
    >>> model.fit_normalization(x, y)
    >>> model.sample_numpy([1.0], n=5, rng=0).shape
    (5, 2)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from planners.core import memory
from planners.core.validation import RngLike, as_generator, as_states, positive_int
from planners.errors import InvalidInput, MissingDependency

try:
    import torch
    from torch import nn
except ImportError:  # pragma: no cover - exercised only without torch
    raise MissingDependency("torch", "learn", "wrappers.learning.cvae (the conditional VAE)") from None

from wrappers.learning.decoder import ConditionedDecoder, decode_parts
from wrappers.learning.layers import GridEncoder, SetEncoder, cvae_parameters, int_tuple, mlp
from wrappers.learning.loss import DEFAULT_BETA

__all__ = [
    "CVAE",
    "ConditionedDecoder",
    "GridEncoder",
    "SetEncoder",
    "DEFAULT_BETA",
    "REFERENCE_RECON_WEIGHTS",
    "STD_FLOOR",
]

#: The notebook's reconstruction weights for (x, y, z, ẋ, ẏ, ż): velocities count half.
REFERENCE_RECON_WEIGHTS = (1.0, 1.0, 1.0, 0.5, 0.5, 0.5)
#: A column whose training std is at most this is treated as constant (std := 1).
STD_FLOOR = 1e-6


class CVAE(nn.Module):
    """Conditional VAE over states ``x`` given problem encodings ``y``.

    Args:
        x_dim: dimension of a sample ``x`` (``k * d`` for dependent sets of ``k`` states).
        y_dim: dimension of the condition ``y``.
        latent_dim: dimension of ``z`` (3 in the reference).
        hidden: widths of the hidden layers of both encoder and decoder.
        dropout: dropout probability after each hidden layer while training
            (0 = none, as the reference effectively has).
        grid_shape: if given, the last ``prod(grid_shape)`` entries of ``y`` are
            an occupancy grid of this shape, encoded by a :class:`GridEncoder`
            whose features replace them. Those entries are not standardised.
        grid_channels: convolution channels of the grid encoder.
        grid_features: number of grid features.
        set_shape: if given, ``(K, F)``: the last ``K * F`` entries of ``y`` are a padded set of ``K``
            elements of ``F`` values, the last of each its mask (1 present, 0 padding), encoded by a
            :class:`SetEncoder` whose features replace them (not with ``grid_shape``). Their values are
            standardised per feature with statistics shared by every slot (over the present elements),
            so the encoding stays permutation-invariant; the masks are not standardised.
        set_hidden: hidden widths of the set encoder's per-element MLP.
        set_features: number of set features.

    Attributes:
        x_mean, x_std, y_mean, y_std: normalisation buffers (float32), set by
            :meth:`fit_normalization`; identity until then.

    Example:
        >>> import torch
        >>> _ = torch.manual_seed(0)
        >>> model = CVAE(x_dim=3, y_dim=4, latent_dim=2, hidden=(8,))
        >>> x, y = torch.randn(5, 3), torch.randn(5, 4)
        >>> recon, kl = model.loss_terms(x, y, eps=torch.zeros(5, 2))
        >>> recon.shape, kl.shape
        (torch.Size([5]), torch.Size([5]))
        >>> model.sample(torch.zeros(4), n=7, generator=torch.Generator().manual_seed(0)).shape
        torch.Size([7, 3])
    """

    def __init__(
        self,
        x_dim: int,
        y_dim: int,
        latent_dim: int = 3,
        hidden: Sequence[int] = (512, 512),
        dropout: float = 0.0,
        grid_shape: Sequence[int] | None = None,
        grid_channels: Sequence[int] = (8, 16),
        grid_features: int = 32,
        set_shape: Sequence[int] | None = None,
        set_hidden: Sequence[int] = (64, 64),
        set_features: int = 32,
    ):
        super().__init__()
        self.x_dim = positive_int(x_dim, "x_dim")
        self.y_dim = positive_int(y_dim, "y_dim", minimum=0)
        self.latent_dim = positive_int(latent_dim, "latent_dim")
        self.hidden = int_tuple(hidden, "hidden")
        try:
            self.dropout = float(dropout)
        except (TypeError, ValueError):
            raise InvalidInput("dropout", "a probability in [0, 1)", dropout) from None
        if not 0.0 <= self.dropout < 1.0:
            raise InvalidInput("dropout", "a probability in [0, 1)", dropout)
        self.grid_channels = int_tuple(grid_channels, "grid_channels")
        self.grid_features = positive_int(grid_features, "grid_features")
        if grid_shape is None:
            self.grid_shape = None
            self.grid_size = 0
            self.grid_encoder = None
            cond_dim = self.y_dim
        else:
            self.grid_shape = int_tuple(grid_shape, "grid_shape")
            self.grid_size = math.prod(self.grid_shape)
            if self.grid_size > self.y_dim:
                raise InvalidInput(
                    "grid_shape", f"a grid of at most y_dim = {self.y_dim} cells", grid_shape
                )
            self.grid_encoder = GridEncoder(self.grid_shape, self.grid_channels, self.grid_features)
            cond_dim = self.y_dim - self.grid_size + self.grid_features
        self.set_hidden = int_tuple(set_hidden, "set_hidden")
        self.set_features = positive_int(set_features, "set_features")
        self.set_shape, self.set_size, self.set_encoder = None, 0, None
        if set_shape is not None:
            if grid_shape is not None:
                raise InvalidInput("set_shape", "None with a grid_shape (one encoder of the condition's tail)",
                                   set_shape)
            self.set_encoder = SetEncoder(set_shape, self.set_hidden, self.set_features)
            self.set_shape = self.set_encoder.set_shape
            self.set_size = math.prod(self.set_shape)
            if self.set_size > self.y_dim:
                raise InvalidInput("set_shape", f"a set of at most y_dim = {self.y_dim} values", set_shape)
            cond_dim = self.y_dim - self.set_size + self.set_features
        self.cond_dim = cond_dim
        # refuse an architecture that cannot fit before allocating it (float32 weights, and a loaded copy)
        memory.check_memory("hidden", list(self.hidden),
                            8.0 * cvae_parameters(self.x_dim, cond_dim, self.latent_dim, self.hidden))
        self.encoder = mlp(self.x_dim + cond_dim, self.hidden, 2 * self.latent_dim, self.dropout)
        self.decoder = mlp(self.latent_dim + cond_dim, self.hidden, self.x_dim, self.dropout)
        self.register_buffer("x_mean", torch.zeros(self.x_dim))
        self.register_buffer("x_std", torch.ones(self.x_dim))
        self.register_buffer("y_mean", torch.zeros(self.y_dim))
        self.register_buffer("y_std", torch.ones(self.y_dim))
        #: per-feature (min, max) of the training conditions, arrays (y_dim,), where the training recorded them
        #: (:func:`wrappers.learning.model_io.load_model` sets it from ``config.json``); None otherwise
        self.condition_range: tuple | None = None
        #: how the condition is built from a problem (:mod:`wrappers.obstacle_sets`): None for the env's conditioning
        #: vector, or the record of ``metadata.condition`` (``{"kind": "boxes", ...}``) that training and loading set
        self.condition: dict | None = None

    # ------------------------------------------------------------------ config
    def get_config(self) -> dict:
        """The constructor arguments, as JSON-friendly values (rebuild with :meth:`from_config`)."""
        return {
            "x_dim": self.x_dim,
            "y_dim": self.y_dim,
            "latent_dim": self.latent_dim,
            "hidden": list(self.hidden),
            "dropout": self.dropout,
            "grid_shape": None if self.grid_shape is None else list(self.grid_shape),
            "grid_channels": list(self.grid_channels),
            "grid_features": self.grid_features,
            **({} if self.set_shape is None else {"set_shape": list(self.set_shape), "set_hidden": list(self.set_hidden),
                                                  "set_features": self.set_features}),
        }

    @classmethod
    def from_config(cls, config: dict) -> CVAE:
        """Build an (untrained) model from :meth:`get_config`'s dictionary."""
        if not isinstance(config, dict):
            raise InvalidInput("config", "a dict of CVAE constructor arguments", config)
        known = {"x_dim", "y_dim", "latent_dim", "hidden", "dropout", "grid_shape", "grid_channels", "grid_features",
                 "set_shape", "set_hidden", "set_features"}
        unknown = sorted(set(config) - known)
        if unknown:
            raise InvalidInput("config", f"only the keys {sorted(known)}", f"unknown keys {unknown}")
        for key in ("x_dim", "y_dim"):
            if key not in config:
                raise InvalidInput("config", f"a '{key}' entry", config)
        return cls(**config)

    # ----------------------------------------------------------- normalisation
    def fit_normalization(self, x: Any, y: Any) -> None:
        """Set the normalisation buffers from training data.

        Columns with std ≤ :data:`STD_FLOOR` (e.g. a grid cell that is always
        free) get std 1, so they map to ``y - mean`` and never divide by ~0.
        Grid entries (with ``grid_shape``) keep mean 0 and std 1; set entries (with ``set_shape``)
        share one mean and std per feature over the present elements of every slot, masks keep 0 and 1.

        Args:
            x: training states, shape (N, x_dim).
            y: training conditions, shape (N, y_dim).
        """
        x = as_states(x, self.x_dim, "x")
        y = as_states(y, self.y_dim, "y")
        if x.shape[0] == 0:
            raise InvalidInput("x", "at least one row to compute the normalisation from", "0 rows")
        x_mean, x_std = _mean_std(x)
        y_mean, y_std = _mean_std(y)
        if self.grid_size:
            y_mean[-self.grid_size :] = 0.0
            y_std[-self.grid_size :] = 1.0
        if self.set_size:
            y_mean[-self.set_size :], y_std[-self.set_size :] = self._set_statistics(y[:, -self.set_size :])
        with torch.no_grad():
            for name, value in (("x_mean", x_mean), ("x_std", x_std), ("y_mean", y_mean), ("y_std", y_std)):
                buf = self.get_buffer(name)
                buf.copy_(torch.as_tensor(value, dtype=buf.dtype))

    def _set_statistics(self, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The set entries' mean and std (K * F,): one per feature over the present elements, tiled over the
        slots; the masks' 0 and 1."""
        k, f = self.set_shape
        elements = flat.reshape(-1, k, f)
        present = elements[elements[..., -1] > 0.5][:, :-1]
        mean, std = _mean_std(present) if present.shape[0] else (np.zeros(f - 1), np.ones(f - 1))
        return np.tile(np.r_[mean, 0.0], k), np.tile(np.r_[std, 1.0], k)

    # ---------------------------------------------------------------- networks
    def _cond(self, y: torch.Tensor) -> torch.Tensor:
        """Network input for raw conditions ``y`` (n, y_dim) -> (n, cond_dim)."""
        y_n = (y - self.y_mean) / self.y_std
        if self.set_encoder is not None:
            s = self.set_size
            return torch.cat([y_n[:, : self.y_dim - s], self.set_encoder(y_n[:, self.y_dim - s :])], dim=1)
        if self.grid_encoder is None:
            return y_n
        g = self.grid_size
        return torch.cat([y_n[:, : self.y_dim - g], self.grid_encoder(y_n[:, self.y_dim - g :])], dim=1)

    def encode(self, x: torch.Tensor, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Posterior parameters for raw ``x`` (n, x_dim) and ``y`` (n, y_dim).

        Returns:
            ``(mu, logvar)``, each of shape (n, latent_dim).
        """
        x_n = (x - self.x_mean) / self.x_std
        out = self.encoder(torch.cat([x_n, self._cond(y)], dim=1))
        return out[:, : self.latent_dim], out[:, self.latent_dim :]

    def forward(self, x: torch.Tensor, y: torch.Tensor, eps: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Autoencode: ``(x_hat, x_n, mu, logvar)``, ``x_hat`` and ``x_n`` in normalised units.

        Args:
            x: raw states, (n, x_dim).
            y: raw conditions, (n, y_dim).
            eps: standard normal noise for the reparameterisation, (n, latent_dim).
        """
        x_n = (x - self.x_mean) / self.x_std
        c = self._cond(y)
        out = self.encoder(torch.cat([x_n, c], dim=1))
        mu, logvar = out[:, : self.latent_dim], out[:, self.latent_dim :]
        z = mu + torch.exp(0.5 * logvar) * eps
        x_hat = self.decoder(torch.cat([z, c], dim=1))
        return x_hat, x_n, mu, logvar

    def loss_terms(
        self,
        x: torch.Tensor,
        y: torch.Tensor,
        eps: torch.Tensor,
        recon_weights: torch.Tensor | Sequence[float] | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-sample reconstruction error and KL divergence.

        Args:
            x: raw states, (n, x_dim).
            y: raw conditions, (n, y_dim).
            eps: reparameterisation noise, (n, latent_dim).
            recon_weights: per-dimension weights, (x_dim,); None = all ones.

        Returns:
            ``(recon, kl)``, each (n,): ``recon = mean_d w_d (x̂_d - x_d)^2`` in
            normalised units and ``kl = KL(q(z|x,y) || N(0, I))`` in nats.
            Combine them with :func:`objective`.
        """
        x_hat, x_n, mu, logvar = self(x, y, eps)
        sq = (x_hat - x_n) ** 2
        if recon_weights is not None:
            sq = sq * torch.as_tensor(recon_weights, dtype=sq.dtype, device=sq.device)
        recon = sq.mean(dim=1)
        kl = 0.5 * (torch.exp(logvar) + mu**2 - 1.0 - logvar).sum(dim=1)
        return recon, kl

    # ---------------------------------------------------------------- sampling
    @torch.no_grad()
    def _decode_batch(self, z: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """Raw decoder output for latent ``z`` (n, L) and network conditions ``cond``.

        ``cond`` is (1, cond_dim) (one condition for all rows: its part of the
        first layer is computed once) or (n, cond_dim). No dropout, ever.
        """
        return decode_parts(self._decoder_parts(cond), z, self.x_dim)

    @torch.no_grad()
    def _decoder_parts(self, cond: torch.Tensor) -> tuple:
        """The decoder's layers with ``cond``'s share of the first one computed and the
        de-normalisation folded into the last: ``(c_part, w_z_t, middle, w_last_t, b_last)``."""
        linears = [m for m in self.decoder if isinstance(m, nn.Linear)]
        first, middle, last = linears[0], linears[1:-1], linears[-1]
        w_z, w_c = first.weight[:, : self.latent_dim], first.weight[:, self.latent_dim :]
        c_part = torch.addmm(first.bias, cond, w_c.T)  # (1 or n, h)
        w_last = last.weight * self.x_std[:, None]
        b_last = last.bias * self.x_std + self.x_mean
        return c_part, w_z.T, [(layer.bias, layer.weight.T) for layer in middle], w_last.T, b_last

    def conditioned(self, y: Any) -> ConditionedDecoder:
        """The decoder for one condition, its share of the first layer computed once.

        For many draws on one problem (a planner's sampler): each draw then costs only the
        latent part of the network. Draws equal :meth:`sample_numpy`'s for the same ``rng``.
        The decoder is a snapshot: weights changed later (more training) do not reach it; ask again.

        Example:
            >>> import numpy as np
            >>> model = CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(4,))
            >>> d = model.conditioned([0.5])
            >>> bool((d.sample_numpy(5, rng=3) == model.sample_numpy([0.5], n=5, rng=3)).all())
            True
        """
        return ConditionedDecoder(self, y)

    def _ref(self) -> torch.Tensor:
        """A buffer whose device and dtype inputs are converted to."""
        return self.x_mean

    def _prepare_y(self, y: Any) -> tuple[torch.Tensor, bool]:
        """Validate conditions: ``((1 or m, y_dim) tensor, is_single)`` for (y_dim,) or (m, y_dim)."""
        ref = self._ref()
        if isinstance(y, torch.Tensor):
            y_t = y.detach().to(device=ref.device, dtype=ref.dtype)
        else:
            try:
                y_np = np.asarray(y, dtype=np.float32)
            except (TypeError, ValueError):
                raise InvalidInput("y", f"a numeric array of shape ({self.y_dim},) or (n, {self.y_dim})", y) from None
            y_t = torch.from_numpy(y_np).to(ref.device)
        if y_t.ndim == 1 and y_t.shape[0] == self.y_dim:
            y_t, single = y_t[None, :], True
        elif y_t.ndim == 2 and y_t.shape[1] == self.y_dim:
            single = False
        else:
            raise InvalidInput("y", f"an array of shape ({self.y_dim},) or (n, {self.y_dim})", f"shape {tuple(y_t.shape)}")
        if not torch.isfinite(y_t).all():
            raise InvalidInput("y", "finite values (no NaN or inf)", y_t.cpu().numpy())
        return y_t, single

    def _rows(self, y_t: torch.Tensor, single: bool, n: int | None) -> int:
        """Number of samples: ``n`` (default 1) for one condition, else the rows of ``y``."""
        if single:
            return 1 if n is None else positive_int(n, "n", minimum=0)
        if n is not None and positive_int(n, "n", minimum=0) != y_t.shape[0]:
            raise InvalidInput("n", f"None or the number of condition rows ({y_t.shape[0]})", n)
        return y_t.shape[0]

    def decode(self, z: Any, y: Any) -> Any:
        """Map latent points to states (raw units), without gradients or dropout.

        Args:
            z: latent points, (n, latent_dim), numpy array or torch tensor.
            y: one condition (y_dim,) shared by all rows, or one per row (n, y_dim).

        Returns:
            States of shape (n, x_dim): a float64 numpy array when ``z`` is numpy
            (or a list), otherwise a float32 tensor on the model's device.

        Example:
            >>> import numpy as np
            >>> model = CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(4,))
            >>> model.decode(np.zeros((3, 2)), [0.5]).dtype
            dtype('float64')
        """
        as_numpy = not isinstance(z, torch.Tensor)
        ref = self._ref()
        if as_numpy:
            try:
                z_t = torch.from_numpy(np.asarray(z, dtype=np.float32)).to(ref.device)
            except (TypeError, ValueError):
                raise InvalidInput("z", f"a numeric array of shape (n, {self.latent_dim})", z) from None
        else:
            z_t = z.detach().to(device=ref.device, dtype=ref.dtype)
        if z_t.ndim != 2 or z_t.shape[1] != self.latent_dim:
            raise InvalidInput("z", f"an array of shape (n, {self.latent_dim})", f"shape {tuple(z_t.shape)}")
        y_t, single = self._prepare_y(y)
        if not single and y_t.shape[0] != z_t.shape[0]:
            raise InvalidInput("y", f"one condition or {z_t.shape[0]} (one per row of z)", f"{y_t.shape[0]} rows")
        with torch.no_grad():
            out = self._decode_batch(z_t, self._cond(y_t))
        return out.cpu().numpy().astype(np.float64) if as_numpy else out

    def sample(self, y: Any, n: int | None = None, generator: torch.Generator | None = None) -> torch.Tensor:
        """Draw states from ``p(x | y)`` with torch randomness.

        Args:
            y: one condition (y_dim,) (then ``n`` samples of it; n defaults to 1)
                or one condition per sample (n, y_dim).
            n: number of samples.
            generator: torch generator for ``z`` (on the model's device); None
                uses the global torch RNG.

        Returns:
            A float32 tensor (n, x_dim) on the model's device, raw units.
        """
        y_t, single = self._prepare_y(y)
        n = self._rows(y_t, single, n)
        ref = self._ref()
        z = torch.randn((n, self.latent_dim), generator=generator, dtype=ref.dtype, device=ref.device)
        with torch.no_grad():
            return self._decode_batch(z, self._cond(y_t))

    def sample_numpy(self, y: Any, n: int | None = None, rng: RngLike = None) -> np.ndarray:
        """Draw states from ``p(x | y)`` with numpy randomness: the planners' fast path.

        ``z`` is drawn as float32 from ``rng``; the condition's share of the first
        decoder layer is computed once, rows are decoded in chunks under
        ``torch.inference_mode``.

        Args:
            y: one condition (y_dim,) (then ``n`` samples of it; n defaults to 1)
                or one condition per sample (n, y_dim).
            n: number of samples (must equal the rows of a 2-D ``y`` if given).
            rng: a ``numpy.random.Generator``, a seed or None.

        Returns:
            A float64 array (n, x_dim), raw units.

        Example:
            >>> model = CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(4,))
            >>> a = model.sample_numpy([0.0], n=3, rng=1)
            >>> bool((a == model.sample_numpy([0.0], n=3, rng=1)).all()), a.shape, a.dtype
            (True, (3, 2), dtype('float64'))
        """
        gen = as_generator(rng)
        with torch.inference_mode():
            y_t, single = self._prepare_y(y)
            n = self._rows(y_t, single, n)
            z = gen.standard_normal((n, self.latent_dim), dtype=np.float32)
            z_t = torch.from_numpy(z).to(self._ref().device)
            out = self._decode_batch(z_t, self._cond(y_t))
            return out.cpu().numpy().astype(np.float64)


def _mean_std(arr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = arr.mean(axis=0)
    std = arr.std(axis=0)
    std = np.where(std > STD_FLOOR, std, 1.0)
    return mean, std

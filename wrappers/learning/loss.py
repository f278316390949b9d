"""The CVAE's training objective and its reading as a negative ELBO (see :mod:`wrappers.learning.cvae`).

Example:
    >>> import torch
    >>> from wrappers.learning.loss import objective
    >>> float(objective(torch.tensor([1.0, 3.0]), torch.tensor([10.0, 10.0]), beta=0.1))
    3.0
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planners.errors import MissingDependency

try:
    import torch
except ImportError:  # pragma: no cover - exercised only without torch
    raise MissingDependency("torch", "learn", "wrappers.learning.loss") from None

__all__ = ["DEFAULT_BETA", "negative_elbo", "objective"]

#: β of the reference notebook: its ``1e-4 * 2 * Σ(...)`` is 4e-4 × the standard KL.
DEFAULT_BETA = 4e-4


def objective(recon: torch.Tensor, kl: torch.Tensor, beta: float = DEFAULT_BETA) -> torch.Tensor:
    """The training loss ``mean(recon + beta * kl)`` from :meth:`CVAE.loss_terms`."""
    return (recon + beta * kl).mean()


def negative_elbo(loss: float, model, beta: float, recon_weights: Sequence[float] | None = None) -> float:
    """Negative ELBO in nats per sample (raw units of x) that a loss value stands for.

    With decoder ``p(x|z,y) = N(f(z,y), diag(sigma^2 / w))`` in normalised units and
    ``sigma^2 = beta * D / 2``, ``-ELBO = loss / beta + 1/2 Σ_d log(2π sigma^2 / w_d)
    + Σ_d log x_std_d``.

    Args:
        loss: a value of :func:`objective` (a mean over samples).
        model: the model (for ``x_dim`` and ``x_std``).
        beta: the β the loss was computed with (> 0).
        recon_weights: the weights it was computed with (all > 0); None = ones.

    Returns:
        The negative ELBO, or NaN when β or a weight is 0 (no such reading).
    """
    d = model.x_dim
    w = np.ones(d) if recon_weights is None else np.asarray(recon_weights, dtype=np.float64)
    if beta <= 0 or np.any(w <= 0):
        return float("nan")
    sigma2 = beta * d / 2.0
    const = 0.5 * float(np.sum(np.log(2.0 * np.pi * sigma2 / w)))
    log_std = float(torch.log(model.x_std.double()).sum())
    return float(loss) / beta + const + log_std

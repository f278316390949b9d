"""Building blocks of the CVAE: MLPs, the occupancy-grid encoder, the obstacle-set encoder, and validation of
integer tuples.

Example:
    >>> import torch
    >>> from wrappers.learning.layers import GridEncoder, SetEncoder, mlp
    >>> mlp(4, (8, 8), 2, dropout=0.0)(torch.zeros(3, 4)).shape
    torch.Size([3, 2])
    >>> GridEncoder((11, 11))(torch.zeros(5, 121)).shape
    torch.Size([5, 32])
    >>> SetEncoder((20, 5))(torch.ones(5, 100)).shape
    torch.Size([5, 32])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from planners.core.validation import positive_int
from planners.errors import InvalidInput, MissingDependency

try:
    import torch
    from torch import nn
except ImportError:  # pragma: no cover - exercised only without torch
    raise MissingDependency("torch", "learn", "wrappers.learning.layers") from None

__all__ = ["GridEncoder", "SetEncoder", "cvae_parameters", "int_tuple", "mlp", "mlp_parameters"]


def int_tuple(value: Any, name: str, minimum: int = 1, allow_empty: bool = False) -> tuple[int, ...]:
    """``value`` (an integer or a sequence of them, each >= ``minimum``) as a tuple; else :class:`InvalidInput`."""
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        value = (value,)
    try:
        items = tuple(value)
    except TypeError:
        raise InvalidInput(name, f"a sequence of integers >= {minimum}", value) from None
    if not items and not allow_empty:
        raise InvalidInput(name, f"a non-empty sequence of integers >= {minimum}", value)
    out = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, (int, np.integer)) or item < minimum:
            raise InvalidInput(name, f"a sequence of integers >= {minimum}", value)
        out.append(int(item))
    return tuple(out)


def mlp(n_in: int, hidden: tuple[int, ...], n_out: int, dropout: float) -> nn.Sequential:
    """Linear + ReLU (+ dropout) per hidden width, then a linear output layer."""
    layers: list[nn.Module] = []
    width = n_in
    for h in hidden:
        layers += [nn.Linear(width, h), nn.ReLU()]
        if dropout > 0:
            layers.append(nn.Dropout(dropout))
        width = h
    layers.append(nn.Linear(width, n_out))
    return nn.Sequential(*layers)


class GridEncoder(nn.Module):
    """Small convolutional encoder of a flattened occupancy grid.

    Each layer is a 3-wide convolution with stride 2 and padding 1 followed by a
    ReLU (so an 11 × 11 grid shrinks to 6 × 6, then 3 × 3), then a linear layer
    with ReLU gives ``features`` outputs.

    Args:
        grid_shape: the grid's shape, 1-, 2- or 3-D, e.g. ``(11, 11)``; the
            flattened grid is C-ordered (the last axis varies fastest).
        channels: output channels of each convolution.
        features: number of output features.

    Example:
        >>> import torch
        >>> enc = GridEncoder((11, 11), channels=(4, 8), features=5)
        >>> enc(torch.ones(3, 121)).shape
        torch.Size([3, 5])
    """

    def __init__(self, grid_shape: Sequence[int], channels: Sequence[int] = (8, 16), features: int = 32):
        super().__init__()
        self.grid_shape = int_tuple(grid_shape, "grid_shape")
        if len(self.grid_shape) not in (1, 2, 3):
            raise InvalidInput("grid_shape", "a 1-, 2- or 3-D shape", grid_shape)
        self.channels = int_tuple(channels, "grid_channels")
        self.features = positive_int(features, "grid_features")
        conv = {1: nn.Conv1d, 2: nn.Conv2d, 3: nn.Conv3d}[len(self.grid_shape)]
        layers: list[nn.Module] = []
        c_in, size = 1, list(self.grid_shape)
        for c_out in self.channels:
            layers += [conv(c_in, c_out, kernel_size=3, stride=2, padding=1), nn.ReLU()]
            c_in, size = c_out, [(s - 1) // 2 + 1 for s in size]
        self.conv = nn.Sequential(*layers)
        self.proj = nn.Sequential(nn.Linear(c_in * math.prod(size), self.features), nn.ReLU())

    def forward(self, grid: torch.Tensor) -> torch.Tensor:
        """Features of flattened grids, shape (n, prod(grid_shape)) -> (n, features)."""
        h = self.conv(grid.reshape(grid.shape[0], 1, *self.grid_shape))
        return self.proj(h.flatten(1))


class SetEncoder(nn.Module):
    """DeepSets encoder of a padded set, flattened: permutation-invariant, blind to its padding.

    The input holds ``K`` elements of ``F`` values each (C-ordered, element by element); the last value of
    an element is its mask, 1 for an element and 0 for padding. Each element's first ``F - 1`` values go
    through the same MLP (``hidden`` widths, ReLU, then ``features`` outputs with ReLU); the masked mean and
    the masked sum of those over the present elements, side by side, go through a linear layer with ReLU
    to ``features`` outputs. Reordering the elements, or adding padded ones (whatever their values),
    leaves the output unchanged (up to float rounding of the sums).

    Args:
        set_shape: ``(K, F)``: slots and values per slot (the mask included, so ``F >= 2``).
        hidden: hidden widths of the per-element MLP.
        features: number of output features.

    Example:
        >>> import torch
        >>> enc = SetEncoder((3, 3), hidden=(8,), features=4)
        >>> a = torch.tensor([[0.1, 0.2, 1.0, 0.5, 0.6, 1.0, 9.0, 9.0, 0.0]])   # two elements, one padded slot
        >>> b = torch.tensor([[0.5, 0.6, 1.0, 0.0, 0.0, 0.0, 0.1, 0.2, 1.0]])   # the same set, reordered
        >>> bool(torch.allclose(enc(a), enc(b)))
        True
    """

    def __init__(self, set_shape: Sequence[int], hidden: Sequence[int] = (64, 64), features: int = 32):
        super().__init__()
        self.set_shape = int_tuple(set_shape, "set_shape")
        if len(self.set_shape) != 2 or self.set_shape[1] < 2:
            raise InvalidInput("set_shape", "(K, F): K slots of F >= 2 values each, the last a mask", set_shape)
        self.hidden = int_tuple(hidden, "set_hidden")
        self.features = positive_int(features, "set_features")
        self.element = nn.Sequential(mlp(self.set_shape[1] - 1, self.hidden, self.features, 0.0), nn.ReLU())
        self.pool = nn.Sequential(nn.Linear(2 * self.features, self.features), nn.ReLU())

    def forward(self, flat: torch.Tensor) -> torch.Tensor:
        """Features of flattened padded sets, shape (n, K * F) -> (n, features)."""
        elements = flat.reshape(flat.shape[0], -1, self.set_shape[1])
        present = (elements[..., -1:] > 0.5).to(flat.dtype)  # (n, K, 1)
        h = self.element(elements[..., :-1])
        h = torch.where(present > 0, h, torch.zeros_like(h))  # padded slots count for nothing, whatever they hold
        total = h.sum(dim=1)
        mean = total / present.sum(dim=1).clamp(min=1.0)
        return self.pool(torch.cat([mean, total], dim=1))


def mlp_parameters(n_in: int, hidden: Sequence[int], n_out: int) -> int:
    """Weights and biases of :func:`mlp` ``n_in -> hidden... -> n_out``.

    Example:
        >>> from wrappers.learning.layers import mlp_parameters
        >>> mlp_parameters(2, (8,), 1)   # (2 + 1) * 8 + (8 + 1) * 1
        33
    """
    widths = [int(n_in), *map(int, hidden), int(n_out)]
    return sum((a + 1) * b for a, b in zip(widths[:-1], widths[1:]))


def cvae_parameters(x_dim: int, cond_dim: int, latent_dim: int, hidden: Sequence[int]) -> int:
    """Parameters of a CVAE's encoder and decoder (without a grid encoder), from its architecture alone."""
    return (mlp_parameters(x_dim + cond_dim, hidden, 2 * latent_dim)
            + mlp_parameters(latent_dim + cond_dim, hidden, x_dim))

"""The torch-free samplers by name (the learned one is added by :mod:`wrappers.samplers`).

Example:
    >>> from planners.samplers.registry import SAMPLERS
    >>> sorted(SAMPLERS)
    ['hybrid', 'uniform']
"""

from __future__ import annotations

from planners.samplers.hybrid import HybridSampler
from planners.samplers.uniform import UniformSampler

__all__ = ["SAMPLERS"]

#: name -> sampler class (each takes ``(problem, rng=...)``)
SAMPLERS: dict[str, type] = {"uniform": UniformSampler, "hybrid": HybridSampler}

"""The sampler seeds of the pipelines' planner runs, one rule per pipeline, in one place.

Both rules are part of what makes a dataset or an evaluation reproducible: the
same problem seed gives the same runs, whatever the worker count or backend.

Example:
    >>> from lsd.seeding import demonstration_run_seed, evaluation_run_seed
    >>> demonstration_run_seed(7, 0) == demonstration_run_seed(7, 0) != demonstration_run_seed(7, 1)
    True
    >>> evaluation_run_seed(12, 3)
    12003
"""

from __future__ import annotations

import numpy as np

__all__ = ["demonstration_run_seed", "evaluation_run_seed"]


def demonstration_run_seed(seed: int, run: int) -> int:
    """Sampler seed of demonstration run ``run`` on the problem of seed ``seed``: ``SeedSequence([seed, run])``."""
    return int(np.random.SeedSequence([int(seed), int(run)]).generate_state(1, np.uint32)[0])


def evaluation_run_seed(seed: int, budget_index: int) -> int:
    """Sampler (and planner) seed of an evaluation run: ``1000 · seed + budget_index``.

    Every sampler of an evaluation gets the same seed at the same budget, so they
    are compared on equal terms.
    """
    return int(seed) * 1000 + int(budget_index)

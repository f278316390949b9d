"""The paper's experiments as first-class jobs: ``lsd experiment NAME --out DIR [--quick] [--workers W]``.

:data:`EXPERIMENTS` names each one; :func:`run_experiment` runs it (see
:mod:`lsd.experiments.base`). Experiments on systems without a shipped model yet
(maze generalization) are
not listed until they have one.

Example:
    >>> from lsd.experiments import EXPERIMENTS
    >>> list(EXPERIMENTS)
    ['geometric', 'spacecraft', 'narrow-passage', 'lambda-sweep', 'chain', 'dependent-sets', 'iterative-retraining']
"""

from __future__ import annotations

from lsd.experiments.base import Claim, Experiment, Run, run_experiment, write_index
from lsd.experiments.chain import CHAIN
from lsd.experiments.dependent import DEPENDENT_SETS
from lsd.experiments.multirobot import ITERATIVE_RETRAINING
from lsd.experiments.paper import GEOMETRIC, LAMBDA_SWEEP, NARROW_PASSAGE
from lsd.experiments.spacecraft import SPACECRAFT

__all__ = ["EXPERIMENTS", "Claim", "Experiment", "Run", "run_experiment", "write_index"]

#: name -> experiment, in the paper's order
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (GEOMETRIC, SPACECRAFT, NARROW_PASSAGE, LAMBDA_SWEEP, CHAIN,
                                                          DEPENDENT_SETS, ITERATIVE_RETRAINING)}

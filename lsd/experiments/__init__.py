"""The paper's experiments as first-class jobs: ``lsd experiment NAME --out DIR [--quick] [--workers W]``.

:data:`EXPERIMENTS` names each one; :func:`run_experiment` runs it (see
:mod:`lsd.experiments.base`). Experiments on systems without a shipped model yet
are not listed until they have one (today every experiment of the paper is listed).

Example:
    >>> from lsd.experiments import EXPERIMENTS
    >>> list(EXPERIMENTS)[:4]
    ['geometric', 'spacecraft', 'narrow-passage', 'chain']
    >>> list(EXPERIMENTS)[4:]
    ['lambda-sweep', 'dependent-sets', 'maze-generalization', 'iterative-retraining', 'lane-change']
"""

from __future__ import annotations

from lsd.experiments.base import Claim, Experiment, Run, run_experiment, write_index
from lsd.experiments.chain import CHAIN
from lsd.experiments.dependent import DEPENDENT_SETS
from lsd.experiments.lane_change import LANE_CHANGE
from lsd.experiments.maze import MAZE_GENERALIZATION
from lsd.experiments.multirobot import ITERATIVE_RETRAINING
from lsd.experiments.paper import GEOMETRIC, LAMBDA_SWEEP, NARROW_PASSAGE
from lsd.experiments.spacecraft import SPACECRAFT

__all__ = ["EXPERIMENTS", "Claim", "Experiment", "Run", "run_experiment", "write_index"]

#: name -> experiment, in the paper's order
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (GEOMETRIC, SPACECRAFT, NARROW_PASSAGE, CHAIN, LAMBDA_SWEEP,
                                                          DEPENDENT_SETS, MAZE_GENERALIZATION, ITERATIVE_RETRAINING,
                                                          LANE_CHANGE)}

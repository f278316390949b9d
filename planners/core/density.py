"""Local sample density, for neighbourhoods that adapt where learned samples crowd.

A λ-mixture puts (1 − λ)N uniform states ("core" states) and λN learned ones
in the planner's graph; the radius formulas count the core only, so where the
learned states crowd, a node's cost ball holds many times the neighbours the
formula meant. :func:`crowding_ratios` measures that excess at each non-core
state as the ratio of the density of all states to that of the core states
around it, from the distances to the ``k``-th nearest neighbour among each:

    ratio_i = max(1, (d_k^core(i) / d_k^all(i))^d)      (core states: 1)

(the k-NN density estimate ρ ≈ k / (ζ_d d_k^d), its constants cancel in the
ratio). :func:`local_radii` turns it into a radius per node: the planner's own
formula at the count ``n_core · ratio_i^0.75`` (the sample count that, spread
uniformly, would give about node i's local density; the exponent shrinks radii
less than the k-NN scale suggests, since learned states crowd along thin tubes
a cost ball only partly covers), rounded *up* to a few levels and never above
the core radius. Planners then keep every core-core edge within the core
radius, which is the graph the guarantees need, and every other edge within
both its ends' radii
(:meth:`planners.core.connection.ConnectionModel.neighbor_graph_local`). Any
radii would keep the guarantees; these only decide speed and cost.

Example:
    >>> import numpy as np
    >>> from planners.core.density import crowding_ratios
    >>> rng = np.random.default_rng(0)
    >>> core = rng.random((400, 2))                                   # uniform over the unit square
    >>> crowd = 0.5 + 0.02 * rng.standard_normal((400, 2))            # a tight cluster in the middle
    >>> ratio = crowding_ratios(np.vstack([core, crowd]), np.arange(800) < 400, np.zeros(2), np.ones(2))
    >>> bool(np.median(ratio[400:]) > 20), bool((ratio[:400] == 1.0).all())   # the cluster; the core
    (True, True)
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from planners.core import budget

__all__ = ["COUNT_GRID", "CROWD_EXPONENT", "DENSITY_K", "LEVEL_MEASURE", "MAX_LEVELS", "crowding_ratios", "local_radii"]

#: Neighbours of the k-NN density estimate (the log-ratio's spread is about √(2/k)).
DENSITY_K = 64
#: The local count is ``n_core · ratio^CROWD_EXPONENT``: below 1, radii shrink less than the full density
#: excess says (learned states crowd along thin tubes, so a k-NN ratio overstates the excess a whole
#: cost ball sees).
CROWD_EXPONENT = 0.75
#: States per k-NN query piece (the planner's deadline is polled between pieces).
QUERY_ROWS = 8192
#: Local counts are rounded down to powers of this factor times ``n_core`` before the formula runs.
COUNT_GRID = 1.1
#: Successive radius levels differ by this factor in cost-ball measure (so by LEVEL_MEASURE^(1/D) in radius).
LEVEL_MEASURE = 0.5
#: Levels below the core radius; radii below the last level are raised to it (raising only adds edges).
MAX_LEVELS = 64


def crowding_ratios(states, core, low, extent, k: int = DENSITY_K) -> np.ndarray:
    """Density of all ``states`` over the density of the ``core`` ones around each non-core state: shape (n,), >= 1.

    Core states get 1: their own radius stays the core radius (an edge with a non-core end is then
    bounded by that end's radius alone).

    Args:
        states: shape (n, d).
        core: shape (n,) bool, the uniform states (and any fixed ones) the radius counts.
        low, extent: the state space's lower corner and extent (d,), which scale every axis to [0, 1].
        k: neighbours of the k-NN estimate (fewer when there are fewer states).

    Returns:
        The ratio per state; 1 everywhere when fewer than 2 core states or no other states.
    """
    z = (np.asarray(states, dtype=np.float64) - low) / extent
    core = np.asarray(core, dtype=bool)
    n, d = z.shape
    n_core = int(core.sum())
    kk = min(int(k), n_core, n - 1)
    ratio = np.ones(n)
    if kk < 1 or n_core == n:
        return ratio
    other = z[~core]
    tree_all, tree_core = cKDTree(z), cKDTree(z[core])
    d_all, d_core = np.empty(other.shape[0]), np.empty(other.shape[0])
    for lo in range(0, other.shape[0], QUERY_ROWS):  # in pieces, the planner's deadline read between them
        budget.poll()
        rows = other[lo:lo + QUERY_ROWS]
        d_all[lo:lo + QUERY_ROWS] = tree_all.query(rows, k=kk + 1)[0][:, kk]    # column 0 is the state itself
        d_core[lo:lo + QUERY_ROWS] = tree_core.query(rows, k=kk)[0].reshape(rows.shape[0], kk)[:, kk - 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (d_core / d_all) ** d
    ratio[~core] = np.where(np.isfinite(r), np.maximum(r, 1.0), np.inf)
    return ratio


def local_radii(ratio, n_core: int, core_radius: float, radius_of, ball_dim: int) -> np.ndarray:
    """A radius per node: ``radius_of(n_core · ratio_i^CROWD_EXPONENT)``, rounded up to a level, in
    (0, ``core_radius``].

    Counts are first rounded down to a geometric grid (so the formula runs a few dozen times) and the
    radius up to a level ``core_radius · LEVEL_MEASURE^(l / D)``: both roundings only enlarge radii.

    Args:
        ratio: :func:`crowding_ratios`, shape (n,).
        n_core: the count the core radius was computed for.
        core_radius: ``radius_of(n_core)``, the largest radius any node gets.
        radius_of: the planner's radius formula as a function of the count (decreasing).
        ball_dim: D, the cost balls' dimension.

    Example:
        >>> import numpy as np
        >>> from planners.core.density import local_radii
        >>> from planners.fmt import FMTStar
        >>> f = lambda n: FMTStar.radius_formula(n, 2, 1.0, 1.0)
        >>> r = local_radii(np.array([1.0, 10.0 ** (1 / 0.75)]), 1000, f(1000), f, 2)  # 10x the count
        >>> bool(r[0] == f(1000)), bool(f(10_000) <= r[1] < f(1000)), round(float(r[1] / f(10_000)), 2)
        (True, True, 1.37)
    """
    ratio = np.asarray(ratio, dtype=np.float64)
    step = math.log(LEVEL_MEASURE) / ball_dim                     # log-radius step between levels (< 0)
    crowded = ratio > 1.0
    out = np.full(ratio.shape, float(core_radius))
    if not crowded.any():
        return out
    grid = np.floor(np.log(np.minimum(ratio[crowded], 1e200)) * CROWD_EXPONENT / math.log(COUNT_GRID))
    steps, inverse = np.unique(grid, return_inverse=True)
    r = np.array([radius_of(n_core * COUNT_GRID ** g) for g in steps])[inverse]
    level = np.floor(np.log(np.minimum(r / core_radius, 1.0)) / step)   # floor: the radius rounds up
    out[crowded] = core_radius * np.exp(step * np.clip(level, 0, MAX_LEVELS))
    return out

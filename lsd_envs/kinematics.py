"""Kinematic chains of revolute joints: batched forward kinematics, motion bounds and an exact numpy check.

The frames: ``T0`` is the identity rotation at ``base``; for joint i = 1..L,
``Ti = Ti−1 · R(axis_i, q_i) · Trans(L_i, 0, 0)``, where ``R(z, q)`` / ``R(y, q)``
rotate about the frame's own z / y axis. Link i is the capsule of radius r around
the segment from the origin of ``Ti−1`` to the origin of ``Ti`` (at q = 0 the
chain is a straight line along +x).

**How far a link point moves.** A point p of the chain moves with velocity
``Σ_i q̇_i ω_i × (p − o_i)`` (ω_i the unit axis of joint i, o_i its origin), so
along any joint-space path its displacement is at most ``Σ_i |Δq_i| R_i`` with
``R_i = L_i + … + L_L`` (p is at most that far from o_i): :meth:`Chain.reach`.
The chain's motion validator steps straight joint-space lines so that this
bound is at most its resolution between checks.

Example:
    >>> import numpy as np
    >>> from lsd_envs.kinematics import Chain
    >>> chain = Chain(base=[0.1, 0.5, 0.5], axes="zyzyzyzy", link_lengths=[0.1] * 8)
    >>> chain.forward(np.zeros((1, 8)))[0, -1].round(6).tolist()        # straight along +x
    [0.9, 0.5, 0.5]
    >>> q = np.zeros((1, 8)); q[0, 0] = np.pi / 2                        # the first joint turns about z
    >>> chain.forward(q)[0, -1].round(6).tolist()
    [0.1, 1.3, 0.5]
    >>> chain.reach().round(6).tolist()[:3]
    [0.8, 0.7, 0.6]
"""

from __future__ import annotations

import numpy as np

from planners.core.geometry import point_box_distances, segment_box_distances, segment_segment_distances
from planners.errors import InvalidInput

__all__ = ["Chain", "chain_validity_numpy"]


def _rotations(axis: str, q: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) about the frame's own ``axis`` ("y" or "z") by angles q (n,)."""
    c, s = np.cos(q), np.sin(q)
    out = np.zeros((q.size, 3, 3))
    if axis == "z":
        out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    elif axis == "y":
        out[:, 0, 0], out[:, 0, 2], out[:, 2, 0], out[:, 2, 2], out[:, 1, 1] = c, s, -s, c, 1.0
    else:
        out[:, 0, 0], out[:, 1, 1], out[:, 1, 2], out[:, 2, 1], out[:, 2, 2] = 1.0, c, -s, s, c
    return out


class Chain:
    """A serial chain of revolute joints about the frames' own x/y/z axes.

    Args:
        base: the base frame's origin (3,).
        axes: one of "x", "y", "z" per joint (a string or a sequence).
        link_lengths: L_i per joint (> 0).
    """

    def __init__(self, base, axes, link_lengths):
        self.base = np.asarray(base, dtype=np.float64)
        self.axes = tuple(axes)
        self.link_lengths = np.asarray(link_lengths, dtype=np.float64)
        if self.base.shape != (3,) or not np.all(np.isfinite(self.base)):
            raise InvalidInput("base", "3 finite numbers", base)
        if any(a not in ("x", "y", "z") for a in self.axes):
            raise InvalidInput("axes", 'each one of "x", "y", "z"', list(self.axes))
        if self.link_lengths.shape != (len(self.axes),) or not np.all(self.link_lengths > 0):
            raise InvalidInput("link_lengths", f"{len(self.axes)} lengths > 0 (one per axis)", link_lengths)

    @property
    def dof(self) -> int:
        return len(self.axes)

    def frames(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Rotations (n, L+1, 3, 3) and origins (n, L+1, 3) of T0..TL at joint vectors q (n, L)."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != self.dof:
            raise InvalidInput("q", f"joint vectors of shape (n, {self.dof})", q.shape)
        n = q.shape[0]
        rot = np.empty((n, self.dof + 1, 3, 3))
        pos = np.empty((n, self.dof + 1, 3))
        rot[:, 0] = np.eye(3)
        pos[:, 0] = self.base
        for i, axis in enumerate(self.axes):
            rot[:, i + 1] = rot[:, i] @ _rotations(axis, q[:, i])
            pos[:, i + 1] = pos[:, i] + self.link_lengths[i] * rot[:, i + 1, :, 0]
        return rot, pos

    def forward(self, q) -> np.ndarray:
        """Joint origins (n, L+1, 3) at joint vectors q (n, L): link i runs from ``[:, i-1]`` to ``[:, i]``."""
        return self.frames(q)[1]

    def reach(self) -> np.ndarray:
        """R_i = L_i + … + L_L (L,): how far any chain point can move per radian of joint i."""
        return np.cumsum(self.link_lengths[::-1])[::-1].copy()

    def displacement_bound(self, dq) -> np.ndarray:
        """``Σ_i |Δq_i| R_i`` for joint displacements dq (m, L): no point of the chain moves farther (m,)."""
        return np.abs(np.asarray(dq, dtype=np.float64)) @ self.reach()

    def non_adjacent_pairs(self) -> np.ndarray:
        """Link index pairs (i, j), j ≥ i + 2, that must not touch: (P, 2)."""
        return np.array([(i, j) for i in range(self.dof) for j in range(i + 2, self.dof)], dtype=np.intp).reshape(-1, 2)

    def to_dict(self) -> dict:
        return {"base": self.base.tolist(), "axes": list(self.axes), "link_lengths": self.link_lengths.tolist()}


def chain_validity_numpy(chain: Chain, q, radius: float, workspace_lo, workspace_hi, box_lo, box_hi) -> np.ndarray:
    """Exact validity of chain configurations q (n, L) in numpy alone (the check FCL is tested against).

    Valid: every link capsule inside the workspace (both ends ``radius`` inside it:
    a capsule is the hull of its end balls), at distance > ``radius`` from every box
    (:func:`~planners.core.geometry.segment_box_distances`), and non-adjacent links
    farther than ``2 radius`` apart. Returns (n,) bool.
    """
    pos = chain.forward(q)
    n = pos.shape[0]
    lo = np.asarray(workspace_lo, dtype=np.float64) + radius
    hi = np.asarray(workspace_hi, dtype=np.float64) - radius
    ok = np.all((pos >= lo) & (pos <= hi), axis=(1, 2))
    pairs = chain.non_adjacent_pairs()
    for i, j in pairs:
        ok &= segment_segment_distances(pos[:, i], pos[:, i + 1], pos[:, j], pos[:, j + 1]) > 2 * radius
    box_lo = np.asarray(box_lo, dtype=np.float64).reshape(-1, 3)
    if box_lo.shape[0]:
        box_hi = np.asarray(box_hi, dtype=np.float64).reshape(-1, 3)
        a = pos[:, :-1].reshape(-1, 3)
        b = pos[:, 1:].reshape(-1, 3)
        # a segment is at least (midpoint's distance − half its length) from a box: most links are far
        mid_gap = point_box_distances(0.5 * (a + b), box_lo, box_hi) - 0.5 * np.linalg.norm(b - a, axis=1)[:, None]
        near = np.flatnonzero((mid_gap <= radius).any(axis=1))
        hit = np.zeros(a.shape[0], dtype=bool)
        if near.size:
            hit[near] = segment_box_distances(a[near], b[near], box_lo, box_hi).min(axis=1) <= radius
        ok &= ~hit.reshape(n, chain.dof).any(axis=1)
    return ok

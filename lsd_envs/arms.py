"""A cube spacecraft with two 3-DoF arms: forward kinematics and exact validity among spheres, batched.

State (12): body position p (3), velocity v (3), the left arm's angles
(α, β₁, β₂) and the right arm's. The body is the axis-aligned cube of side
``body_size`` b centred at p (no rotation). Arm s ∈ {left = +1, right = −1} is
mounted at ``m_s = p + (0, s·b/2, 0)`` (the centre of its ±y face); with
``R = R_z(α)·R_x(β₁)`` its elbow is ``m_s + R·(0, s·l₁, 0)`` and its end
effector ``e_s = elbow + R_z(α)·R_x(β₁+β₂)·(0, s·l₂, 0)``. Each link is the
capsule of radius ``link_radius`` around its segment.

**Validity** (:class:`ArmsValidity`, every part thickened by ``margin``):

* the body cube, and both arms' capsules, inside the workspace;
* the body and every link clear of every asteroid (sphere): centre-to-cube and
  centre-to-segment distances above the sphere's radius plus the part's;
* the two arms clear of each other (the four link pairs, exact segment
  distances above ``2·(r + margin)``) and each forearm clear of the body
  (exact segment–cube distance above ``r + 2·margin``: both move).

Each arm's first link is exempt from the body test: it leaves the body at its
mount and, within the joint limits ``[−π/2, π/2]``, never re-enters it — its
direction's y-component, ``s·l₁ cos β₁ cos α``, points away from the body
for every α, β₁ in the limits (it grazes the mount's face only at a limit).
Pairs of moving parts get twice the margin, so a motion validator that checks
states between which no point of the robot moves farther than δ = 2·margin
misses no contact (the distance of two points moving at most δ each drops by
at most δ between the nearer of two checked states).

Example:
    >>> import numpy as np
    >>> from lsd_envs.arms import ArmGeometry, ArmsValidity
    >>> arms = ArmGeometry(body_size=0.1, link_lengths=(0.08, 0.08), link_radius=0.01)
    >>> state = np.array([[0.5, 0.5, 0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0]])   # arms straight out along ±y
    >>> arms.points(state)[0, :, 2].round(3).tolist()                     # the end effectors
    [[0.5, 0.71, 0.5], [0.5, 0.29, 0.5]]
    >>> valid = ArmsValidity(arms, asteroids=np.array([[0.5, 0.8, 0.5, 0.05]]))
    >>> valid(state).tolist(), valid(state + np.r_[0, 0.05, [0] * 10]).tolist()   # the left hand in the asteroid
    ([True], [False])
"""

from __future__ import annotations

import numpy as np

from lsd_envs import _arms_kernel
from planners.core.geometry import (
    point_box_distances,
    segment_box_distances,
    segment_origin_distances,
    segment_segment_distances,
)
from planners.core.validation import positive
from planners.errors import InvalidInput

__all__ = ["ArmGeometry", "ArmsValidity", "JOINT_LIMIT", "STATE_DIM"]

STATE_DIM = 12
JOINT_LIMIT = np.pi / 2
SIDES = (1.0, -1.0)  # left, right


class ArmGeometry:
    """The body and arm dimensions; :meth:`points` is the batched forward kinematics.

    Args:
        body_size: b, the cube's side.
        link_lengths: (l₁, l₂).
        link_radius: r, the links' capsule radius.
    """

    def __init__(self, body_size: float = 0.1, link_lengths=(0.08, 0.08), link_radius: float = 0.01):
        self.body_size = positive(body_size, "body_size")
        lengths = np.asarray(link_lengths, dtype=np.float64)
        if lengths.shape != (2,) or not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
            raise InvalidInput("arm.link_lengths", "two lengths > 0", link_lengths)
        self.link_lengths = lengths
        self.link_radius = positive(link_radius, "arm.link_radius")

    @property
    def levers(self) -> np.ndarray:
        """How far any link point moves per radian of each joint, (6,): l₁+l₂ for α and β₁
        (their axes pass through the mount), l₂ for β₂ (through the elbow); both arms."""
        l1, l2 = self.link_lengths
        return np.array([l1 + l2, l1 + l2, l2] * 2)

    def points(self, states) -> np.ndarray:
        """Mount, elbow and end effector of each arm: states (n, 12) -> (n, 2, 3, 3) [arm, point, xyz]."""
        x = np.asarray(states, dtype=np.float64)
        n = x.shape[0]
        p = x[:, :3]
        l1, l2 = self.link_lengths
        out = np.empty((n, 2, 3, 3))
        for arm, s in enumerate(SIDES):
            alpha, b1, b2 = (x[:, 6 + 3 * arm + j] for j in range(3))
            ca, sa = np.cos(alpha), np.sin(alpha)
            phi = b1 + b2
            mount = p.copy()
            mount[:, 1] += s * 0.5 * self.body_size
            upper = s * l1 * np.stack([-np.cos(b1) * sa, np.cos(b1) * ca, np.sin(b1)], axis=1)
            fore = s * l2 * np.stack([-np.cos(phi) * sa, np.cos(phi) * ca, np.sin(phi)], axis=1)
            out[:, arm, 0] = mount
            out[:, arm, 1] = mount + upper
            out[:, arm, 2] = mount + upper + fore
        return out

    def end_effectors(self, states) -> tuple[np.ndarray, np.ndarray]:
        """Midpoint of the two end effectors (n, 3) and their distance (n,)."""
        pts = self.points(states)
        left, right = pts[:, 0, 2], pts[:, 1, 2]
        return 0.5 * (left + right), np.linalg.norm(left - right, axis=1)

    def to_dict(self) -> dict:
        return {"link_lengths": self.link_lengths.tolist(), "link_radius": self.link_radius}


class ArmsValidity:
    """Validity of spacecraft states (n, 12) -> (n,) bool among spherical asteroids (a picklable callable).

    Args:
        arms: the geometry.
        asteroids: (A, 4) spheres ``(cx, cy, cz, radius)``.
        workspace: ``(lo, hi)`` corners (3,) each (default the unit cube).
        margin: every part of the robot thickened by this much (see the module docstring).
    """

    def __init__(self, arms: ArmGeometry, asteroids, workspace=((0, 0, 0), (1, 1, 1)), margin: float = 0.0):
        self.arms = arms
        self.asteroids = np.asarray(asteroids, dtype=np.float64).reshape(-1, 4)
        ws = np.asarray(workspace, dtype=np.float64)
        self.lo, self.hi = ws[0], ws[1]
        self.margin = positive(margin, "margin", allow_zero=True)

    def _check(self, states) -> np.ndarray:
        x = np.ascontiguousarray(states, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != STATE_DIM:
            raise InvalidInput("states", f"spacecraft states of shape (n, {STATE_DIM})", f"shape {x.shape}")
        return x

    def kernel_args(self) -> tuple:
        """The geometry as the compiled kernel's arguments (:mod:`lsd_envs._arms_kernel`)."""
        l1, l2 = self.arms.link_lengths
        return (0.5 * self.arms.body_size, float(l1), float(l2), self.arms.link_radius, self.margin,
                np.ascontiguousarray(self.lo), np.ascontiguousarray(self.hi), np.ascontiguousarray(self.asteroids))

    def __call__(self, states) -> np.ndarray:
        """Validity of states (n, 12) -> (n,) bool, by the compiled kernel (the same tests as :meth:`reference`)."""
        x = self._check(states)
        out = np.empty(x.shape[0], dtype=np.bool_)
        _arms_kernel.states_valid(x, *self.kernel_args(), out)
        return out

    def edges_valid(self, points, starts) -> np.ndarray:
        """Whether all states ``points[starts[e]:starts[e + 1]]`` of each edge e are valid: (m,) bool (early exit)."""
        out = np.empty(len(starts) - 1, dtype=np.bool_)
        _arms_kernel.edges_valid(self._check(points), np.ascontiguousarray(starts, dtype=np.int64),
                                 *self.kernel_args(), out)
        return out

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the kernels, on tiny inputs of the types every call passes."""
        x = np.zeros((1, STATE_DIM))
        self(x)
        self.edges_valid(x, np.array([0, 1]))

    def reference(self, states) -> np.ndarray:
        """The same tests in numpy (batched): the independent check the kernel is tested against."""
        x = self._check(states)
        half = 0.5 * self.arms.body_size + self.margin
        r = self.arms.link_radius + self.margin
        p = x[:, :3]
        ok = np.all((p - half >= self.lo) & (p + half <= self.hi), axis=1)
        idx = np.flatnonzero(ok)
        if idx.size:
            pts = self.arms.points(x[idx])
            ok[idx] = np.all((pts >= self.lo + r) & (pts <= self.hi - r), axis=(1, 2, 3))
        idx = np.flatnonzero(ok)
        if idx.size and len(self.asteroids):
            ok[idx] = self._clear_of_asteroids(x[idx, :3], self.arms.points(x[idx]), half, r)
        idx = np.flatnonzero(ok)
        if idx.size:
            ok[idx] = self._clear_of_self(x[idx, :3], self.arms.points(x[idx]))
        return ok

    def _clear_of_asteroids(self, p, pts, half, r) -> np.ndarray:
        c, rad = self.asteroids[:, :3], self.asteroids[:, 3]
        n = p.shape[0]
        # the body: the distance from each centre to the cube, relative to the body's centre
        body = point_box_distances((c[None] - p[:, None]).reshape(-1, 3), -np.full((1, 3), half - self.margin),
                                   np.full((1, 3), half - self.margin)).reshape(n, -1)
        ok = np.all(body > rad + self.margin, axis=1)
        seg_a = pts[:, :, :2].reshape(n, 4, 3)        # link starts: mount, elbow (both arms)
        seg_b = pts[:, :, 1:].reshape(n, 4, 3)        # link ends: elbow, end effector
        rel_a = (seg_a[:, :, None] - c[None, None]).reshape(-1, 3)
        rel_b = (seg_b[:, :, None] - c[None, None]).reshape(-1, 3)
        d = segment_origin_distances(rel_a, rel_b).reshape(n, 4, -1)
        return ok & np.all(d > rad + r, axis=(1, 2))

    def _clear_of_self(self, p, pts) -> np.ndarray:
        n = p.shape[0]
        r2 = 2.0 * (self.arms.link_radius + self.margin)
        ok = np.ones(n, dtype=bool)
        for i in range(2):           # left link i against right link j
            for j in range(2):
                d = segment_segment_distances(pts[:, 0, i], pts[:, 0, i + 1], pts[:, 1, j], pts[:, 1, j + 1])
                ok &= d > r2
        half = 0.5 * self.arms.body_size
        cube = np.array([[-half] * 3]), np.array([[half] * 3])
        for arm in range(2):         # each forearm against the body (relative to its centre)
            d = segment_box_distances(pts[:, arm, 1] - p, pts[:, arm, 2] - p, *cube)[:, 0]
            ok &= d > self.arms.link_radius + 2.0 * self.margin
        return ok

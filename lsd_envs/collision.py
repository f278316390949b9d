"""Collision checking with python-fcl, for robots with extent (and as an independent check).

Point robots among boxes use the vectorized numpy path
(:class:`planners.core.boxes.BoxObstacles`). Robots with a body — the
spacecraft, arm links — need real geometry: :class:`FCLBoxWorld` registers the
obstacles in FCL's broad-phase manager (a dynamic AABB tree) once, and tests
robot shapes placed at many states against it; :class:`FCLCapsuleWorld` checks
many link capsules at once (the kinematic chain's). This is the only module that
imports ``fcl``. 2-D worlds are extruded to slabs in z.

Example:
    >>> import numpy as np
    >>> from lsd_envs.collision import FCLBoxWorld
    >>> world = FCLBoxWorld([[0.4, 0.4]], [[0.6, 0.6]])
    >>> world.is_valid(np.array([[0.5, 0.5], [0.1, 0.1]])).tolist()
    [False, True]
    >>> import fcl
    >>> world.collides([(fcl.Sphere(0.15), np.eye(3), np.array([0.3, 0.5, 0.0]))])
    True
"""

from __future__ import annotations

import fcl
import numpy as np

from planners.core.boxes import BoxObstacles
from planners.errors import InvalidInput

_POINT_SIZE = 1e-9  # side of the probe box that stands for a point robot


class FCLBoxWorld:
    """Axis-aligned box obstacles in an FCL broad-phase manager.

    Args:
        lo: lower corners (m, k), k = 2 or 3.
        hi: upper corners (m, k).
    """

    def __init__(self, lo, hi):
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        if lo.ndim != 2 or lo.shape != hi.shape or lo.shape[1] not in (2, 3):
            raise InvalidInput("boxes", "corner arrays of shape (m, 2) or (m, 3)", (lo.shape, hi.shape))
        self.k = lo.shape[1]
        if self.k == 2:
            lo = np.concatenate([lo, -np.ones((lo.shape[0], 1))], axis=1)
            hi = np.concatenate([hi, np.ones((hi.shape[0], 1))], axis=1)
        self._objects = []
        for blo, bhi in zip(lo, hi):
            size = bhi - blo
            obj = fcl.CollisionObject(fcl.Box(*size), fcl.Transform((blo + bhi) / 2))
            self._objects.append(obj)
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        self.manager.registerObjects(self._objects)
        self.manager.setup()
        self._probe = fcl.CollisionObject(fcl.Box(_POINT_SIZE, _POINT_SIZE, _POINT_SIZE), fcl.Transform())

    def _hits(self, obj) -> bool:
        data = fcl.CollisionData(request=fcl.CollisionRequest())
        self.manager.collide(obj, data, fcl.defaultCollisionCallback)
        return bool(data.result.is_collision)

    def is_valid(self, points) -> np.ndarray:
        """Point-robot validity: points (n, k) -> (n,) bool, True where outside every box."""
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != self.k:
            raise InvalidInput("points", f"an array of shape (n, {self.k})", points.shape)
        out = np.ones(points.shape[0], dtype=bool)
        if not self._objects:
            return out
        pts3 = points if self.k == 3 else np.concatenate([points, np.zeros((points.shape[0], 1))], axis=1)
        for i, p in enumerate(pts3):
            self._probe.setTranslation(p)
            out[i] = not self._hits(self._probe)
        return out

    def collides(self, shapes) -> bool:
        """Whether any of ``shapes`` — ``(fcl geometry, rotation (3, 3), translation (3,))`` — hits a box."""
        for geom, rot, trans in shapes:
            placed = fcl.CollisionObject(geom, fcl.Transform(np.asarray(rot), np.asarray(trans)))
            if self._objects and self._hits(placed):
                return True
        return False

    def is_valid_robot(self, states, place) -> np.ndarray:
        """Validity of a robot with extent at many states.

        Args:
            states: (n, d) robot states.
            place: ``place(state) -> list of (geometry, rotation, translation)``, the robot's
                shapes at a state (forward kinematics).
        """
        states = np.asarray(states, dtype=np.float64)
        return np.array([not self.collides(place(s)) for s in states], dtype=bool)


def _slab_pairs(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Which closed segments ``a[i] -> b[i]`` (c, 3) meet which closed boxes (m, 3): (c, m) bool (slab test)."""
    d = (b - a)[:, None, :]
    a3 = a[:, None, :]
    flat = d == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo[None] - a3) / d
        t2 = (hi[None] - a3) / d
    t_in = np.where(flat, -np.inf, np.minimum(t1, t2)).max(axis=2)
    t_out = np.where(flat, np.inf, np.maximum(t1, t2)).min(axis=2)
    inside_flat = np.all(~flat | ((a3 >= lo[None]) & (a3 <= hi[None])), axis=2)
    return inside_flat & (np.maximum(t_in, 0.0) <= np.minimum(t_out, 1.0))


def _frames_along(direction: np.ndarray) -> np.ndarray:
    """Rotations (n, 3, 3) whose third column is each unit ``direction`` (n, 3) (an FCL capsule's axis is z)."""
    z = direction
    helper = np.where(np.abs(z[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=2)


class FCLCapsuleWorld:
    """Capsules (links of radius r around segments) against axis-aligned boxes, batched, through python-fcl.

    Many segments are checked at once. The broad phase is batched: a compiled slab
    test against the boxes grown by r (square corners, a superset of the capsule's
    contact set; :meth:`planners.core.boxes.BoxObstacles.segments_free`) clears most
    segments, and a vectorized slab test per (segment, box) pair names the boxes each
    remaining one may touch; FCL's narrow phase (``fcl.collide`` of an ``fcl.Capsule``
    against an ``fcl.Box``) decides those pairs. ``fcl_queries`` counts them. Pickles
    (the FCL objects are rebuilt).

    Args:
        lo, hi: box corners (m, 3).
        radius: the capsules' radius r.

    Example:
        >>> import numpy as np
        >>> from lsd_envs.collision import FCLCapsuleWorld
        >>> world = FCLCapsuleWorld([[0.4, 0.4, 0.4]], [[0.6, 0.6, 0.6]], radius=0.05)
        >>> a = np.array([[0.0, 0.5, 0.5], [0.0, 0.5, 0.5], [0.0, 0.5, 0.5]])
        >>> b = np.array([[0.33, 0.5, 0.5], [0.37, 0.5, 0.5], [0.0, 0.5, 0.9]])
        >>> world.capsules_free(a, b).tolist()
        [True, False, True]
    """

    def __init__(self, lo, hi, radius: float):
        self.lo = np.asarray(lo, dtype=np.float64).reshape(-1, 3)
        self.hi = np.asarray(hi, dtype=np.float64).reshape(-1, 3)
        self.radius = float(radius)
        if not self.radius > 0:
            raise InvalidInput("radius", "a number > 0", radius)
        self.grown = BoxObstacles(self.lo - self.radius, self.hi + self.radius)
        self._world = FCLBoxWorld(self.lo, self.hi) if self.lo.shape[0] else None
        self._boxes = self._world._objects if self._world is not None else []
        self._request = fcl.CollisionRequest()
        self._capsules: dict[float, fcl.Capsule] = {}
        self.fcl_queries = 0

    def __getstate__(self):
        return {"lo": self.lo, "hi": self.hi, "radius": self.radius}

    def __setstate__(self, state):
        self.__init__(state["lo"], state["hi"], state["radius"])

    def _capsule(self, length: float) -> fcl.Capsule:
        key = round(length, 12)
        geom = self._capsules.get(key)
        if geom is None:
            geom = self._capsules[key] = fcl.Capsule(self.radius, key)
        return geom

    def capsules_free(self, a, b) -> np.ndarray:
        """Whether the capsule around each segment ``a[i] -> b[i]`` (n, 3) touches no box: (n,) bool."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        free = np.ones(a.shape[0], dtype=bool)
        if self._world is None or a.shape[0] == 0:
            return free
        near = np.flatnonzero(~self.grown.segments_free(a, b))
        if near.size == 0:
            return free
        pairs = _slab_pairs(a[near], b[near], self.grown.lo, self.grown.hi)   # (c, m): may touch box j
        seg = b[near] - a[near]
        length = np.linalg.norm(seg, axis=1)
        direction = seg / np.maximum(length, 1e-300)[:, None]
        direction[length == 0] = (0.0, 0.0, 1.0)
        rot = _frames_along(direction)
        centre = 0.5 * (a[near] + b[near])
        request, boxes = self._request, self._boxes
        for k in np.flatnonzero(pairs.any(axis=1)):
            obj = fcl.CollisionObject(self._capsule(float(length[k])), fcl.Transform(rot[k], centre[k]))
            for j in np.flatnonzero(pairs[k]):
                self.fcl_queries += 1
                if fcl.collide(obj, boxes[j], request, fcl.CollisionResult()):
                    free[near[k]] = False
                    break
        return free

    def warm_up(self) -> None:
        self.grown.warm_up()

    def place(self, a, b) -> list:
        """The FCL shapes ``(capsule, rotation, translation)`` of the segments ``a[i] -> b[i]`` (for per-state loops)."""
        a = np.asarray(a, dtype=np.float64)
        seg = np.asarray(b, dtype=np.float64) - a
        length = np.linalg.norm(seg, axis=1)
        rot = _frames_along(seg / length[:, None])
        return [(self._capsule(float(length[k])), rot[k], a[k] + 0.5 * seg[k]) for k in range(a.shape[0])]

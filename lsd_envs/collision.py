"""Collision checking with python-fcl, for robots with extent (and as an independent check).

Point robots among boxes use the vectorized numpy path
(:class:`planners.core.boxes.BoxObstacles`). Robots with a body — the
spacecraft, arm links — need real geometry: :class:`FCLBoxWorld` registers the
obstacles in FCL's broad-phase manager (a dynamic AABB tree) once, and tests
robot shapes placed at many states against it. This is the only module that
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

"""Collision and drivable-area checks, one C++ implementation (FCL) shared with the runtime.

Re-exports ``sng._collision`` (built from cpp/collision/): ``Box2``, ``CollisionHit``,
``BoxesOverlap``, ``BoxCorners``, ``FirstCollision``, ``CollisionMatrix``, ``CollisionMatrixAt``,
``DrivableArea``.
Arrays of boxes have columns (x, y, yaw, length, width); an object pose of NaN means the object is
absent at that step.
"""

from __future__ import annotations

from sng._collision import (
    Box2,
    BoxCorners,
    BoxesOverlap,
    CollisionHit,
    CollisionMatrix,
    CollisionMatrixAt,
    DrivableArea,
    FirstCollision,
)

__all__ = ["Box2", "BoxCorners", "BoxesOverlap", "CollisionHit", "CollisionMatrix",
           "CollisionMatrixAt", "DrivableArea", "FirstCollision"]

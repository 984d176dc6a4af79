"""sng.collision bindings: same answers from Box2 lists and numpy arrays, clear errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sng import collision as c


def car(x: float, y: float, yaw: float = 0.0) -> list[float]:
    return [x, y, yaw, 4.0, 2.0]


@pytest.mark.parametrize(
    "a, b, overlap",
    [
        (car(0, 0), car(0, 0), True),          # duplicate
        (car(0, 0), car(4.001, 0), False),
        (car(0, 0), car(3.999, 0), True),
        (car(0, 0, math.pi / 2), car(0, 2.9), True),
        (car(0, 0), car(50, 50), False),
    ],
)
def test_boxes_overlap(a: list[float], b: list[float], overlap: bool) -> None:
    assert c.BoxesOverlap(c.Box2(*a), c.Box2(*b)) is overlap


def test_bad_box_raises_value_error_with_field() -> None:
    with pytest.raises(ValueError, match=r"a\.x must be finite, got nan"):
        c.BoxesOverlap(c.Box2(math.nan, 0, 0, 4, 2), c.Box2(0, 0, 0, 4, 2))
    with pytest.raises(ValueError, match=r"b\.width must be finite and > 0, got 0"):
        c.BoxesOverlap(c.Box2(0, 0, 0, 4, 2), c.Box2(0, 0, 0, 4, 0))


def test_first_collision_lists_and_arrays_agree() -> None:
    steps = 15
    ego = np.array([car(2.0 * t, 0) for t in range(steps)])
    objects = np.stack([
        np.array([car(0, 10)] * steps),      # clear
        np.array([car(20.5, 0)] * steps),    # stopped ahead
    ])
    hit = c.FirstCollision(ego, objects)
    assert hit == c.CollisionHit(step=9, object=1)
    as_lists = c.FirstCollision([c.Box2(*r) for r in ego],
                                [[c.Box2(*r) for r in row] for row in objects])
    assert as_lists == hit
    m = c.CollisionMatrix(ego, objects)
    assert m.shape == (steps, 2) and m.dtype == bool
    # ego passes through the stopped car: overlap at steps 9..12 only
    assert not m[:, 0].any() and m[:, 1].tolist() == [9 <= t <= 12 for t in range(steps)]


@pytest.mark.parametrize("num_objects", [0, 1, 3])
def test_collision_matrix_sizes(num_objects: int) -> None:
    ego = np.array([car(0, 0)] * 4)
    objects = np.array([car(0, 0)] * (4 * num_objects)).reshape(num_objects, 4, 5)
    m = c.CollisionMatrix(ego, objects)
    assert m.shape == (4, num_objects)
    assert m.all()
    assert (c.FirstCollision(ego, objects) is None) == (num_objects == 0)


def test_nan_object_pose_is_absent_nan_ego_is_an_error() -> None:
    ego = np.array([car(0, 0)] * 3)
    obj = np.array([car(0, 0)] * 3)[None]
    obj[0, :2, 0] = np.nan
    assert c.FirstCollision(ego, obj) == c.CollisionHit(step=2, object=0)
    ego[1, 1] = np.nan
    with pytest.raises(ValueError, match=r"ego_per_step\[1\]\.y"):
        c.FirstCollision(ego, obj)


def test_shape_errors() -> None:
    with pytest.raises(ValueError, match=r"ego_per_step must have shape \(N, 5\), got \(3, 4\)"):
        c.CollisionMatrix(np.zeros((3, 4)), np.zeros((0, 3, 5)))
    with pytest.raises(ValueError, match=r"objects_per_step\[0\] must have 3 steps"):
        c.CollisionMatrix(np.array([car(0, 0)] * 3), np.array([car(0, 0)] * 2)[None])


def test_drivable_area() -> None:
    road = np.array([[0, -3.5], [100, -3.5], [100, 3.5], [0, 3.5]], float)
    area = c.DrivableArea([road])
    assert area.num_polygons == 1
    assert area.Contains(np.array([50.0, 0.0]))
    assert not area.Contains(np.array([50.0, 4.0]))
    assert area.ContainsBox(c.Box2(50, 0, 0, 4.5, 1.9))
    assert not area.ContainsBox(c.Box2(50, 2.8, 0, 4.5, 1.9))
    boxes = np.array([[50, 0, 0, 4.5, 1.9], [50, 2.8, 0, 4.5, 1.9], [200, 0, 0, 4.5, 1.9]])
    inside = area.CornersInside(boxes)
    assert inside.shape == (3, 4)
    assert inside[0].all() and inside[1].tolist() == [False, False, True, True]
    assert not inside[2].any()
    assert c.DrivableArea([]).CornersInside(boxes).sum() == 0
    with pytest.raises(ValueError, match=r"polygons\[0\] must have at least 3"):
        c.DrivableArea([road[:2]])
    with pytest.raises(ValueError, match=r"boxes\[0\]\.x"):
        area.CornersInside(np.array([[np.nan, 0, 0, 4, 2]]))


def test_box_corners() -> None:
    corners = c.BoxCorners(c.Box2(1, 2, math.pi / 2, 4, 2))
    np.testing.assert_allclose(corners, [[0, 4], [0, 0], [2, 0], [2, 4]], atol=1e-12)


def test_collision_matrix_at_matches_tiled_matrix() -> None:
    steps = 6
    objects = np.stack([np.array([car(3.0 * t, 0.5) for t in range(steps)]),
                        np.array([car(20.0, 0.0)] * steps)])
    objects[0, 2, 0] = np.nan                                   # absent at step 2
    ego = np.array([car(4.0 * t, 0.0) for t in range(steps)])
    ref = c.CollisionMatrix(ego, objects)
    # Same ego boxes, each with its own step index, plus a duplicate row.
    idx = np.array(list(range(steps)) + [3])
    at = c.CollisionMatrixAt(np.concatenate([ego, ego[3:4]]), objects, idx)
    assert at.shape == (steps + 1, 2)
    assert (at[:steps] == ref).all() and (at[steps] == ref[3]).all()
    assert not at[2, 0]
    assert c.CollisionMatrixAt(np.zeros((0, 5)), objects, np.zeros(0, int)).shape == (0, 2)
    with pytest.raises(ValueError, match=r"step_index\[0\] must be in \[0, 6\), got 6"):
        c.CollisionMatrixAt(ego[:1], objects, np.array([6]))
    with pytest.raises(ValueError, match=r"step_index must have shape \(1,\)"):
        c.CollisionMatrixAt(ego[:1], objects, np.array([0, 1]))

"""sng.geometry: the one home of the world <-> ego transforms (argument order (values, origin))."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from sng.geometry import ego_to_world, world_to_ego, wrap_angle

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "sng"


def test_points_rotate_and_translate() -> None:
    origin = np.array([1.0, 1.0, np.pi / 2])
    got = world_to_ego(np.array([[1.0, 1.0], [1.0, 2.0], [0.0, 1.0]]), origin)
    np.testing.assert_allclose(got, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], atol=1e-12)


def test_poses_wrap_the_relative_yaw() -> None:
    origin = np.array([0.0, 0.0, 3.0])
    got = world_to_ego(np.array([-1.0, 0.0, -3.0]), origin)
    assert got[2] == pytest.approx(wrap_angle(-6.0)) and -np.pi <= got[2] < np.pi


@pytest.mark.parametrize("n", [0, 1, 2, 3, 100])
def test_round_trip(n: int) -> None:
    rng = np.random.default_rng(n)
    origin = np.array([*rng.normal(0, 100, 2), rng.uniform(-4, 4)])
    poses = np.concatenate([rng.normal(0, 50, (n, 2)), rng.uniform(-3, 3, (n, 1))], 1)
    back = ego_to_world(world_to_ego(poses, origin), origin)
    np.testing.assert_allclose(back[:, :2], poses[:, :2], atol=1e-9)
    np.testing.assert_allclose(wrap_angle(back[:, 2] - poses[:, 2]), 0.0, atol=1e-12)
    pts = poses[:, :2].reshape(n, 1, 2)            # any leading shape
    assert world_to_ego(pts, origin).shape == (n, 1, 2)


def test_bad_shapes_raise() -> None:
    with pytest.raises(ValueError, match="values must have shape"):
        world_to_ego(np.zeros((3, 4)), np.zeros(3))
    with pytest.raises(ValueError, match="origin must be a"):
        ego_to_world(np.zeros((3, 2)), np.zeros(2))
    assert np.isnan(world_to_ego(np.array([np.nan, 0.0]), np.zeros(3))[0])


def test_no_other_module_defines_a_frame_transform() -> None:
    """A second copy of a transform is a future disagreement (two had opposite argument
    orders): only sng/geometry.py defines one."""
    names = {"to_ego", "to_world", "world_to_ego", "ego_to_world", "to_local", "from_local"}
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "geometry.py" and path.parent == PACKAGE:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name in names:
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}")
    assert found == []

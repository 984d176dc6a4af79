"""Route geometry for the runtime's scenarios: a straight road, a left turn at a junction and a
roundabout (counter-clockwise, right-hand traffic) with four arms."""

from __future__ import annotations

import math

import numpy as np

from sng import sample as S
from sng.enums import Action, Hint, ObjectClass


def _arc(cx: float, cy: float, r: float, a0: float, a1: float, step_m: float = 1.0) -> np.ndarray:
    n = max(2, int(abs(a1 - a0) * r / step_m) + 1)
    a = np.linspace(a0, a1, n)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1)


def _line(x0: float, y0: float, x1: float, y1: float, step_m: float = 1.0) -> np.ndarray:
    n = max(2, int(math.hypot(x1 - x0, y1 - y0) / step_m) + 1)
    return np.stack([np.linspace(x0, x1, n), np.linspace(y0, y1, n)], axis=1)


def _join(*parts: np.ndarray) -> np.ndarray:
    out = [parts[0]]
    for p in parts[1:]:
        out.append(p[1:] if np.allclose(p[0], out[-1][-1]) else p)
    return np.concatenate(out)


def arc_length(xy: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])


def straight_road(length_m: float = 400.0) -> tuple[np.ndarray, np.ndarray]:
    """East along y = 0 from x = -20; one maneuver: none (follow the road) at the end."""
    xy = _line(-20.0, 0.0, length_m - 20.0, 0.0)
    man = np.array([[arc_length(xy)[-1], Action.NONE, Hint.NONE, 0]], dtype=float)
    return xy, man


def left_turn(turn_x: float = 60.0, radius_m: float = 12.0) -> tuple[np.ndarray, np.ndarray]:
    """East along y = 0 to x = turn_x, a quarter circle left, then north along x = turn_x + r."""
    xy = _join(_line(-20.0, 0.0, turn_x, 0.0),
               _arc(turn_x, radius_m, radius_m, -math.pi / 2, 0.0),
               _line(turn_x + radius_m, radius_m, turn_x + radius_m, radius_m + 150.0))
    s_turn = turn_x + 20.0
    man = np.array([[s_turn, Action.TURN_LEFT, Hint.NONE, 0],
                    [arc_length(xy)[-1], Action.NONE, Hint.NONE, 0]], dtype=float)
    return xy, man


def roundabout_third_exit(cx: float = 100.0, radius_m: float = 15.0) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """From the west arm into a ring at (cx, 0), counter-clockwise past the south (1st) and east
    (2nd) exits, out of the 3rd exit, the north arm."""
    xy = _join(_line(-20.0, 0.0, cx - radius_m, 0.0),
               _arc(cx, 0.0, radius_m, math.pi, math.pi + 1.5 * math.pi),
               _line(cx, radius_m, cx, radius_m + 150.0))
    s_enter = cx - radius_m + 20.0
    man = np.array([[s_enter, Action.ENTER_ROUNDABOUT, Hint.TAKE_ROUNDABOUT_EXIT, 3],
                    [arc_length(xy)[-1], Action.NONE, Hint.NONE, 0]], dtype=float)
    return xy, man


def stopped_car(x: float, y: float = 0.0, object_id: int = 7) -> np.ndarray:
    """(1, 10) a stopped vehicle heading east, box centre at (x, y)."""
    row = np.zeros(S.OBJECT_COLUMNS)
    row[[S.OBJ_X, S.OBJ_Y, S.OBJ_YAW]] = x, y, 0.0
    row[[S.OBJ_LENGTH, S.OBJ_WIDTH, S.OBJ_HEIGHT]] = 4.5, 1.9, 1.5
    row[S.OBJ_CLASS], row[S.OBJ_ID] = ObjectClass.VEHICLE, object_id
    return row[None]


def synthetic_camera_image(width: int = 320, height: int = 180) -> np.ndarray:
    """(H, W, 3) uint8 RGB: sky gradient over a grey road, for runs without a renderer."""
    img = np.zeros((height, width, 3), np.uint8)
    rows = np.linspace(0, 1, height // 2)[:, None]
    img[: height // 2] = (np.array([110, 160, 230]) * (0.6 + 0.4 * rows[..., None])).astype(np.uint8)
    img[height // 2:] = 90
    xs = np.arange(width)
    for r in range(height // 2, height):
        half = (r - height // 2) * width / height
        img[r, np.abs(xs - width / 2) < half * 0.05 + 1] = 230
    return img

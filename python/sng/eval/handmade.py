"""The one builder of hand-made scenes: route geometry (a straight road, a left turn, a
roundabout), object rows, scenes (``Scene``) on a straight two-lane road, a T junction or any
route, plans along them, and a synthetic camera picture. Used by the metric sanity tests and the
scorer benchmark (``handmade_suite``), the runtime's kinematic closed loop and its scenarios
(``sng.runtime.closed_loop``), the node's fuzz harness (``sng.runtime.fuzz``) and the synthetic
demo. World x east, y north; lanes 3.5 m wide; routes sampled every metre.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import LineString

from sng.enums import Action, Hint, ObjectClass
from sng.eval.route import RouteProgress
from sng.eval.scene import Scene
from sng.geometry import resample_polyline, world_to_ego
from sng.sample import FUTURE_DT_S, FUTURE_POSES, OBJECT_COLUMNS

LANE_WIDTH_M = 3.5


# ---- plans: (8, 3) ego-frame poses at 0.5..4 s ---------------------------------------------

def straight_plan(speed_mps: float, accel_mps2: float = 0.0, lateral_m: float = 0.0) -> np.ndarray:
    """(8, 3) ego-frame plan along x at constant acceleration (stopping at 0 speed)."""
    t = FUTURE_DT_S * np.arange(1, FUTURE_POSES + 1)
    if accel_mps2 < 0:
        t_stop = speed_mps / -accel_mps2
        tc = np.minimum(t, t_stop)
        x = speed_mps * tc + 0.5 * accel_mps2 * tc**2
    else:
        x = speed_mps * t + 0.5 * accel_mps2 * t**2
    return np.stack([x, np.full_like(t, lateral_m), np.zeros_like(t)], -1)


# ---- route geometry: (P, 2) centerline and (K, 4) maneuvers (sample.MAN_* columns) ---------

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
    """[m] (P,) cumulative length along a polyline, 0 at its first point."""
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
    """From the west arm into a ring at (cx, 0), counter-clockwise (right-hand traffic) past the
    south (1st) and east (2nd) exits, out of the 3rd exit, the north arm."""
    xy = _join(_line(-20.0, 0.0, cx - radius_m, 0.0),
               _arc(cx, 0.0, radius_m, math.pi, math.pi + 1.5 * math.pi),
               _line(cx, radius_m, cx, radius_m + 150.0))
    s_enter = cx - radius_m + 20.0
    man = np.array([[s_enter, Action.ENTER_ROUNDABOUT, Hint.TAKE_ROUNDABOUT_EXIT, 3],
                    [arc_length(xy)[-1], Action.NONE, Hint.NONE, 0]], dtype=float)
    return xy, man


def corridor(route_xy: np.ndarray, half_width_m: float) -> np.ndarray:
    """(Q, 2) drivable polygon: the route buffered by half_width_m (round ends)."""
    if not math.isfinite(half_width_m) or half_width_m <= 0:
        raise ValueError(f"corridor: half_width_m must be finite and > 0, got {half_width_m}")
    return np.asarray(LineString(route_xy).buffer(half_width_m).exterior.coords)


# ---- objects: rows of Sample.objects --------------------------------------------------------

def vehicle(x: float, y: float, yaw: float = 0.0, vx: float = 0.0, vy: float = 0.0,
            length: float = 4.5, width: float = 1.9, object_class: int = ObjectClass.VEHICLE,
            object_id: int = 0) -> np.ndarray:
    """One row of Sample.objects."""
    row = np.zeros(OBJECT_COLUMNS)
    row[:] = [x, y, yaw, length, width, 1.5, vx, vy, object_class, object_id]
    return row


def stopped_car(x: float, y: float = 0.0, object_id: int = 7) -> np.ndarray:
    """(1, 10) a stopped vehicle heading east, box centre at (x, y)."""
    return vehicle(x, y, object_id=object_id)[None]


# ---- scenes ---------------------------------------------------------------------------------

def route_scene(scene_id: str, route_xy: np.ndarray, maneuvers: np.ndarray,
                ego_pose: tuple[float, float, float], speed_mps: float,
                objects: np.ndarray | None = None,
                drivable_area: list[np.ndarray] | None = None) -> Scene:
    """A scene on any route: the ego at ego_pose (world x, y, yaw of the rear axle) driving at
    speed_mps along its heading, the objects (O, 10) as they are now (constant velocity after),
    no lanes; drivable_area polygons (default none: a scene for a planner, not the scorer)."""
    objs = (np.zeros((0, OBJECT_COLUMNS)) if objects is None
            else np.asarray(objects, float).reshape(-1, OBJECT_COLUMNS))
    return Scene(scene_id=scene_id, ego_pose=np.asarray(ego_pose, float),
                 ego_state=np.array([speed_mps, 0.0, 0.0, 0.0]), route_xy=route_xy,
                 drivable_area=list(drivable_area or []), objects=objs, maneuvers=maneuvers)


def straight_road_scene(scene_id: str = "straight", speed_mps: float = 10.0,
                        objects: list[np.ndarray] | None = None, road_length_m: float = 300.0,
                        expert: np.ndarray | None = None, accel_mps2: float = 0.0) -> Scene:
    """Two lanes along +x (centerlines y = 0 and y = 3.5), ego at x = 50 in the right lane,
    driving at speed_mps with longitudinal acceleration accel_mps2."""
    lane0 = np.stack([np.linspace(0, road_length_m, 61), np.zeros(61)], -1)
    lane1 = lane0 + [0.0, LANE_WIDTH_M]
    road = np.array([[0, -LANE_WIDTH_M / 2], [road_length_m, -LANE_WIDTH_M / 2],
                     [road_length_m, 1.5 * LANE_WIDTH_M], [0, 1.5 * LANE_WIDTH_M]])
    objs = np.array(objects) if objects else np.zeros((0, OBJECT_COLUMNS))
    return Scene(scene_id=scene_id, ego_pose=np.array([50.0, 0.0, 0.0]),
                 ego_state=np.array([speed_mps, 0.0, accel_mps2, 0.0]), route_xy=lane0,
                 drivable_area=[road], objects=objs, lanes=[lane0, lane1],
                 lane_ids=["e0_0", "e0_1"], expert=expert if expert is not None
                 else straight_plan(speed_mps), tags=["straight"])


def t_junction_scene(route_turns_left: bool = True, speed_mps: float = 6.0,
                     with_expert: bool = False) -> Scene:
    """Ego driving north on x = 0 at y = 20, 10 m before a junction at y = 30..50 with roads to
    the west and east.

    The route turns left (west) or right (east) at the junction: the route centerline is an arc of
    radius 10 m from (0, 30) to (-10, 40) or (10, 40) and continues 100 m. ``with_expert``: the
    expert future follows the route at speed_mps (follow_route_plan)."""
    sign = -1.0 if route_turns_left else 1.0
    approach = np.stack([np.zeros(31), np.linspace(-20, 30, 31)], -1)
    th = np.linspace(0, np.pi / 2, 16)[1:]
    arc = np.stack([sign * (10 - 10 * np.cos(th)), 30 + 10 * np.sin(th)], -1)
    exit_ = np.stack([sign * np.linspace(11, 110, 34), np.full(34, 40.0)], -1)
    route = np.concatenate([approach, arc, exit_])
    w = LANE_WIDTH_M
    south = np.array([[-w, -25], [w, -25], [w, 30], [-w, 30]])
    junction = np.array([[-w - 12, 28], [w + 12, 28], [w + 12, 48], [-w - 12, 48]])
    west = np.array([[-120, 40 - w], [-w - 10, 40 - w], [-w - 10, 40 + w], [-120, 40 + w]])
    east = west * [-1, 1]
    north = np.array([[-w, 46], [w, 46], [w, 150], [-w, 150]])
    lanes = [approach, arc, exit_, exit_ * [-1, 1]]
    ahead, other = ("w_0", "e_0") if route_turns_left else ("e_0", "w_0")
    ids = ["s_0", ":j_0", ahead, other]
    scene = Scene(scene_id=f"tjunction_{'left' if route_turns_left else 'right'}",
                  ego_pose=np.array([0.0, 20.0, np.pi / 2]),
                  ego_state=np.array([speed_mps, 0, 0, 0]), route_xy=route,
                  drivable_area=[south, junction, west, east, north], lanes=lanes, lane_ids=ids,
                  maneuvers=np.array([[40.0 + 15.7 / 2,
                                       Action.TURN_LEFT if route_turns_left else Action.TURN_RIGHT,
                                       Hint.NONE, 0]]),
                  route_s=40.0, tags=["turn"])
    if with_expert:
        scene.expert = follow_route_plan(scene, np.full(FUTURE_POSES, speed_mps))
    return scene


def follow_route_plan(scene: Scene, speeds_mps: np.ndarray) -> np.ndarray:
    """(8, 3) ego-frame plan along the scene's route with the given speed at each pose."""
    s0 = RouteProgress(scene.route_xy, scene.ego_pose, scene.route_s).s_ego
    ds = np.asarray(speeds_mps, float) * FUTURE_DT_S
    poses = resample_polyline(scene.route_xy, s0 + np.cumsum(ds))
    return world_to_ego(poses, scene.ego_pose)


def handmade_suite() -> list[Scene]:
    """The sanity scenes with an expert future each (for `sng-eval handmade` and smoke tests)."""
    scenes = []
    free = straight_road_scene("free_road")
    free.speed_limit_mps = 10.0
    scenes.append(free)
    # Stopped car, 24 m from bumper to bumper: the expert (already braking: the ego state's
    # acceleration is the plan's, as the tracker starts from it) brakes at 2.5 m/s^2 and stands
    # 4 m behind it.
    stopped = straight_road_scene("stopped_car_ahead", objects=[vehicle(80.0, 0.0)],
                                  expert=straight_plan(10.0, -2.5), accel_mps2=-2.5)
    stopped.speed_limit_mps = 10.0
    scenes.append(stopped)
    follow = straight_road_scene("follow_slower_car", objects=[vehicle(75.0, 0.0, vx=8.0)],
                                 expert=straight_plan(10.0, -0.5), accel_mps2=-0.5)
    follow.speed_limit_mps = 10.0
    scenes.append(follow)
    for left in (True, False):
        sc = t_junction_scene(route_turns_left=left, speed_mps=6.0, with_expert=True)
        sc.speed_limit_mps = 6.0
        scenes.append(sc)
    return scenes


def synthetic_camera_image(width: int = 320, height: int = 180) -> np.ndarray:
    """(H, W, 3) uint8 RGB: sky gradient over a grey road, for runs without a renderer."""
    img = np.zeros((height, width, 3), np.uint8)
    rows = np.linspace(0, 1, height // 2)[:, None]
    sky = np.array([110, 160, 230]) * (0.6 + 0.4 * rows[..., None])
    img[: height // 2] = sky.astype(np.uint8)
    img[height // 2:] = 90
    xs = np.arange(width)
    for r in range(height // 2, height):
        half = (r - height // 2) * width / height
        img[r, np.abs(xs - width / 2) < half * 0.05 + 1] = 230
    return img

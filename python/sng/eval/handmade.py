"""Hand-made scenes on a straight two-lane road and a T junction, for the metric sanity tests
and the scorer benchmark. World x east, y north; lanes 3.5 m wide."""

from __future__ import annotations

import numpy as np

from sng.enums import ObjectClass
from sng.eval.route import RouteProgress
from sng.eval.scene import Scene
from sng.geometry import resample_polyline, world_to_ego
from sng.sample import FUTURE_DT_S, FUTURE_POSES, OBJECT_COLUMNS

LANE_WIDTH_M = 3.5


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


def vehicle(x: float, y: float, yaw: float = 0.0, vx: float = 0.0, vy: float = 0.0,
            length: float = 4.5, width: float = 1.9, object_class: int = ObjectClass.VEHICLE,
            object_id: int = 0) -> np.ndarray:
    """One row of Sample.objects."""
    row = np.zeros(OBJECT_COLUMNS)
    row[:] = [x, y, yaw, length, width, 1.5, vx, vy, object_class, object_id]
    return row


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


def t_junction_scene(route_turns_left: bool = True, speed_mps: float = 6.0) -> Scene:
    """Ego driving north on x = 0 at y = 20, 10 m before a junction at y = 30..50 with roads to
    the west and east.

    The route turns left (west) or right (east) at the junction: the route centerline is an arc of
    radius 10 m from (0, 30) to (-10, 40) or (10, 40) and continues 100 m."""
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
    return Scene(scene_id=f"tjunction_{'left' if route_turns_left else 'right'}",
                 ego_pose=np.array([0.0, 20.0, np.pi / 2]),
                 ego_state=np.array([speed_mps, 0, 0, 0]), route_xy=route,
                 drivable_area=[south, junction, west, east, north], lanes=lanes, lane_ids=ids,
                 maneuvers=np.array([[40.0 + 15.7 / 2, 3 if route_turns_left else 4, 1, 0]]),
                 route_s=40.0, tags=["turn"])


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
        sc = t_junction_scene(route_turns_left=left, speed_mps=6.0)
        sc.expert = follow_route_plan(sc, np.full(FUTURE_POSES, 6.0))
        sc.speed_limit_mps = 6.0
        scenes.append(sc)
    return scenes

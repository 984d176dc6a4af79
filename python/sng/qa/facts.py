"""Ground truth of one sample as facts an answer can name: the SNG (from the SNG core, the text the
feature builder writes), the lead vehicle, the vehicles that matter, the ego's traffic light, the
ego's lane, and what the expert's future does (stop, slow down, turn, change lanes).

Privileged (the world's [GT] fields of ``sng.sample.Sample``): used by the grounded annotator to
write answers and by the validator and the evaluation to check them, never by a model.

Frames: ego frame (rear-axle centre, x forward, y left) for positions; "along the route" is arc
length on the route centerline from the ego's localisation. Distances of vehicles are from the
ego's rear axle to the vehicle's box centre [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sng import core
from sng.sample import FUTURE_DT_S, OBJ_CLASS, OBJ_ID, OBJ_VX, OBJ_VY, OBJ_X, OBJ_Y, OBJ_YAW, Sample

# maneuver_t values (sng.maneuver_t; the core's Action / Hint)
A_NONE, A_STRAIGHT, A_LEFT, A_RIGHT, A_UTURN, A_KEEP_LEFT, A_KEEP_RIGHT, A_ROUNDABOUT = range(1, 9)
H_NONE, H_ENTER_HW, H_EXIT_HW, H_TUNNEL, H_LEFT_LANE, H_RIGHT_LANE, H_EXIT, H_MERGE, H_RAMP = \
    range(1, 10)

SCENE_RADIUS_M = 60.0        # [m] vehicles farther than this are not part of the scene
LANE_HALF_WIDTH_M = 1.75     # [m] |lateral from the route| of a vehicle "in our lane"
LEAD_RANGE_M = 60.0          # [m] along the route, the lead vehicle's horizon
LEAD_HEADING_RAD = 1.0       # [rad] a lead vehicle drives the route's direction within this
LIGHT_RANGE_M = 60.0         # [m] along the route, the ego's traffic light's horizon
LIGHT_LATERAL_M = 2.0        # [m] |lateral| of the ego's stop line from the route
LANE_MATCH_M = 1.8           # [m] the ego is on a lane whose centerline is this close
LANE_HEADING_RAD = 0.7       # [rad] ... and whose direction is this close to the ego's
STOPPED_MPS = 0.5            # [m/s] slower than this is standing
BEND_AHEAD_M = 40.0          # [m] along the route, the horizon of route_bend_rad
TURN_RAD = 0.35              # [rad] heading change over the 4 s future that is a turn
SPEED_CHANGE_MPS = 1.0       # [m/s] end speed vs now that is slowing down / speeding up
CLASS_VEHICLE = 1           # object_t.CLASS_VEHICLE (the world has vehicles only)
LIGHT_STATES = ("red", "yellow", "green")   # Sample.traffic_lights state 0, 1, 2


@dataclass
class Vehicle:
    id: int
    x_m: float               # ego frame
    y_m: float
    distance_m: float        # hypot(x, y)
    speed_mps: float
    route_ds_m: float        # along the route from the ego (nan when not near the route)
    route_lateral_m: float   # from the route centerline, left positive (nan when not near)
    same_direction: bool     # drives the route's direction (within LEAD_HEADING_RAD)

    @property
    def in_path(self) -> bool:
        """On the route ahead, in the ego's lane, driving its way."""
        return (math.isfinite(self.route_ds_m) and 0.0 < self.route_ds_m <= LEAD_RANGE_M
                and abs(self.route_lateral_m) < LANE_HALF_WIDTH_M and self.same_direction)

    @property
    def stopped(self) -> bool:
        return self.speed_mps < STOPPED_MPS


@dataclass
class Light:
    state: str               # red | yellow | green
    distance_m: float        # along the route to the stop line


@dataclass
class Lane:
    index_from_right: int    # 0 = rightmost (SUMO lane index)
    count: int               # lanes of the ego's road in its direction

    @property
    def position(self) -> str:
        """only | right | left | middle | second from the right (4+ lanes: by index)."""
        if self.count <= 1:
            return "only"
        if self.index_from_right == 0:
            return "right"
        if self.index_from_right == self.count - 1:
            return "left"
        return "middle"


@dataclass
class Motion:
    """What the expert's future does (the answer's decision is checked against it)."""
    speed_mps: float         # now, hypot(vx, vy)
    end_speed_mps: float     # over the last 0.5 s of the future
    min_speed_mps: float     # slowest 0.5 s step of the future
    travelled_m: float       # path length of the future
    heading_change_rad: float  # yaw of the last future pose
    lane_change: str | None  # "left" | "right" | None (the future moves to another lane of the
    #                          ego's road)

    @property
    def longitudinal(self) -> str:
        """wait | stop | start | slow | accelerate | keep. Stopping (slowing down) anywhere in the
        4 s counts, even when the future drives on after it."""
        v0, v1, vmin = self.speed_mps, self.end_speed_mps, self.min_speed_mps
        if v0 < STOPPED_MPS and self.travelled_m < 1.0:
            return "wait"
        if v0 >= STOPPED_MPS and min(v1, vmin) < STOPPED_MPS:
            return "stop"
        if v0 < 1.0 and v1 >= v0 + SPEED_CHANGE_MPS:
            return "start"
        if v1 <= v0 - SPEED_CHANGE_MPS or vmin <= v0 - 2.5 * SPEED_CHANGE_MPS:
            return "slow"
        if v1 >= v0 + SPEED_CHANGE_MPS:
            return "accelerate"
        return "keep"

    @property
    def turn(self) -> str | None:
        """left | right | None (heading change beyond TURN_RAD over the future)."""
        if self.heading_change_rad > TURN_RAD:
            return "left"
        if self.heading_change_rad < -TURN_RAD:
            return "right"
        return None


@dataclass
class Nav:
    """The SNG's TBT fields (cpp/sng/tbt.h) as ints, and the sentence the model reads."""
    text: str
    current_action: int
    hint: int
    exit_number: int
    distance_m: float
    time_s: float
    next_action: int
    next_hint: int
    next_exit_number: int

    @property
    def nothing_ahead(self) -> bool:
        return self.current_action == A_NONE and self.hint == H_NONE

    @property
    def on_ring(self) -> bool:
        """Inside a roundabout: the current maneuver is its exit (hint only)."""
        return self.current_action == A_NONE and self.hint == H_EXIT


@dataclass
class SceneFacts:
    scene_id: str
    tags: list[str]
    nav: Nav
    motion: Motion
    vehicles: list[Vehicle]          # within SCENE_RADIUS_M, nearest first
    lead: Vehicle | None
    light: Light | None
    lane: Lane | None                # None inside a junction or off every lane
    future: np.ndarray               # (8, 3) ego frame x, y, yaw
    route_bend_rad: float = 0.0      # [rad] |route heading change| over the next BEND_AHEAD_M
    path: np.ndarray | None = None   # (N, 2) the SNG navigation path (ego frame, no noise)

    @property
    def give_way(self) -> bool:
        return "give_way" in self.tags


def _wrap(a: np.ndarray | float) -> np.ndarray | float:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _to_ego(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    d = np.asarray(points, np.float64).reshape(-1, 2) - pose[:2]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=-1)


def _project(points: np.ndarray, line: np.ndarray, line_s: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (Q, 2) onto a polyline (n >= 2, arc lengths line_s): (s, signed lateral left +,
    segment yaw) of the closest point of each."""
    a, b = line[:-1], line[1:]
    ab = b - a
    len2 = np.maximum((ab ** 2).sum(-1), 1e-12)
    ap = points[:, None, :] - a[None]
    t = np.clip((ap * ab[None]).sum(-1) / len2, 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    d2 = ((points[:, None, :] - closest) ** 2).sum(-1)
    k = d2.argmin(axis=1)
    rows = np.arange(len(points))
    seg = ab[k]
    cross = seg[:, 0] * ap[rows, k, 1] - seg[:, 1] * ap[rows, k, 0]
    lateral = np.sign(cross) * np.sqrt(d2[rows, k])
    s = line_s[k] + t[rows, k] * np.sqrt(len2[k])
    return s, lateral, np.arctan2(seg[:, 1], seg[:, 0])


def _lane_of(points: np.ndarray, yaws: np.ndarray, lanes: list[np.ndarray],
             lane_ids: list[str]) -> list[tuple[str, int] | None]:
    """(edge, lane index) of the non-internal lane each world point (Q, 2) heading yaws (Q,) is
    on, or None (inside a junction, off every lane)."""
    segs_a, segs_b, owner = [], [], []
    for i, (lane, lid) in enumerate(zip(lanes, lane_ids)):
        lane = np.asarray(lane, np.float64)
        if lid.startswith(":") or len(lane) < 2 or "_" not in lid:
            continue
        segs_a.append(lane[:-1])
        segs_b.append(lane[1:])
        owner.append(np.full(len(lane) - 1, i))
    out: list[tuple[str, int] | None] = [None] * len(points)
    if not segs_a:
        return out
    a, b, own = np.concatenate(segs_a), np.concatenate(segs_b), np.concatenate(owner)
    ab = b - a
    len2 = np.maximum((ab ** 2).sum(-1), 1e-12)
    ap = points[:, None, :] - a[None]
    t = np.clip((ap * ab[None]).sum(-1) / len2, 0.0, 1.0)
    d = np.sqrt(((ap - t[..., None] * ab[None]) ** 2).sum(-1))
    seg_yaw = np.arctan2(ab[:, 1], ab[:, 0])
    d = np.where(np.abs(_wrap(seg_yaw[None] - yaws[:, None])) < LANE_HEADING_RAD, d, np.inf)
    k = d.argmin(axis=1)
    for q in range(len(points)):
        if d[q, k[q]] <= LANE_MATCH_M:
            edge, _, idx = lane_ids[own[k[q]]].rpartition("_")
            if idx.isdigit():
                out[q] = (edge, int(idx))
    return out


def motion_of(future: np.ndarray, speed_mps: float, lane_change: str | None = None) -> Motion:
    """The Motion of an (8, 3) ego-frame future from the current speed."""
    pts = np.vstack([[0.0, 0.0], np.asarray(future, np.float64)[:, :2]])
    steps = np.hypot(*np.diff(pts, axis=0).T)
    v = steps / FUTURE_DT_S
    return Motion(speed_mps=float(speed_mps), end_speed_mps=float(v[-1]),
                  min_speed_mps=float(v.min()), travelled_m=float(steps.sum()),
                  heading_change_rad=float(future[-1, 2]), lane_change=lane_change)


class FactExtractor:
    """SceneFacts of samples; keeps one core Route per scene (samples of a scene share it)."""

    def __init__(self, params: core.SngParams | None = None) -> None:
        self.params = params or core.SngParams()
        self._routes: dict[str, core.Route] = {}

    def route(self, sample: Sample) -> core.Route:
        r = self._routes.get(sample.scene_id)
        if r is None:
            if len(self._routes) > 64:
                self._routes.clear()
            r = core.Route(np.asarray(sample.route_xy, np.float64),
                           np.asarray(sample.maneuvers, np.float64))
            self._routes[sample.scene_id] = r
        return r

    def __call__(self, sample: Sample) -> SceneFacts:
        route = self.route(sample)
        pose = np.asarray(sample.ego_pose, np.float64)
        speed = float(math.hypot(sample.ego_state[0], sample.ego_state[1]))
        sng = core.ComputeSng(route, pose, speed, float(sample.route_s), self.params)
        tbt = sng.tbt
        nav = Nav(text=sng.text, current_action=int(tbt.current_action), hint=int(tbt.hint),
                  exit_number=int(tbt.exit_number), distance_m=float(tbt.distance_m),
                  time_s=float(tbt.time_s), next_action=int(tbt.next_action),
                  next_hint=int(tbt.next_hint), next_exit_number=int(tbt.next_exit_number))
        s0 = float(sng.localization.s)

        # the route around the ego, for "along the route" and "in our lane"
        cum = np.asarray(route.cumulative_s)
        pts = np.asarray(route.points)
        lo = max(int(np.searchsorted(cum, s0 - 30.0)) - 1, 0)
        hi = min(int(np.searchsorted(cum, s0 + LEAD_RANGE_M + 30.0)) + 1, len(cum))
        line, line_s = pts[lo:hi], cum[lo:hi]
        if len(line) < 2:
            line, line_s = pts[-2:], cum[-2:]

        objs = np.asarray(sample.objects, np.float64).reshape(-1, 10)
        vehicles: list[Vehicle] = []
        if len(objs):
            xy = _to_ego(objs[:, [OBJ_X, OBJ_Y]], pose)
            dist = np.hypot(xy[:, 0], xy[:, 1])
            s_obj, lat, seg_yaw = _project(objs[:, [OBJ_X, OBJ_Y]], line, line_s)
            near = np.abs(lat) < 4.0 * LANE_HALF_WIDTH_M
            same = np.abs(_wrap(objs[:, OBJ_YAW] - seg_yaw)) < LEAD_HEADING_RAD
            for i in np.argsort(dist, kind="stable"):
                if dist[i] > SCENE_RADIUS_M or int(objs[i, OBJ_CLASS]) != CLASS_VEHICLE:
                    continue
                vehicles.append(Vehicle(
                    id=int(objs[i, OBJ_ID]), x_m=float(xy[i, 0]), y_m=float(xy[i, 1]),
                    distance_m=float(dist[i]),
                    speed_mps=float(math.hypot(objs[i, OBJ_VX], objs[i, OBJ_VY])),
                    route_ds_m=float(s_obj[i] - s0) if near[i] else math.nan,
                    route_lateral_m=float(lat[i]) if near[i] else math.nan,
                    same_direction=bool(same[i])))
        in_path = [v for v in vehicles if v.in_path]
        lead = min(in_path, key=lambda v: v.route_ds_m) if in_path else None

        light = None
        tl = np.asarray(sample.traffic_lights, np.float64).reshape(-1, 3)
        if len(tl):
            s_tl, lat_tl, _ = _project(tl[:, :2], line, line_s)
            ds = s_tl - s0
            ok = (ds > 0.0) & (ds <= LIGHT_RANGE_M) & (np.abs(lat_tl) < LIGHT_LATERAL_M)
            if ok.any():
                k = int(np.argmin(np.where(ok, ds, np.inf)))
                light = Light(state=LIGHT_STATES[int(tl[k, 2])], distance_m=float(ds[k]))

        # the ego's lane now and along its future
        future = np.asarray(sample.future, np.float64)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        fut_world = pose[:2] + np.stack([c * future[:, 0] - s * future[:, 1],
                                         s * future[:, 0] + c * future[:, 1]], axis=-1)
        qpts = np.vstack([pose[:2], fut_world])
        qyaw = np.concatenate([[pose[2]], pose[2] + future[:, 2]])
        lanes_at = _lane_of(qpts, qyaw, list(sample.lanes), list(sample.lane_ids))
        lane = None
        lane_change = None
        if lanes_at[0] is not None:
            edge, idx = lanes_at[0]
            count = sum(1 for lid in sample.lane_ids
                        if not lid.startswith(":") and lid.rpartition("_")[0] == edge)
            lane = Lane(index_from_right=idx, count=max(count, idx + 1))
            for later in lanes_at[1:]:
                if later is not None and later[0] == edge and later[1] != idx:
                    lane_change = "left" if later[1] > idx else "right"
                    break
        ahead = np.linspace(s0, min(s0 + BEND_AHEAD_M, route.length), 9)
        yaws = np.array([route.YawAt(float(x)) for x in ahead])
        bend = float(np.max(np.abs(_wrap(yaws - yaws[0]))))
        return SceneFacts(scene_id=sample.scene_id, tags=list(sample.tags), nav=nav,
                          motion=motion_of(future, speed, lane_change), vehicles=vehicles,
                          lead=lead, light=light, lane=lane, future=future,
                          route_bend_rad=bend, path=np.asarray(sng.path.points))

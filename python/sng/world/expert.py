"""The expert driver: follows the route centerline, plans a smooth, jerk-limited speed.

The expert is a pure step function over a small state (arc length, speed, acceleration on the
route) and an environment snapshot (objects, light states at the route's stop lines). It drives
exactly along the route centerline, which already contains early lane changes, so the lateral
motion is as smooth as the centerline; longitudinal motion is a jerk- and acceleration-limited
tracker of the slowest of: the lane speed limit, a curvature speed limit (lateral acceleration
and yaw rate bounds), a comfortable stop before red lights and conflicts, and an IDM gap to the
vehicle ahead. The same code labels the dataset and drives closed loop (``plan``).

One class per responsibility: ``RouteGeometry`` (pose, curvature and speed profile along the
route), ``LateralPolicy`` (centerline, passes of standing obstructions, recoveries),
``GiveWayPolicy`` (lights, roundabout entries, crossing and lead vehicles), ``SpeedPolicy``
(the constraints -> a jerk-limited acceleration, integrated) and ``ExpertDriver``, which
composes them.

Bounds are chosen inside NAVSIM's comfort bounds (``sng.comfort.ComfortBounds``): lon. accel
(-4.05, 2.40) m/s^2, |lon. jerk| < 4.13 m/s^3, |lat. accel| < 4.89 m/s^2, |yaw rate| < 0.95 rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sng.vehicle import EGO
from sng.world.routing import RoutePlan

SIGNAL_BLINKER_RIGHT = 1  # SUMO vehicle signal bit: right indicator
PASS_LOOK_M = 60.0       # [m] a standing car in the lane this far ahead can be passed
PASS_CLEAR_M = 2.0       # [m] along-route clearance to the passed car, both ends
PASS_RAMP_MIN_M = 12.0   # [m] shortest lane-change ramp (from a standstill)
PASS_RAMP_MAX_M = 24.0   # [m] longest; 3 m x speed in between (lat. accel <= ~1.8 m/s^2)
PASS_SPEED = 8.0         # [m/s] speed cap while passing
CURVE_CAP_FRACTION = 0.6  # [-] deceleration of the curve speed cap, as a fraction of brake_onset
PASS_WAIT_S = 5.0        # [s] a car must stand this long before it counts as an obstruction


@dataclass
class ExpertParams:
    max_accel: float = 1.5           # [m/s^2] comfortable acceleration
    comfort_decel: float = 2.0       # [m/s^2] planned deceleration for stops and curves
    max_decel: float = 3.8           # [m/s^2] hardest normal braking (< 4.05)
    emergency_decel: float = 7.0     # [m/s^2] only when a collision is otherwise unavoidable
    max_jerk: float = 3.0            # [m/s^3] (< 4.13 lon. jerk bound)
    emergency_jerk: float = 20.0     # [m/s^3]
    max_lat_accel: float = 3.0       # [m/s^2] curvature speed limit (< 4.89)
    max_yaw_rate: float = 0.8        # [rad/s] curvature speed limit (< 0.95)
    speed_gain: float = 0.8          # [1/s] speed-error to acceleration gain
    approach_decel: float = 1.0      # [m/s^2] speed cap sqrt(2 b d) towards a give-way point
    time_headway: float = 1.5        # [s] IDM time gap
    min_gap: float = 3.0             # [m] standstill gap to the vehicle ahead (bumper to bumper)
    stop_margin: float = 1.5         # [m] front bumper before a stop line
    speed_factor: float = 1.0        # [-] fraction of the speed limit the expert drives
    lookahead_s: float = 3.5         # [s] horizon of the conflict check
    creep_lookahead_s: float = 6.0   # [s] the same for a standing ego (crossing traffic)
    brake_onset: float = 1.3         # [m/s^2] needed deceleration at which braking starts for
    # what the route fixes (curves, red lights, the route's end): where it is known, the stop
    # is planned late and firm enough (1.15 x onset < comfort_decel) to keep the pace
    yield_brake_onset: float = 0.6   # [m/s^2] the same for predicted conflicts (vehicles
    # crossing the corridor, ring traffic, a pass's hold point): early and gentle, since the
    # prediction may change
    lateral_margin: float = 0.4      # [m] clearance beside the ego for the conflict check
    prediction_margin: float = 1.2   # [m] the same for predicted (future) object positions,
    # reached once the object's straight-line prediction has travelled far enough to leave a
    # curve it follows by that much (``prediction_radius``); a standing car keeps lateral_margin
    prediction_radius: float = 15.0  # [m] tightest curve radius a predicted vehicle follows
    crossing_margin_s: float = 1.0   # [s] a crossing vehicle must arrive this long after a
    # creeping ego has cleared its path (rear past it) for the ego to go first
    ring_gap_s: float = 3.0          # [s] gap a vehicle on a roundabout ring must leave to enter
    ring_commit_m: float = 1.0       # [m] front bumper past the give-way line: no more yielding
    ring_clear_m: float = 3.0        # [m] past the ego's length into the ring: conflict cleared
    ring_margin_s: float = 2.0       # [s] spare time after clearing before a ring vehicle arrives
    ring_margin_min_s: float = 0.8   # [s] the same after waiting ring_patience_s at the line
    ring_patience_s: float = 10.0    # [s] waiting time over which the spare time shrinks
    ring_min_speed: float = 4.0      # [m/s] speed assumed for a slower moving ring vehicle
    ego_length: float = EGO.length_m          # [m] (the vehicle, sng.vehicle)
    ego_width: float = EGO.width_m            # [m]
    rear_overhang: float = EGO.rear_overhang_m  # [m] rear bumper to rear axle


@dataclass
class ExpertState:
    s: float                          # [m] rear-axle arc length on the route
    v: float                          # [m/s]
    a: float = 0.0                    # [m/s^2]
    emergency: bool = False           # last step braked harder than the comfort bounds allow
    stopped_for_light: bool = False
    yielding: bool = False
    ring_busy: bool = False           # the ring was busy at the entry ahead (this step)
    ring_wait_s: float = 0.0          # [s] standing at a roundabout entry, ring busy
    lead_gap_m: float = math.inf      # [m] bumper gap to the vehicle ahead in the corridor
    lead_speed: float = 0.0           # [m/s] its speed along the route


@dataclass
class Environment:
    """What the expert sees at one step: objects (world boxes + velocities) and route lights."""
    objects: np.ndarray               # (O, 10) sample.OBJ_* columns
    light_states: dict[int, str] = field(default_factory=dict)  # stop-line index -> 'r'/'y'/'g'
    object_lanes: list[str] | None = None  # SUMO lane id of each object, when known
    object_signals: list[int] | None = None  # SUMO signal bits of each object, when known


class RouteGeometry:
    """Pose, tangent and curvature along a RoutePlan, with a curvature-limited speed profile."""

    def __init__(self, plan: RoutePlan, params: ExpertParams):
        self.plan = plan
        self.s = plan.s
        xy = plan.xy
        d = np.gradient(xy, self.s, axis=0)
        self.yaw = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        # curvature from yaw change, smoothed over ~3 m
        k = np.gradient(self.yaw, self.s)
        w = 7
        if len(k) > w:
            k = np.convolve(np.pad(k, w // 2, mode="edge"), np.ones(w) / w, mode="valid")
        self.kappa = k
        ak = np.maximum(np.abs(k), 1e-4)
        vmax = np.minimum(np.sqrt(params.max_lat_accel / ak), params.max_yaw_rate / ak)
        self.v_profile = np.minimum(plan.speed_limit * params.speed_factor, vmax)

    def pose(self, s: float) -> tuple[float, float, float]:
        s = float(np.clip(s, 0.0, self.s[-1]))
        x = float(np.interp(s, self.s, self.plan.xy[:, 0]))
        y = float(np.interp(s, self.s, self.plan.xy[:, 1]))
        yaw = float(np.interp(s, self.s, self.yaw))
        return x, y, math.atan2(math.sin(yaw), math.cos(yaw))

    def poses(self, s: np.ndarray) -> np.ndarray:
        """(N, 3) world x, y, yaw (wrapped) at arc lengths s (N,): ``pose`` for many at once."""
        s = np.clip(np.asarray(s, dtype=np.float64), 0.0, self.s[-1])
        yaw = np.interp(s, self.s, self.yaw)
        return np.stack([np.interp(s, self.s, self.plan.xy[:, 0]),
                         np.interp(s, self.s, self.plan.xy[:, 1]),
                         np.arctan2(np.sin(yaw), np.cos(yaw))], axis=1)

    def curvature(self, s: float) -> float:
        return float(np.interp(s, self.s, self.kappa))

    def project(self, pts: np.ndarray, s_min: float, s_max: float) -> tuple[np.ndarray, np.ndarray]:
        """Arc length and unsigned distance of points to the route between s_min and s_max."""
        i0 = int(np.searchsorted(self.s, max(s_min, 0.0)))
        i1 = int(np.searchsorted(self.s, min(s_max, self.s[-1]))) + 1
        seg = self.plan.xy[i0:i1]
        if len(seg) == 0:
            return np.full(len(pts), np.inf), np.full(len(pts), np.inf)
        d2 = ((pts[:, None, :] - seg[None, :, :]) ** 2).sum(-1)
        j = d2.argmin(axis=1)
        return self.s[i0 + j], np.sqrt(d2[np.arange(len(pts)), j])

    def locate(self, x: float, y: float, s_min: float, s_max: float) -> tuple[float, float]:
        """Arc length and unsigned distance of one point to the route between s_min and s_max,
        on the segments between the centerline's vertices (``project`` returns the nearest
        vertex: up to half the 0.5 m spacing off, which an ego state must not be)."""
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"RouteGeometry.locate: point must be finite, got ({x}, {y})")
        i0 = max(int(np.searchsorted(self.s, max(s_min, 0.0))) - 1, 0)
        i1 = min(int(np.searchsorted(self.s, min(s_max, self.s[-1]))) + 1, len(self.s) - 1)
        if i1 <= i0:
            return float(self.s[i0]), float(np.hypot(x - self.plan.xy[i0, 0],
                                                     y - self.plan.xy[i0, 1]))
        a = self.plan.xy[i0:i1]
        ab = self.plan.xy[i0 + 1:i1 + 1] - a
        ap = np.array([x, y]) - a
        seg2 = np.maximum((ab * ab).sum(1), 1e-12)
        u = np.clip((ap * ab).sum(1) / seg2, 0.0, 1.0)
        d = np.hypot(*(ap - u[:, None] * ab).T)
        j = int(d.argmin())
        return float(self.s[i0 + j] + u[j] * (self.s[i0 + j + 1] - self.s[i0 + j])), float(d[j])


@dataclass(frozen=True)
class LaneShift:
    """A pass of a standing obstruction: the ego's lateral offset from the route centerline
    ramps (half cosine) from 0 at s0 to d at s1, holds to s2, ramps back to 0 at s3 (rear-axle
    arc lengths, m; d > 0 = left)."""
    s0: float
    s1: float
    s2: float
    s3: float
    d: float

    def offset(self, s: float) -> tuple[float, float]:
        """Offset [m] and its slope d(offset)/ds at arc length s."""
        for a, b, sign in ((self.s0, self.s1, 1.0), (self.s2, self.s3, -1.0)):
            if a <= s < b:
                u = (s - a) / (b - a)
                lat = (1 - math.cos(math.pi * u)) / 2
                slope = math.pi * math.sin(math.pi * u) / (2 * (b - a))
                return (self.d * lat, self.d * slope) if sign > 0 else (
                    self.d * (1 - lat), -self.d * slope)
        return (self.d, 0.0) if self.s1 <= s < self.s2 else (0.0, 0.0)


@dataclass(frozen=True)
class Recovery:
    """The expert's way back to the route centerline from a displaced pose: at arc length s0
    the ego is d0 [m] left of the centerline (right < 0) with a heading error psi0 [rad] (ccw
    > 0); the lateral offset follows the quintic that starts there with zero lateral curvature
    and meets the centerline at s0 + length with zero slope and curvature (minimum-jerk
    shape), then stays 0. Same ``offset`` interface as ``LaneShift``: ``ExpertDriver.pose(s,
    shift=recovery)`` gives the poses, the speed along the route stays the expert's."""
    s0: float
    length: float
    d0: float
    psi0: float

    def offsets(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Offsets [m] and slopes d(offset)/ds at arc lengths s (arrays)."""
        s = np.asarray(s, dtype=np.float64)
        u = np.clip((s - self.s0) / self.length, 0.0, 1.0)
        m0 = math.tan(self.psi0) * self.length
        h0 = 1 - 10 * u ** 3 + 15 * u ** 4 - 6 * u ** 5
        h1 = u - 6 * u ** 3 + 8 * u ** 4 - 3 * u ** 5
        dh0 = -30 * u ** 2 + 60 * u ** 3 - 30 * u ** 4
        dh1 = 1 - 18 * u ** 2 + 32 * u ** 3 - 15 * u ** 4
        off = self.d0 * h0 + m0 * h1
        slope = (self.d0 * dh0 + m0 * dh1) / self.length
        before = s <= self.s0  # before the start: the displaced pose, held
        return np.where(before, self.d0, off), np.where(before, math.tan(self.psi0), slope)

    def offset(self, s: float) -> tuple[float, float]:
        """Offset [m] and its slope d(offset)/ds at arc length s."""
        off, slope = self.offsets(np.array([s]))
        return float(off[0]), float(slope[0])


class LateralPolicy:
    """Where across the route the expert drives: on the route centerline (which already holds
    the early lane changes), shifted to the lane on the left to pass a car standing in its lane
    (``LaneShift``), or back from a displaced pose (``Recovery``, given per call)."""

    def __init__(self, geo: RouteGeometry, params: ExpertParams, net=None) -> None:
        self.geo = geo
        self.plan = geo.plan
        self.params = params
        self.net = net                        # RoadNetwork: lets the expert pass obstructions
        self.shift: LaneShift | None = None   # committed pass of a standing obstruction
        self.hold_front_s: float | None = None  # wait here (front bumper) for a free lane
        self._standing_since: dict[int, float] = {}  # object id -> time it was first seen still

    def front(self, s: float) -> float:
        """[m] arc length of the front bumper when the rear axle is at s."""
        return s + self.params.ego_length - self.params.rear_overhang

    def offset(self, s: float) -> float:
        return self.shift.offset(s)[0] if self.shift is not None else 0.0

    def pose(self, s: float, shift: LaneShift | Recovery | None = None
             ) -> tuple[float, float, float]:
        """World pose of the rear axle at arc length s, with the lateral offset of a pass (or
        of ``shift``, when given)."""
        x, y, yaw = self.geo.pose(s)
        shift = shift if shift is not None else self.shift
        if shift is None:
            return x, y, yaw
        off, slope = shift.offset(s)
        yaw2 = yaw + math.atan(slope)
        return (x - off * math.sin(yaw), y + off * math.cos(yaw),
                math.atan2(math.sin(yaw2), math.cos(yaw2)))

    def poses(self, s: np.ndarray, shift: Recovery | None = None) -> np.ndarray:
        """(N, 3) world poses of the rear axle at arc lengths s (N,), shifted laterally by
        ``shift`` (anything with ``offsets(s) -> (offset, slope)`` arrays) when given; the
        same as ``pose`` one by one."""
        base = self.geo.poses(s)
        if shift is None:
            return base
        off, slope = shift.offsets(np.asarray(s, dtype=np.float64))
        yaw = base[:, 2]
        yaw2 = yaw + np.arctan(slope)
        return np.stack([base[:, 0] - off * np.sin(yaw), base[:, 1] + off * np.cos(yaw),
                         np.arctan2(np.sin(yaw2), np.cos(yaw2))], axis=1)

    def lateral(self, pts: np.ndarray, s_pts: np.ndarray) -> np.ndarray:
        """Signed lateral position (left > 0) of points from the route at their arc lengths."""
        sq = np.minimum(s_pts, self.geo.s[-1])
        rx = np.interp(sq, self.geo.s, self.plan.xy[:, 0])
        ry = np.interp(sq, self.geo.s, self.plan.xy[:, 1])
        yaw = np.interp(sq, self.geo.s, self.geo.yaw)
        return -(pts[..., 0] - rx) * np.sin(yaw) + (pts[..., 1] - ry) * np.cos(yaw)

    def update(self, st: ExpertState, env: Environment, t: float | None = None) -> None:
        """Plan a pass of a car standing in the route's lane (for PASS_WAIT_S: not one that just
        braked) when the lane to its left is free; until then, hold far enough behind it to
        start the pass from a standstill. ``t`` [s] is the time of ``env`` (None: no wait)."""
        p = self.params
        self.hold_front_s = None
        objs = env.objects
        if t is not None:
            standing = {int(o[9]) for o in objs if math.hypot(o[6], o[7]) < 0.5}
            self._standing_since = {i: self._standing_since.get(i, t) for i in standing}
        if self.shift is not None and st.s > self.shift.s3:
            self.shift = None
        if self.shift is not None or self.net is None or env.object_lanes is None:
            return
        if len(objs) == 0:
            return
        front = self.front(st.s)
        s_o, _ = self.geo.project(objs[:, :2], st.s - 60.0, front + PASS_LOOK_M)
        lat = self.lateral(objs[:, :2], s_o)
        speed = np.hypot(objs[:, 6], objs[:, 7])
        half = objs[:, 3] / 2
        cand = [o for o in range(len(objs))
                if speed[o] < 0.5 and abs(lat[o]) < 1.0 and s_o[o] - half[o] > front
                and s_o[o] - front < PASS_LOOK_M and not env.object_lanes[o].startswith(":")]
        if not cand:
            return
        o = min(cand, key=lambda k: s_o[k])
        rear, front_o = s_o[o] - half[o], s_o[o] + half[o]
        lane = env.object_lanes[o]
        left = self.net.left_neighbour(lane)
        if left is None:
            return
        # a queue (a car right in front of it) is traffic, not an obstruction
        in_lane = np.abs(lat) < 1.0
        if np.any(in_lane & (s_o > front_o) & (s_o - half < front_o + 12.0)):
            return
        hold = rear - PASS_RAMP_MIN_M - PASS_CLEAR_M
        if t is not None and t - self._standing_since.get(int(objs[o, 9]), t) < PASS_WAIT_S:
            if front < hold:
                self.hold_front_s = hold  # wait where a pass can start, should it stay
            return
        d = (self.net.lanes[lane].width + self.net.lanes[left].width) / 2
        reach = p.ego_length - p.rear_overhang
        s1 = rear - PASS_CLEAR_M - reach
        s2 = front_o + p.rear_overhang + PASS_CLEAR_M
        s3 = s2 + PASS_RAMP_MAX_M
        nxt = [a for a, _ in self.plan.junctions if a > rear]
        limit = min(nxt) if nxt else self.geo.s[-1]
        if s3 + reach > limit - 2.0:
            return  # no room to return to the route's lane before the junction
        # ramp length for the current speed (a shorter one would exceed the lateral comfort)
        ramp = float(np.clip(3.0 * st.v, PASS_RAMP_MIN_M, PASS_RAMP_MAX_M))
        s0 = max(s1 - ramp, st.s)
        in_target = np.abs(lat - d) < 2.2
        busy = np.any(in_target & (s_o > st.s - 40.0) & (s_o < s3 + 15.0))
        if busy or s1 - s0 < ramp - 1e-6:
            self.hold_front_s = hold
            return
        self.shift = LaneShift(s0, s1, s2, s3, d)


# [m] front bumper short of a red stop line where an emergency stop for it must end
RED_LINE_MARGIN_M = 0.3


class GiveWayPolicy:
    """What the expert must yield to or stay behind: red and yellow lights at the route's stop
    lines, vehicles on a roundabout ring near its entry, vehicles about to cross its corridor,
    and the vehicle ahead in its corridor (the speed policy follows it with the IDM)."""

    def __init__(self, geo: RouteGeometry, params: ExpertParams, lateral: LateralPolicy) -> None:
        self.geo = geo
        self.plan = geo.plan
        self.params = params
        self.lateral = lateral                # the corridor follows a pass
        self.ring_stop_distance = 0.0         # [m] front bumper -> give-way line (ring_busy)

    def light_stops(self, st: ExpertState, env: Environment) -> list[float]:
        """[m] front bumper -> stop position of each red (or yellow, stoppable at comfort)
        light ahead that the ego can still stop for."""
        p = self.params
        front = self.lateral.front(st.s)
        out = []
        for idx, (s_line, _, _) in enumerate(self.plan.stop_lines):
            if s_line < front or s_line - front > 150.0:
                continue  # passed (the front is over the line) or out of reach
            # < 0 when the ego stopped inside the margin (the tracker's lag overshoots the
            # target): the light still holds it; only the front over the line lets it go
            d = s_line - p.stop_margin - front
            state = env.light_states.get(idx, "g")
            need = st.v * st.v / (2 * max(d, 0.1))
            red = state == "r" or (state == "y" and need < p.comfort_decel)
            if red and (need < p.max_decel or st.v < 1.0):
                out.append(d)
        return out

    def red_too_close(self, st: ExpertState, env: Environment) -> bool:
        """A red light ahead that ``light_stops`` lets go (normal braking cannot stop before
        the stop margin) but emergency braking still stops before the line itself, its front
        RED_LINE_MARGIN_M short of it: the expert brakes hard rather than run the red. The
        expert's own drive seldom meets it (a light it passes turned yellow far enough ahead);
        a planner creeping up to a red line meets it often (sng.eval.onpolicy labels those)."""
        p = self.params
        front = self.lateral.front(st.s)
        # emergency stopping distance: the jerk ramp to emergency_decel, then constant decel
        ramp_s = (max(st.a, 0.0) + p.emergency_decel) / p.emergency_jerk
        stop_m = st.v * ramp_s / 2.0 + st.v * st.v / (2.0 * p.emergency_decel)
        for idx, (s_line, _, _) in enumerate(self.plan.stop_lines):
            d_line = s_line - front
            if d_line <= 0.0 or env.light_states.get(idx, "g") != "r":
                continue
            d = d_line - p.stop_margin
            if st.v < 1.0 or st.v * st.v / (2 * max(d, 0.1)) < p.max_decel:
                continue  # light_stops holds it
            if stop_m <= d_line - RED_LINE_MARGIN_M:
                return True
        return False

    def obstacles(self, st: ExpertState, env: Environment) -> tuple[float, float, bool]:
        """(gap to the nearest obstacle ahead [m], its speed along the route, is a crossing)."""
        p = self.params
        objs = env.objects
        if len(objs) == 0:
            return math.inf, 0.0, False
        front = self.lateral.front(st.s)
        v_pred = max(st.v, 3.0)
        reach = front + v_pred * p.lookahead_s + 15.0
        best_gap, best_v, crossing = math.inf, 0.0, False
        # a creeping ego needs longer to get out of a crossing vehicle's way (up to ~4 s from a
        # standstill): it looks further ahead in time, up to creep_lookahead_s when standing;
        # not before a roundabout entry, where ring_busy gives way to the ring and the
        # straight predictions of the ring's traffic and of the other arms' cross the ring
        creep = st.v < v_pred and not self._rings_ahead(st.s, reach)
        slow = min(max(1.0 - st.v / v_pred, 0.0), 1.0) if creep else 0.0
        horizon = p.lookahead_s + slow * max(p.creep_lookahead_s - p.lookahead_s, 0.0)
        times = np.arange(0.0, horizon + 1e-9, 0.5)
        pos = objs[:, None, :2] + objs[:, None, 6:8] * times[None, :, None]   # (O, T, 2)
        s_obj, dist = self.geo.project(pos.reshape(-1, 2), st.s - 5.0, reach)
        s_obj, dist = s_obj.reshape(pos.shape[:2]), dist.reshape(pos.shape[:2])
        if self.lateral.shift is not None:
            # the corridor follows the pass: distance from the shifted path at each point
            off = np.vectorize(self.lateral.offset)(s_obj)
            dist = np.where(np.isfinite(s_obj), np.abs(self.lateral.lateral(pos, s_obj) - off),
                            dist)
        yaw_r = np.interp(np.minimum(s_obj, self.geo.s[-1]), self.geo.s, self.geo.yaw)
        rel = objs[:, 2:3] - yaw_r
        # half extent of each object across the route direction
        across = np.abs(np.sin(rel)) * objs[:, 3:4] / 2 + np.abs(np.cos(rel)) * objs[:, 4:5] / 2
        along = np.abs(np.cos(rel)) * objs[:, 3:4] / 2 + np.abs(np.sin(rel)) * objs[:, 4:5] / 2
        # predictions are straight lines while vehicles follow curves: widen the future corridor
        # by how far a vehicle on a curve of radius prediction_radius leaves its straight line
        # after travelling d (d^2 / 2R), up to prediction_margin. A standing or slow car (one
        # waiting in the next lane) is where it is: its margin stays the present one.
        speed = np.hypot(objs[:, 6], objs[:, 7])
        travel = speed[:, None] * times[None, :]                              # (O, T)
        margin = np.minimum(p.lateral_margin + travel ** 2 / (2.0 * p.prediction_radius),
                            max(p.prediction_margin, p.lateral_margin))
        inside = dist < p.ego_width / 2 + across + margin
        route_edges = self._edges_ahead(st.s, reach)
        for o in np.nonzero(inside.any(axis=1))[0]:
            if env.object_lanes is not None:
                lane = env.object_lanes[o]
                edge = lane.rsplit("_", 1)[0]
                if not lane.startswith(":") and edge not in route_edges and speed[o] < 0.5:
                    continue  # parked / waiting on another road (e.g. a ramp beside the lane)
                if not lane.startswith(":") and edge not in route_edges:
                    inside[o, 0] = False  # on another road now: at most a future crossing
                    if not inside[o].any():
                        continue
            if inside[o, 0]:
                rear_edge = s_obj[o, 0] - along[o, 0]
                if rear_edge < st.s - p.rear_overhang:   # beside or behind the ego
                    continue
                v_along = objs[o, 6] * math.cos(yaw_r[o, 0]) + objs[o, 7] * math.sin(yaw_r[o, 0])
                gap = rear_edge - front
                if gap < best_gap:
                    best_gap, best_v, crossing = gap, max(v_along, 0.0), False
                continue
            # a vehicle that will cross (or come along) the corridor: yield if the ego would be
            # where it is when it is there. Where it enters the (widened) corridor is a meeting
            # point, and so is every later step where it is right on the ego's path (within the
            # present margin): an oncoming vehicle that drifts across first enters the corridor
            # far ahead, where the ego is much later, and meets the ego only at a later step
            # (a vehicle in the next lane, 3 m off, is not on the path). Those later steps count
            # for a creeping ego (< v_pred), which is about to move into such a path
            ks = np.nonzero(inside[o])[0]
            on_path = dist[o] < p.ego_width / 2 + across[o] + p.lateral_margin
            later = [k for k in ks[1:] if on_path[k]] if creep else []
            for k in [ks[0], *later]:
                d_k = s_obj[o, k] - along[o, k] - front
                if d_k < 0.5 or d_k >= best_gap:
                    continue  # the ego is already past that point, or a nearer one is known
                t_ego = d_k / v_pred
                # it must come 1.5 s after the ego's front; from a creep (< v_pred) the ego is
                # out of its way far later: once the rear has passed the object's far side,
                # accelerating at max_accel, plus crossing_margin_s
                late = t_ego + 1.5
                if creep:
                    clear_m = d_k + p.ego_length + 2.0 * along[o, k]
                    t_clear = (math.sqrt(st.v * st.v + 2.0 * p.max_accel * clear_m) - st.v
                               ) / p.max_accel
                    late = max(late, t_clear + p.crossing_margin_s)
                if t_ego - 1.5 < times[k] < late:
                    best_gap, best_v, crossing = d_k, 0.0, True
        return best_gap, best_v, crossing

    def ring_busy(self, st: ExpertState, env: Environment) -> bool:
        """Give way at a roundabout entry: a vehicle on the ring is near the entry point (the
        distance to stop at is then ``ring_stop_distance``)."""
        p = self.params
        if env.object_lanes is None or len(env.objects) == 0:
            return False
        front = self.lateral.front(st.s)
        for s_e, edges, nodes in self.plan.roundabout_entries:
            d = s_e - p.stop_margin - front
            if not -p.ring_commit_m < d < 40.0:
                continue
            self.ring_stop_distance = d
            if d < 0.5 and st.v * st.v / (2.0 * p.max_decel) > d + p.ring_commit_m:
                return False  # committed: too fast to stop before the ring lane
            # gap needed: time to clear the conflict zone from the current speed, plus a margin
            clear_m = p.stop_margin + p.ego_length + p.ring_clear_m - min(d, 0.0)
            t_clear = (-st.v + math.sqrt(st.v * st.v + 2.0 * p.max_accel * clear_m)) / p.max_accel
            # impatience, as drivers (and SUMO's junction model) show: a long wait at a busy
            # ring accepts a smaller, still safe, spare time
            patience = min(st.ring_wait_s / p.ring_patience_s, 1.0)
            margin = p.ring_margin_s - patience * (p.ring_margin_s - p.ring_margin_min_s)
            need_s = max(p.ring_gap_s, t_clear + margin)
            entry = np.array(self.geo.pose(s_e)[:2])
            signals = env.object_signals or [0] * len(env.objects)
            for o, lane, sig in zip(env.objects, env.object_lanes, signals):
                edge = lane.rsplit("_", 1)[0]
                node = lane[1:].rsplit("_", 2)[0] if lane.startswith(":") else ""
                if edge not in edges and node not in nodes:
                    continue
                if sig & SIGNAL_BLINKER_RIGHT:
                    # leaving the ring at its next exit, which it reaches before this entry
                    # (right-hand traffic: an arm's exit lane comes before its entry lane)
                    continue
                rel = entry - o[:2]
                dist = float(np.hypot(*rel))
                speed = float(np.hypot(o[6], o[7]))
                approaching = float(np.dot(o[6:8], rel)) > 0.0
                # a ring vehicle may speed up meanwhile: assume at least ring_min_speed
                if dist < 8.0 or (dist < 45.0 and speed > 0.5 and approaching
                                  and dist / max(speed, p.ring_min_speed) < need_s):
                    return True
        return False

    def _rings_ahead(self, s: float, reach: float) -> bool:
        """Whether a roundabout entry of the route is within reach (or just behind: the ego
        may still be at it)."""
        return any(s - 10.0 <= s_e <= reach + 10.0 for s_e, _, _ in self.plan.roundabout_entries)

    def _edges_ahead(self, s: float, reach: float) -> set[str]:
        return {lid.rsplit("_", 1)[0] for s0, s1, lid in self.plan.lane_at
                if s1 >= s - 10.0 and s0 <= reach + 10.0}


class SpeedPolicy:
    """How fast the expert drives: the slowest of the curve speed profile, a stop at the
    route's end, the give-way policy's stops (lights, ring entries, crossing vehicles, a pass's
    hold point) and the IDM behind the vehicle ahead; tracked with limited jerk and
    acceleration (``step``)."""

    def __init__(self, geo: RouteGeometry, params: ExpertParams, dt: float,
                 lateral: LateralPolicy, give_way: GiveWayPolicy) -> None:
        self.geo = geo
        self.params = params
        self.dt = dt
        self.lateral = lateral
        self.give_way = give_way

    def brake_for(self, st: ExpertState, d: float, v_c: float,
                  onset: float | None = None) -> float:
        """Acceleration that reaches speed v_c in d metres (constant decel), or +inf if not needed.

        Braking starts once the needed deceleration reaches ``onset`` (default ``brake_onset``)
        so the jerk-limited tracker has time to build it up; it never asks for more than
        ``max_decel`` unless the constraint is closer than a comfortable stop (then the caller
        flags an emergency).
        """
        p = self.params
        onset = p.brake_onset if onset is None else onset
        if st.v <= v_c:
            return math.inf
        if d <= 0.05:
            return -p.max_decel
        a_req = (v_c * v_c - st.v * st.v) / (2.0 * d)
        if a_req > -onset:
            return math.inf
        # a little firmer than needed, to absorb the jerk-limited build-up
        return a_req * 1.15

    def approach(self, st: ExpertState, d: float, onset: float | None = None) -> float:
        """Acceleration towards a stop d metres ahead that also holds a standing ego there.

        ``brake_for`` only brakes a moving ego; standing (or creeping) before a give-way point
        the ego would otherwise accelerate towards it and then have to brake hard within a few
        metres. The speed cap sqrt(2 b d) (b = the larger of ``approach_decel`` and the braking
        ``onset``, which the cap must not undercut) lets it creep up slowly.
        """
        p = self.params
        onset = p.brake_onset if onset is None else onset
        v_cap = math.sqrt(2.0 * max(p.approach_decel, onset) * max(d, 0.0))
        return min(self.brake_for(st, d, 0.0, onset), p.speed_gain * (v_cap - st.v))

    def curve_accel(self, st: ExpertState) -> float:
        """Acceleration from the curve speed profile ahead: brake once a slower curve needs
        ``brake_onset``, and cruise towards the slowest of the local limit and the braking
        curve sqrt(v_c^2 + 2 b d) of every curve ahead (b = CURVE_CAP_FRACTION x brake_onset),
        so that the ego does not accelerate
        up to a curve it must then brake for (a speed peak within the 4 s the scorer's tracker
        overshoots, beyond the comfort bounds)."""
        p = self.params
        # far enough for the braking curves a little above the current speed (the ego might
        # accelerate to it meanwhile)
        horizon = (st.v + 3.0) ** 2 / (2 * p.brake_onset) + 10.0
        i0 = int(np.searchsorted(self.geo.s, st.s))
        i1 = int(np.searchsorted(self.geo.s, st.s + horizon)) + 1
        vp = self.geo.v_profile[i0:i1]
        if len(vp) == 0:
            return -p.max_decel
        d = np.maximum(self.geo.s[i0:i1] - st.s, 0.05)
        a = math.inf
        over = vp < st.v
        if np.any(over):
            a_req = (vp[over] ** 2 - st.v ** 2) / (2.0 * d[over])
            worst = float(a_req.min())
            if worst <= -p.brake_onset or d[over].min() < 1.0:
                a = worst * 1.15
        # cruise towards the local limit, capped by the braking curves of the curves ahead
        # (at CURVE_CAP_FRACTION of the onset: the cap, tracked with the speed gain's lag, leads
        # into the braking smoothly instead of the onset switching it on at full strength)
        b_cap = CURVE_CAP_FRACTION * p.brake_onset
        v_target = min(float(vp[0]), float(np.sqrt(vp ** 2 + 2.0 * b_cap * d).min()))
        a_cruise = p.speed_gain * (v_target - st.v)
        return min(a, a_cruise)

    def desired_accel(self, st: ExpertState, env: Environment) -> tuple[float, bool]:
        """(acceleration [m/s^2], emergency) the constraints ask for now; notes on ``st`` what
        this step saw (yielding, ring busy, stopped for a light, the lead vehicle)."""
        p = self.params
        st.yielding = False
        a = self.curve_accel(st)
        front = self.lateral.front(st.s)
        # destination: stop at the route end
        a = min(a, self.brake_for(st, self.geo.s[-1] - 2.0 - front, 0.0))
        stops = self.give_way.light_stops(st, env)
        for d in stops:
            # approach, not brake_for: a standing ego whose queue moves up must creep towards
            # a red line, not accelerate and then fail to stop before it
            a = min(a, self.approach(st, d))
            if d < 0.5:
                a = min(a, -p.max_decel)
        stopped_light = bool(stops)
        st.ring_busy = self.give_way.ring_busy(st, env)
        if st.ring_busy:
            d = self.give_way.ring_stop_distance
            if st.v * st.v / (2 * max(d, 0.1)) < p.max_decel or st.v < 1.0:
                a = min(a, self.approach(st, d, p.yield_brake_onset))
                if d < 0.5:
                    a = min(a, -p.max_decel)
                st.yielding = True
        lat = self.lateral
        if lat.hold_front_s is not None:
            a = min(a, self.approach(st, lat.hold_front_s - front, p.yield_brake_onset))
        if lat.shift is not None and lat.shift.s0 - 20.0 < st.s < lat.shift.s3:
            a = min(a, p.speed_gain * (PASS_SPEED - st.v))
        gap, v_lead, crossing = self.give_way.obstacles(st, env)
        emergency = False
        if math.isfinite(gap):
            if crossing:
                a = min(a, self.approach(st, gap - p.min_gap, p.yield_brake_onset))
            else:
                v0 = max(float(np.interp(st.s, self.geo.s, self.geo.v_profile)), 0.1)
                s_star = p.min_gap + st.v * p.time_headway + st.v * (st.v - v_lead) / (
                    2 * math.sqrt(p.max_accel * p.comfort_decel))
                a_idm = p.max_accel * (1 - (st.v / v0) ** 4 - (max(s_star, 0) / max(gap, 0.1)) ** 2)
                a = min(a, a_idm)
            # emergency: even max_decel cannot avoid reaching the obstacle
            # (a predicted crossing point already carries the prediction margin)
            closing = st.v - (0.0 if crossing else v_lead)
            margin = 0.0 if crossing else 0.5
            if closing > 0 and gap - margin < closing * closing / (2 * p.max_decel):
                emergency = True
        if self.give_way.red_too_close(st, env):
            a, emergency, stopped_light = -p.emergency_decel, True, True
        st.stopped_for_light = stopped_light
        st.yielding = st.yielding or (crossing and math.isfinite(gap))
        st.lead_gap_m, st.lead_speed = (gap, v_lead) if not crossing else (math.inf, 0.0)
        return a, emergency

    def step(self, st: ExpertState, a_des: float, emergency: bool) -> ExpertState:
        """The next state: ``a_des`` through the jerk and acceleration limits (the emergency
        ones when ``emergency``), integrated over dt, never reversing."""
        p = self.params
        if emergency:
            a_lo, a_hi, jerk = -p.emergency_decel, p.max_accel, p.emergency_jerk
        else:
            a_lo, a_hi, jerk = -p.max_decel, p.max_accel, p.max_jerk
        if not emergency and a_des < 0.0:
            # soft stop: a deceleration that fades out at the jerk limit as the speed reaches 0
            a_des = max(a_des, -math.sqrt(2.0 * p.max_jerk * max(st.v, 0.0)))
        a = float(np.clip(a_des, st.a - jerk * self.dt, st.a + jerk * self.dt))
        a = float(np.clip(a, a_lo, a_hi))
        if st.v <= 0.05 and a < 0:
            # standing still: hold, and let the acceleration relax at the jerk limit
            a = min(0.0, st.a + p.max_jerk * self.dt) if st.a < 0 else 0.0
            v = 0.0
            ds = 0.0
        else:
            v = st.v + a * self.dt
            if v < 0.0:
                ds = st.v * st.v / (2 * -a) if a < 0 else 0.0
                v = 0.0
            else:
                ds = (st.v + v) / 2 * self.dt
        s = min(st.s + ds, float(self.geo.s[-1]))
        waiting = st.ring_busy and st.v < 0.5
        out = ExpertState(s=s, v=v, a=a, emergency=emergency,
                          ring_wait_s=st.ring_wait_s + self.dt if waiting else 0.0)
        out.stopped_for_light, out.yielding = st.stopped_for_light, st.yielding
        # what this step saw (sample tags); the next step recomputes all of them before use
        out.ring_busy, out.lead_gap_m, out.lead_speed = st.ring_busy, st.lead_gap_m, st.lead_speed
        return out


class ExpertDriver:
    """The expert: a step function over ``ExpertState`` composed of three policies, lateral
    (``LateralPolicy``: centerline, passes), give-way (``GiveWayPolicy``: lights, ring entries,
    crossing and lead vehicles) and speed (``SpeedPolicy``: the constraints -> a jerk-limited
    acceleration). The same code labels the dataset and drives the closed loop."""

    def __init__(self, plan: RoutePlan, params: ExpertParams | None = None, dt: float = 0.1,
                 net=None):
        self.params = params or ExpertParams()
        self.geo = RouteGeometry(plan, self.params)
        self.plan = plan
        self.dt = dt
        self.lateral = LateralPolicy(self.geo, self.params, net)
        self.give_way = GiveWayPolicy(self.geo, self.params, self.lateral)
        self.speed = SpeedPolicy(self.geo, self.params, dt, self.lateral, self.give_way)

    @property
    def shift(self) -> LaneShift | None:
        """The committed pass of a standing obstruction (LateralPolicy.shift)."""
        return self.lateral.shift

    @property
    def hold_front_s(self) -> float | None:
        """Where the front bumper waits for a free lane to pass (LateralPolicy.hold_front_s)."""
        return self.lateral.hold_front_s

    def offset(self, s: float) -> float:
        return self.lateral.offset(s)

    def pose(self, s: float, shift: LaneShift | Recovery | None = None
             ) -> tuple[float, float, float]:
        """World pose of the rear axle at arc length s (LateralPolicy.pose)."""
        return self.lateral.pose(s, shift)

    def poses(self, s: np.ndarray, shift: Recovery | None = None) -> np.ndarray:
        """(N, 3) world poses of the rear axle at arc lengths s (LateralPolicy.poses)."""
        return self.lateral.poses(s, shift)

    def update_shift(self, st: ExpertState, env: Environment, t: float | None = None) -> None:
        """Plan or end a pass of a standing obstruction (LateralPolicy.update)."""
        self.lateral.update(st, env, t)

    def desired_accel(self, st: ExpertState, env: Environment) -> tuple[float, bool]:
        return self.speed.desired_accel(st, env)

    def step(self, st: ExpertState, env: Environment) -> ExpertState:
        a_des, emergency = self.speed.desired_accel(st, env)
        return self.speed.step(st, a_des, emergency)

    def kinematics(self, st: ExpertState) -> dict[str, float]:
        """World pose and ego-frame motion of the rear axle at a state."""
        x, y, yaw = self.pose(st.s)
        k = self.geo.curvature(st.s)
        return {"x": x, "y": y, "yaw": yaw, "vx": st.v, "vy": 0.0, "ax": st.a,
                "ay": st.v * st.v * k, "yaw_rate": st.v * k}

    def rollout(self, st: ExpertState, env: Environment, horizon_s: float = 4.0
                ) -> list[ExpertState]:
        """Future states every dt, objects moving at constant velocity, lights unchanged."""
        out, cur = [], st
        objs = env.objects.copy()
        for _ in range(int(round(horizon_s / self.dt))):
            cur = self.step(cur, Environment(objs, env.light_states, env.object_lanes,
                                             env.object_signals))
            objs = objs.copy()
            objs[:, 0:2] += objs[:, 6:8] * self.dt
            out.append(cur)
        return out

"""SUMO background traffic through libsumo, with the ego as an external vehicle placed each step.

libsumo runs one simulation per process: a second ``TrafficSim`` in the same process closes the
first. Use one process per world (``multiprocessing``) to run several.
"""

from __future__ import annotations

import math
import random

import libsumo
import numpy as np

from sng.enums import ObjectClass
from sng.vehicle import EGO
from sng.world.maps import sumo_binary, sumo_seed
from sng.world.network import RoadNetwork

EGO_ID = "ego"
STEP_S = 0.1  # [s] simulation step
INSERT_CLEARANCE_M = 60.0  # [m] new vehicles enter on lanes starting at least this far away
CONTEXT_RADIUS_M = 100.0  # [m] vehicles reported around the ego
STAGE_CLEAR_M = 40.0     # [m] background vehicles this close to a staged vehicle are removed
STAGE_INSERT_STEPS = 20  # [-] steps a staged vehicle may wait for its insertion

_active: list[TrafficSim] = []


def sumo_angle_to_yaw(angle_deg: float) -> float:
    """SUMO heading (deg, 0 = north, clockwise) to yaw (rad, 0 = east, counter-clockwise)."""
    return math.atan2(math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg)))


def yaw_to_sumo_angle(yaw: float) -> float:
    return (90.0 - math.degrees(yaw)) % 360.0


class TrafficSim:
    def __init__(self, rn: RoadNetwork, seed: int, vehicles: int = 40,
                 ego_length: float = EGO.length_m, ego_width: float = EGO.width_m,
                 rear_overhang: float = EGO.rear_overhang_m):
        if vehicles < 0:
            raise ValueError(f"vehicles must be >= 0, got {vehicles}")
        self.rn = rn
        self.seed = seed
        # at most one background vehicle per 50 m of lane: denser networks gridlock in SUMO
        lane_m = sum(ln.getLength() for e in rn.drivable_edges for ln in e.getLanes())
        self.target_vehicles = min(vehicles, int(lane_m / 50.0))
        self.ego_length, self.ego_width, self.rear_overhang = ego_length, ego_width, rear_overhang
        self.rng = random.Random(f"traffic-{seed}")
        self._next_id = 0
        self.time = 0.0
        self._ego_added = False
        # per traffic light: (link index, stop-line x, y) rows (traffic_lights_near)
        self._tls_stop_lines: list[tuple[str, np.ndarray]] | None = None
        self._ego_xy: tuple[float, float] | None = None
        self._staged = 0  # staged scenario vehicles (not part of the background population)

    # ---- life cycle -------------------------------------------------------------------------
    def start(self) -> None:
        for other in _active:
            other.close()
        seed = sumo_seed(self.seed, "scene seed")  # SUMO takes a C int: map a larger one in
        libsumo.start([sumo_binary("sumo"), "-n", str(self.rn.path), "--step-length",
                       str(STEP_S), "--seed", str(seed), "--no-step-log", "true",
                       "--no-warnings", "true", "--collision.action", "none",
                       "--time-to-teleport", "20", "--collision.check-junctions", "false",
                       "--default.action-step-length", str(STEP_S)])
        _active.append(self)
        libsumo.vehicletype.copy("DEFAULT_VEHTYPE", "ego_t")
        libsumo.vehicletype.setLength("ego_t", self.ego_length)
        libsumo.vehicletype.setWidth("ego_t", self.ego_width)
        self._libsumo = libsumo
        for _ in range(self.target_vehicles):
            self._add_background(random_pos=True)
        libsumo.simulationStep()  # insert them now, so that clear_around sees them
        self.time = round(libsumo.simulation.getTime(), 6)

    def close(self) -> None:
        if self in _active:
            self._libsumo.close()
            _active.remove(self)

    def __enter__(self) -> TrafficSim:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ---- traffic ----------------------------------------------------------------------------
    def _add_background(self, random_pos: bool) -> None:
        ls = self._libsumo
        edges = self.rn.drivable_edges
        for _ in range(10):
            o, d = self.rng.choice(edges), self.rng.choice(edges)
            if self._ego_xy is not None:
                # never insert a vehicle onto the ego: the origin lane must start far from it
                x0, y0 = o.getLanes()[0].getShape()[0][:2]
                if math.hypot(x0 - self._ego_xy[0], y0 - self._ego_xy[1]) < INSERT_CLEARANCE_M:
                    continue
            path, _ = self.rn.net.getShortestPath(o, d, vClass="passenger")
            if path and len(path) >= 2:
                break
        else:
            return
        vid = f"bg{self._next_id}"
        self._next_id += 1
        rid = f"r_{vid}"
        ls.route.add(rid, [e.getID() for e in path])
        pos = (f"{self.rng.uniform(0.0, max(o.getLength() - 5.0, 0.0)):.1f}" if random_pos
               else "base")
        ls.vehicle.add(vid, rid, depart="now", departPos=pos, departLane="best",
                       departSpeed="max")
        ls.vehicle.setSpeedFactor(vid, self.rng.uniform(0.8, 1.1))

    def add_ego(self, route_edges: list[str], x: float, y: float, yaw: float, speed: float) -> None:
        """Add the ego on its whole route (so that SUMO's drivers see it approach junctions)."""
        if isinstance(route_edges, str) or len(route_edges) == 0:
            raise ValueError(f"add_ego: route_edges must be a non-empty list of edge ids, "
                             f"got {route_edges!r}")
        ls = self._libsumo
        ls.route.add("r_ego", list(route_edges))
        self._insert_ego()
        self.place_ego(x, y, yaw, speed)

    def _insert_ego(self) -> None:
        ls = self._libsumo
        ls.vehicle.add(EGO_ID, "r_ego", typeID="ego_t", depart="now", departSpeed="0")
        ls.vehicle.setSpeedMode(EGO_ID, 0)
        ls.vehicle.setLaneChangeMode(EGO_ID, 0)
        self._ego_added = True
        self._subscribed = False

    def clear_around(self, x: float, y: float, radius: float) -> None:
        """Remove background vehicles within ``radius`` of (x, y) (ego start)."""
        ls = self._libsumo
        for vid in ls.simulation.getPendingVehicles():
            if vid != EGO_ID:  # not inserted yet (no room): it could appear on the ego later
                ls.vehicle.remove(vid)
        for vid in ls.vehicle.getIDList():
            if vid == EGO_ID:
                continue
            px, py = ls.vehicle.getPosition(vid)
            if math.hypot(px - x, py - y) < radius:
                ls.vehicle.remove(vid)

    def place_ego(self, x: float, y: float, yaw: float, speed: float) -> None:
        """Put the ego's rear axle at (x, y, yaw); SUMO holds the front bumper position."""
        fl = self.ego_length - self.rear_overhang
        fx, fy = x + fl * math.cos(yaw), y + fl * math.sin(yaw)
        self._ego_xy = (x, y)
        ls = self._libsumo
        try:
            self._move_ego(fx, fy, yaw)
        except ls.TraCIException:
            # SUMO teleports vehicles that wait too long (the ego at a long red light too):
            # take it out of the teleport queue and insert it again where the expert is
            try:
                ls.vehicle.remove(EGO_ID)
            except ls.TraCIException:
                pass
            ls.simulationStep(self.time)  # no-op step target: lets the removal take effect
            self._insert_ego()
            self._move_ego(fx, fy, yaw)
        self._libsumo.vehicle.setSpeed(EGO_ID, max(speed, 0.0))

    def _move_ego(self, fx: float, fy: float, yaw: float) -> None:
        """Front bumper to (fx, fy) on the ego's route; off the route (a closed-loop planner that
        leaves it) anywhere, which makes SUMO replace the route by the edge it is on."""
        ls = self._libsumo
        try:
            ls.vehicle.moveToXY(EGO_ID, "", -1, fx, fy, yaw_to_sumo_angle(yaw), keepRoute=1)
        except ls.TraCIException:
            ls.vehicle.moveToXY(EGO_ID, "", -1, fx, fy, yaw_to_sumo_angle(yaw), keepRoute=2)

    def step(self) -> None:
        ls = self._libsumo
        ls.simulationStep()
        self.time = round(ls.simulation.getTime(), 6)
        # keep the background population: replace arrived vehicles, entering at edge starts
        missing = self.target_vehicles - (ls.vehicle.getIDCount() - int(self._ego_added)
                                          - self._staged)
        for _ in range(min(missing, 2)):
            self._add_background(random_pos=False)

    # ---- staged vehicles (sng.world.scenarios) ------------------------------------------------
    step_s = STEP_S

    def _clear_lane_near(self, lane_id: str, pos: float, radius: float) -> None:
        ls = self._libsumo
        x, y = ls.simulation.convert2D(lane_id.rsplit("_", 1)[0], pos,
                                       int(lane_id.rsplit("_", 1)[1]))
        for vid in ls.vehicle.getIDList():
            if vid != EGO_ID and math.dist(ls.vehicle.getPosition(vid), (x, y)) < radius:
                ls.vehicle.remove(vid)

    def add_parked(self, vid: str, lane_id: str, pos: float, length: float, width: float) -> None:
        """A broken-down car: stands in lane ``lane_id`` with its front bumper at ``pos``."""
        ls = self._libsumo
        edge, idx = lane_id.rsplit("_", 1)
        # SUMO inserts a standing car only where a follower could stop for it: clear upstream
        self._clear_lane_near(lane_id, pos, STAGE_CLEAR_M)
        ls.route.add(f"r_{vid}", [edge])
        pos = round(pos, 2)  # the stop must not lie behind the (printed) depart position
        ls.vehicle.add(vid, f"r_{vid}", depart="now", departPos=f"{pos:.2f}", departLane=idx,
                       departSpeed="0")
        # a SUMO stop: a stopped vehicle is never teleported as a jam
        ls.vehicle.setStop(vid, edge, pos=pos, laneIndex=int(idx), duration=1e6)
        ls.vehicle.setLength(vid, length)
        ls.vehicle.setWidth(vid, width)
        ls.vehicle.setLaneChangeMode(vid, 0)
        self._staged += 1
        self._insert_now(vid, lane_id)

    def _insert_now(self, vid: str, lane_id: str) -> None:
        """Step until a staged vehicle is on the road (SUMO may hold an insertion back)."""
        ls = self._libsumo
        for _ in range(STAGE_INSERT_STEPS):
            ls.simulationStep()
            self.time = round(ls.simulation.getTime(), 6)
            if vid in ls.vehicle.getIDList():
                return
        raise RuntimeError(f"staged vehicle {vid} could not be inserted on lane {lane_id}")

    def add_lead(self, vid: str, edges: list[str], lane_id: str, pos: float,
                 speed: float, max_speed: float) -> None:
        """A car on the ego's remaining route, front bumper at ``pos`` on ``lane_id``."""
        ls = self._libsumo
        idx = lane_id.rsplit("_", 1)[1]
        self._clear_lane_near(lane_id, pos, STAGE_CLEAR_M)
        ls.route.add(f"r_{vid}", list(edges))
        ls.vehicle.add(vid, f"r_{vid}", depart="now", departPos=f"{pos:.2f}", departLane=idx,
                       departSpeed=f"{max(speed, 0.0):.2f}")
        ls.vehicle.setSpeedFactor(vid, 1.0)
        ls.vehicle.setMaxSpeed(vid, max_speed)
        self._staged += 1
        self._insert_now(vid, lane_id)

    def has_vehicle(self, vid: str) -> bool:
        return vid in self._libsumo.vehicle.getIDList()

    def vehicle_speed(self, vid: str) -> float:
        return float(self._libsumo.vehicle.getSpeed(vid))

    def rear_and_speed(self, vid: str) -> tuple[float, float, float]:
        """World x, y of the rear bumper centre and the speed of a vehicle."""
        ls = self._libsumo
        fx, fy = ls.vehicle.getPosition(vid)
        yaw = sumo_angle_to_yaw(ls.vehicle.getAngle(vid))
        length = ls.vehicle.getLength(vid)
        return (fx - length * math.cos(yaw), fy - length * math.sin(yaw),
                float(ls.vehicle.getSpeed(vid)))

    def force_speed(self, vid: str, speed: float) -> None:
        """Drive a vehicle at exactly ``speed`` next step (SUMO's own limits off)."""
        ls = self._libsumo
        ls.vehicle.setSpeedMode(vid, 0)
        ls.vehicle.setSpeed(vid, max(speed, 0.0))

    def release_speed(self, vid: str) -> None:
        ls = self._libsumo
        ls.vehicle.setSpeed(vid, -1)
        ls.vehicle.setSpeedMode(vid, 31)

    # ---- observation ------------------------------------------------------------------------
    def _context(self) -> dict:
        """Vehicles within CONTEXT_RADIUS_M of the ego: one libsumo context subscription."""
        ls = self._libsumo
        tc = ls.constants
        if not self._subscribed:
            ls.vehicle.subscribeContext(EGO_ID, tc.CMD_GET_VEHICLE_VARIABLE, CONTEXT_RADIUS_M,
                                        [tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_SPEED,
                                         tc.VAR_LENGTH, tc.VAR_WIDTH, tc.VAR_HEIGHT,
                                         tc.VAR_LANE_ID, tc.VAR_SIGNALS])
            self._subscribed = True
            return {vid: {tc.VAR_POSITION: ls.vehicle.getPosition(vid),
                          tc.VAR_ANGLE: ls.vehicle.getAngle(vid),
                          tc.VAR_SPEED: ls.vehicle.getSpeed(vid),
                          tc.VAR_LENGTH: ls.vehicle.getLength(vid),
                          tc.VAR_WIDTH: ls.vehicle.getWidth(vid),
                          tc.VAR_HEIGHT: ls.vehicle.getHeight(vid),
                          tc.VAR_LANE_ID: ls.vehicle.getLaneID(vid),
                          tc.VAR_SIGNALS: ls.vehicle.getSignals(vid)}
                    for vid in ls.vehicle.getIDList()}
        return ls.vehicle.getContextSubscriptionResults(EGO_ID)

    def objects(self) -> np.ndarray:
        """(O, 10) boxes of background vehicles near the ego (sample.OBJ_* columns), by id.

        ``self.object_lanes`` holds the SUMO lane id of each row afterwards and
        ``self.object_signals`` its SUMO signal bits (bit 0 right blinker, bit 1 left)."""
        tc = self._libsumo.constants
        ctx = self._context()
        rows, lanes, signals = [], [], []
        for vid in sorted(ctx):
            if vid == EGO_ID or not vid.startswith("bg"):
                continue
            var = ctx[vid]
            fx, fy = var[tc.VAR_POSITION]
            if not (math.isfinite(fx) and math.isfinite(fy)) or fx < -1e8:
                continue
            yaw = sumo_angle_to_yaw(var[tc.VAR_ANGLE])
            length, width, height = var[tc.VAR_LENGTH], var[tc.VAR_WIDTH], var[tc.VAR_HEIGHT]
            v = var[tc.VAR_SPEED]
            lanes.append(var[tc.VAR_LANE_ID])
            signals.append(int(var[tc.VAR_SIGNALS]))
            cx, cy = fx - length / 2 * math.cos(yaw), fy - length / 2 * math.sin(yaw)
            rows.append([cx, cy, yaw, length, width, height, v * math.cos(yaw), v * math.sin(yaw),
                         ObjectClass.VEHICLE, int(vid[2:])])
        self.object_lanes = lanes
        self.object_signals = signals
        return np.asarray(rows, dtype=np.float64).reshape(-1, 10)

    def link_state(self, tls_id: str, link_index: int) -> str:
        """'r', 'y' or 'g' of one controlled link ('g' also for off / priority-green)."""
        st = self._libsumo.trafficlight.getRedYellowGreenState(tls_id)
        if not 0 <= link_index < len(st):
            return "g"
        c = st[link_index]
        return "r" if c in "rs" else "y" if c in "yY" else "g"

    def traffic_lights_near(self, x: float, y: float, radius: float) -> np.ndarray:
        """(n, 3) stop-line x, y and state (0 red, 1 yellow, 2 green) of lit lanes near (x, y).

        Rows in the order of the sorted traffic-light ids, then link index; one row per
        incoming lane (its first link). The stop lines of each light are cached, so only the
        lights within ``radius`` are asked for their state."""
        ls = self._libsumo
        if self._tls_stop_lines is None:
            self._tls_stop_lines = []
            for tls in sorted(ls.trafficlight.getIDList()):
                rows, seen = [], set()
                for idx, group in enumerate(ls.trafficlight.getControlledLinks(tls)):
                    for (lane_in, _, _) in group[:1]:
                        if lane_in in seen or lane_in not in self.rn.lanes:
                            continue
                        seen.add(lane_in)
                        px, py = self.rn.lanes[lane_in].shape[-1]
                        rows.append((idx, px, py))
                if rows:
                    self._tls_stop_lines.append((tls, np.asarray(rows, dtype=np.float64)))
        out = []
        for tls, rows in self._tls_stop_lines:
            near = np.hypot(rows[:, 1] - x, rows[:, 2] - y) <= radius
            if not near.any():
                continue
            state = ls.trafficlight.getRedYellowGreenState(tls)
            for idx, px, py in rows[near]:
                if int(idx) >= len(state):
                    continue
                c = state[int(idx)]
                out.append([px, py, 0.0 if c in "rs" else 1.0 if c in "yY" else 2.0])
        return np.asarray(out, dtype=np.float64).reshape(-1, 3)

"""Staged events for closed-loop routes, as Bench2Drive stages its scenario families.

- ``overtaking``: a broken-down car stands in the route's lane, mid-edge, on an edge with a free
  same-direction lane to its left; the ego must pass it to complete the route.
- ``emergency_brake``: a lead car enters the route's lane ahead of the ego and, once it is close
  ahead on a straight stretch, brakes at ``BRAKE_DECEL`` to a standstill, stands ``HOLD_S`` and
  drives on.

A scenario picks its site on a route (``find_site``; None when the route offers none), stages its
vehicle in the ``TrafficSim`` at reset (``stage``) and drives it each step (``step``). Staged
vehicles are SUMO vehicles named ``bg<n>`` with n >= ``STAGED_ID0``, so they are objects like any
other. Same route, same seed -> same event.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from sumolib.geomhelper import polygonOffsetWithMinimumDistanceToPoint

from sng.vehicle import EGO
from sng.world.network import RoadNetwork
from sng.world.routing import RoutePlan

SCENARIOS = ("overtaking", "emergency_brake")
STAGED_ID0 = 900000            # staged vehicles are bg900000, bg900001, ...
# overtaking
OBSTACLE_MIN_AHEAD_M = 40.0    # [m] the obstruction stands at least this far ahead of the start
OBSTACLE_MAX_AHEAD_M = 160.0   # [m] ... and at most this far (the event comes early on the route)
OBSTACLE_BEFORE_M = 34.0       # [m] lane length before the obstruction (approach + lane change)
OBSTACLE_AFTER_M = 38.0        # [m] lane length after it (passing + change back)
# emergency brake
LEAD_AHEAD_M = 22.0            # [m] lead car's rear bumper ahead of the ego's front at the start
BRAKE_DECEL = 7.0              # [m/s^2] the lead's braking (Bench2Drive-style hard brake)
BRAKE_MIN_SPEED = 5.0          # [m/s] the lead brakes only once at least this fast
BRAKE_MAX_GAP_M = 20.0         # [m] ... and with the ego at most this far behind it
BRAKE_STRAIGHT_M = 30.0        # [m] ... and this much lane (no junction) left ahead of it
BRAKE_EARLIEST_S = 3.0         # [s] ... and not before this time
LEAD_MAX_SPEED = 7.0           # [m/s] the lead drives slower than the ego would: it catches up
HOLD_S = 3.0                   # [s] standstill before driving on


@dataclass(frozen=True)
class Site:
    s: float              # [m] route arc length of the staged vehicle's rear bumper
    lane_id: str          # SUMO lane it is put on
    lane_pos: float       # [m] position of its front bumper on that lane


def _lane_pieces(plan: RoutePlan, rn: RoadNetwork):
    """(s0, s1, lane) route pieces on normal (non-internal) lanes, outside route lane changes."""
    for s0, s1, lid in plan.lane_at:
        if lid.startswith(":") or lid not in rn.lanes:
            continue
        if any(a < s1 and b > s0 for a, b in plan.lane_changes):
            continue
        yield s0, s1, lid


def _lane_pos(plan: RoutePlan, rn: RoadNetwork, lane_id: str, s: float) -> float:
    """[m] position on the SUMO lane of the route point at arc length s (the route's arc length
    is measured on a smoothed centerline and differs from SUMO's lane positions)."""
    x = float(np.interp(s, plan.s, plan.xy[:, 0]))
    y = float(np.interp(s, plan.s, plan.xy[:, 1]))
    shape = rn.net.getLane(lane_id).getShape()
    return float(polygonOffsetWithMinimumDistanceToPoint((x, y), shape, perpendicular=False))


class Overtaking:
    family = "overtaking"

    def __init__(self, length_m: float = EGO.length_m, width_m: float = EGO.width_m):
        # the obstruction: a parked car of the ego's size
        self.length_m, self.width_m = length_m, width_m
        self.site: Site | None = None
        self.vid = f"bg{STAGED_ID0}"
        self.passed = False

    def find_site(self, plan: RoutePlan, rn: RoadNetwork, s_start: float) -> Site | None:
        for s0, s1, lid in _lane_pieces(plan, rn):
            if rn.left_neighbour(lid) is None:
                continue
            lo = max(s0 + OBSTACLE_BEFORE_M, s_start + OBSTACLE_MIN_AHEAD_M)
            hi = s1 - OBSTACLE_AFTER_M - self.length_m
            if lo > hi or lo > s_start + OBSTACLE_MAX_AHEAD_M:
                continue
            pos = _lane_pos(plan, rn, lid, lo + self.length_m)
            if not self.length_m + 1.0 <= pos <= rn.net.getLane(lid).getLength() - 1.0:
                continue
            return Site(s=lo, lane_id=lid, lane_pos=pos)
        return None

    def stage(self, sim, site: Site) -> None:
        self.site = site
        self.passed = False
        sim.add_parked(self.vid, site.lane_id, site.lane_pos, self.length_m, self.width_m)

    @property
    def happened(self) -> bool:
        """The ego's rear bumper got past the obstruction's front."""
        return self.passed

    def step(self, sim, t: float, ego_front_s: float,
             project: Callable[[float, float], tuple[float, float]],
             ego_length_m: float = EGO.length_m) -> None:
        """Nothing to drive (the obstruction holds a SUMO stop: no teleport); notes the pass."""
        if self.site is not None and ego_front_s - ego_length_m > self.site.s + self.length_m:
            self.passed = True


class EmergencyBrake:
    family = "emergency_brake"

    def __init__(self) -> None:
        self.site: Site | None = None
        self.vid = f"bg{STAGED_ID0 + 1}"
        self.phase = "follow"       # follow -> braking -> holding -> released
        self.t_phase = 0.0
        self.brake_start: tuple[float, float] | None = None   # (time, speed) at the onset
        self._straight: list[tuple[float, float]] = []

    def find_site(self, plan: RoutePlan, rn: RoadNetwork, s_start: float,
                  ego_front_m: float = 3.7) -> Site | None:
        s_lead = s_start + ego_front_m + LEAD_AHEAD_M
        self._straight = [(s0, s1) for s0, s1, _ in _lane_pieces(plan, rn)]
        for s0, s1, lid in _lane_pieces(plan, rn):
            if s0 <= s_lead and s_lead + 5.0 <= s1:
                pos = _lane_pos(plan, rn, lid, s_lead + 4.6)
                if 5.6 <= pos <= rn.net.getLane(lid).getLength() - 1.0:
                    return Site(s=s_lead, lane_id=lid, lane_pos=pos)
        return None

    def stage(self, sim, site: Site, plan: RoutePlan, speed: float) -> None:
        self.site = site
        edge = site.lane_id.rsplit("_", 1)[0]
        rest = plan.edges[plan.edges.index(edge):]
        sim.add_lead(self.vid, rest, site.lane_id, site.lane_pos, speed, LEAD_MAX_SPEED)

    @property
    def happened(self) -> bool:
        """The lead braked."""
        return self.phase != "follow"

    def _on_straight(self, s: float) -> bool:
        return any(s0 <= s and s + BRAKE_STRAIGHT_M <= s1 for s0, s1 in self._straight)

    def step(self, sim, t: float, ego_front_s: float,
             project: Callable[[float, float], tuple[float, float]]) -> None:
        """Advance the event; ``project(x, y)`` gives (route arc length, distance to the route)."""
        if self.phase == "released" or not sim.has_vehicle(self.vid):
            return
        if self.phase == "follow":
            x, y, v = sim.rear_and_speed(self.vid)
            s_lead, off = project(x, y)
            gap = s_lead - ego_front_s
            if (t >= BRAKE_EARLIEST_S and v >= BRAKE_MIN_SPEED and off < 1.0
                    and 0.0 < gap <= BRAKE_MAX_GAP_M and self._on_straight(s_lead)):
                self.phase, self.t_phase, self.brake_start = "braking", t, (t, v)
        if self.phase == "braking":
            v_new = max(sim.vehicle_speed(self.vid) - BRAKE_DECEL * sim.step_s, 0.0)
            sim.force_speed(self.vid, v_new)
            if v_new <= 0.0:
                self.phase, self.t_phase = "holding", t
        elif self.phase == "holding":
            sim.force_speed(self.vid, 0.0)
            if t - self.t_phase >= HOLD_S:
                sim.release_speed(self.vid)
                self.phase = "released"


def make_scenario(name: str):
    if name == "overtaking":
        return Overtaking()
    if name == "emergency_brake":
        return EmergencyBrake()
    raise ValueError(f"scenario: unknown scenario {name!r}; known: {', '.join(SCENARIOS)}")

"""Routes on a road network: lane-level centerline through junction internal lanes + maneuvers.

A route is what a navigation API delivers: a continuous world-frame polyline (lane centerlines,
junction internal lanes, smooth lane changes early on an edge when the next turn needs another lane)
and the maneuvers along it (actions from SUMO connection directions, roundabout entries with their
exit number, each roundabout's exit as a hint-only maneuver (action none, hint take-roundabout-exit,
the same number) where the route leaves the ring, highway/ramp/tunnel/turn-lane/merge hints). Enum
values are the ``sng.maneuver_t`` constants, shared with the SNG core (``sng.core.Action`` /
``Hint``).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sng.enums import Action, Hint
from sng.world.network import RoadNetwork

# SUMO connection direction -> maneuver action
DIRECTION_ACTION = {"s": Action.STRAIGHT, "l": Action.TURN_LEFT, "r": Action.TURN_RIGHT,
                    "t": Action.U_TURN, "L": Action.KEEP_LEFT, "R": Action.KEEP_RIGHT}

STRAIGHT_MAX_DEG = 25.0  # [deg] a SUMO "straight" bending more is a keep-left / keep-right
MAX_ROUTE_CURVATURE = 0.3  # [1/m] random routes with a tighter turn (r < 3.3 m) are rejected
RESAMPLE_M = 0.5        # [m] spacing of the route centerline
SMOOTH_WINDOW_M = 2.0   # [m] moving-average window that removes corners at lane joins
# Kinks in lane shapes (OSM-derived networks: a 40-50 deg corner between two shape points) are
# rounded by a wider moving average, which cuts the corner by at most KINK_MAX_SHIFT_M (a car
# 1.9 m wide in a 3.2 m lane has 0.65 m each side): at a kink the expert's path, and so its
# speed limit from curvature, is what a driver would take, not a stop-and-turn at the vertex.
KINK_WINDOW_M = 8.0     # [m] wide moving-average window (curvature of a corner: angle / ~8 m)
KINK_MAX_SHIFT_M = 0.4  # [m] the widest the wide average may move the path off the lane's
LANE_CHANGE_START_M = 8.0   # [m] after the start of an edge, where a needed lane change begins
LANE_CHANGE_LEN_M = 35.0    # [m] length of a one-lane change (shorter on short edges)
LONG_SEARCH_FACTOR = 10     # [-] tries x this in a last search before random_route gives up
# [m] closed-loop run-out: how far the route the world gives the ego continues past the goal (a
# 4 s plan at 25 m/s is 100 m; the brake distance from 25 m/s at 3.8 m/s^2 is 82 m), so that a
# planner that reads the route's end as a stop does not brake for the goal (CARLA/Bench2Drive
# routes are completed when their end is reached, not stopped at)
RUNOUT_M = 100.0


@dataclass
class RoutePlan:
    edges: list[str]
    xy: np.ndarray                  # (P, 2) world-frame centerline, RESAMPLE_M spacing
    s: np.ndarray                   # (P,) arc length of xy
    maneuvers: np.ndarray           # (K, 4) s, action, hint, exit (sample.MAN_* columns)
    speed_limit: np.ndarray         # (P,) [m/s] lane speed limit at each point
    lane_at: list[tuple[float, float, str]]  # (s0, s1, lane id) pieces in driving order
    stop_lines: list[tuple[float, str, int]] = field(default_factory=list)  # (s, tls id, link)
    junctions: list[tuple[float, float]] = field(default_factory=list)      # internal-lane spans
    lane_changes: list[tuple[float, float]] = field(default_factory=list)   # spans of changes
    merges: list[float] = field(default_factory=list)  # s where the route joins another road
    # (s of the entry, ring edge ids, ring node ids) of each roundabout the route enters
    roundabout_entries: list[tuple[float, set[str], set[str]]] = field(default_factory=list)

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def lane_id_at(self, s: float) -> str:
        for s0, s1, lid in self.lane_at:
            if s0 <= s < s1:
                return lid
        return self.lane_at[-1][2]


def route_side_lanes(plan: RoutePlan, rn: RoadNetwork) -> np.ndarray:
    """(K, 4) rows [s0, s1, left_offset_m, right_offset_m] (route_lanes_t): for each piece of
    the route on one lane (``plan.lane_at``), the offset of the centre of the same-direction lane
    beside it from the route centerline, left positive, half the two lanes' widths apart; 0 where
    there is none: a junction's internal lane, a lane change of the route (its centerline moves
    between lanes there), an edge without a lane on that side."""
    rows = []
    for s0, s1, lid in plan.lane_at:
        if not s1 > s0:
            continue
        left = right = 0.0
        lane = rn.lanes.get(lid)
        if lane is not None and not lane.internal and not any(
                a < s1 and b > s0 for a, b in plan.lane_changes):
            for side, neighbour in ((1.0, rn.left_neighbour(lid)), (-1.0, rn.right_neighbour(lid))):
                other = rn.lanes.get(neighbour) if neighbour else None
                if other is not None:
                    offset = side * 0.5 * (lane.width + other.width)
                    left, right = (offset, right) if side > 0 else (left, offset)
        rows.append((s0, s1, left, right))
    return np.asarray(rows, dtype=np.float64).reshape(-1, 4)


def _resample(pts: np.ndarray, step: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] < 1e-9:
        return pts[:1]
    n = max(2, int(np.ceil(s[-1] / step)) + 1)
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, pts[:, 0]), np.interp(t, s, pts[:, 1])], axis=1)


def _dedupe(pts: np.ndarray, eps: float = 1e-3) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > eps])
    return pts[keep]


def arc_length(xy: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])


def _moving_average(xy: np.ndarray, window_m: float) -> np.ndarray:
    """Moving average of a polyline sampled every RESAMPLE_M over window_m (odd sample count),
    the ends extended by point reflection so that they stay in place; too short: unchanged."""
    w = max(1, int(round(window_m / RESAMPLE_M)) | 1)
    if len(xy) <= w:
        return xy
    k = np.ones(w) / w
    pad = w // 2
    ext = np.concatenate([2 * xy[:1] - xy[pad:0:-1], xy, 2 * xy[-1:] - xy[-2:-pad - 2:-1]])
    return np.stack([np.convolve(ext[:, j], k, mode="valid") for j in range(2)], axis=1)


def smooth_centerline(xy: np.ndarray) -> np.ndarray:
    """The route centerline (RESAMPLE_M spacing) without corners: a SMOOTH_WINDOW_M moving
    average (the joins of lanes and internal lanes), then a KINK_WINDOW_M one blended in point
    by point as far as it stays within KINK_MAX_SHIFT_M of the first (a gentle curve takes all
    of it and moves a few cm; a kink is cut by at most KINK_MAX_SHIFT_M); resampled."""
    fine = _moving_average(xy, SMOOTH_WINDOW_M)
    wide = _moving_average(fine, KINK_WINDOW_M)
    if wide is fine:
        return _resample(fine, RESAMPLE_M) if len(fine) > 1 else fine
    dev = np.linalg.norm(wide - fine, axis=1)
    weight = np.minimum(1.0, KINK_MAX_SHIFT_M / np.maximum(dev, 1e-9))
    # the weight itself varies smoothly (a step in it would be a curvature spike), and never
    # more than the clipped one where the shift is largest
    weight = np.minimum(_moving_average(np.repeat(weight[:, None], 2, 1), KINK_WINDOW_M)[:, 0],
                        weight * 1.25)
    return _resample(fine + weight[:, None] * (wide - fine), RESAMPLE_M)


def _blend_lanes(a: np.ndarray, b: np.ndarray, start: float, length: float) -> np.ndarray:
    """Lane ``a`` until ``start`` [m], a smoothstep over ``length`` to lane ``b``, then ``b``."""
    ra, rb = _resample(a, 0.5), _resample(b, 0.5)
    n = max(len(ra), len(rb))
    u = np.linspace(0.0, 1.0, n)
    def at(r: np.ndarray) -> np.ndarray:
        ur = np.linspace(0.0, 1.0, len(r))
        return np.stack([np.interp(u, ur, r[:, 0]), np.interp(u, ur, r[:, 1])], axis=1)
    pa, pb = at(ra), at(rb)
    s = arc_length(pa)
    w = np.clip((s - start) / max(length, 1e-6), 0.0, 1.0)
    w = w * w * (3.0 - 2.0 * w)
    return pa * (1.0 - w[:, None]) + pb * w[:, None]


class NoRouteError(ValueError):
    pass


def plan_route(rn: RoadNetwork, edges: list[str]) -> RoutePlan:
    """Lane-level plan along ``edges`` (consecutive, connected) with maneuvers."""
    if len(edges) == 0:
        raise NoRouteError("route: empty edge list")
    net = rn.net
    E = [net.getEdge(e) for e in edges]
    # good[i]: lanes of edge i from which the rest of the route is reachable without a lane change
    good: list[set[int]] = [set() for _ in E]
    good[-1] = {ln.getIndex() for ln in E[-1].getLanes() if ln.allows("passenger")}
    for i in range(len(E) - 2, -1, -1):
        for ln in E[i].getLanes():
            for c in ln.getOutgoing():
                if c.getTo() is E[i + 1] and c.getToLane().getIndex() in good[i + 1]:
                    good[i].add(ln.getIndex())
        if not good[i]:
            # reachable with a lane change on edge i+1: any lane that connects at all
            for ln in E[i].getLanes():
                if any(c.getTo() is E[i + 1] for c in ln.getOutgoing()):
                    good[i].add(ln.getIndex())
        if not good[i]:
            raise NoRouteError(f"route: no connection from edge {edges[i]} to {edges[i + 1]}")
    pieces: list[tuple[np.ndarray, str, float, str]] = []  # points, lane id, speed, kind
    man: list[tuple[int, int, int, int]] = []  # (piece index of junction start, action, hint, exit)
    stop_marks: list[tuple[int, str, int]] = []
    change_marks: list[tuple[int, float, float]] = []
    merge_marks: list[int] = []
    rb_marks: list[tuple[int, set[str], set[str]]] = []
    entry = min(good[0])  # rightmost good lane
    for i, e in enumerate(E):
        exit_lane = min(good[i], key=lambda k: (abs(k - entry), k))
        lane_a = e.getLane(entry)
        lane_b = e.getLane(exit_lane)
        shp_a = np.asarray(lane_a.getShape())[:, :2]
        if exit_lane != entry:
            shp_b = np.asarray(lane_b.getShape())[:, :2]
            length = float(e.getLength())
            n_changes = abs(exit_lane - entry)
            start = min(LANE_CHANGE_START_M, 0.15 * length)
            dur = min(LANE_CHANGE_LEN_M * n_changes, max(length - start - 5.0, 8.0))
            pts = _blend_lanes(shp_a, shp_b, start, dur)
            change_marks.append((len(pieces), start, dur))
        else:
            pts = shp_a
        pieces.append((pts, lane_b.getID(), float(lane_b.getSpeed()), "lane"))
        if i + 1 == len(E):
            break
        conns = [c for c in lane_b.getOutgoing() if c.getTo() is E[i + 1]]
        best = [c for c in conns if c.getToLane().getIndex() in good[i + 1]] or conns
        conn = min(best, key=lambda c: (abs(c.getToLane().getIndex() - exit_lane),
                                        c.getToLane().getIndex()))
        junction_piece = len(pieces)
        via = conn.getViaLaneID()
        while via:
            vl = net.getLane(via)
            pieces.append((np.asarray(vl.getShape())[:, :2], via, float(vl.getSpeed()),
                           "internal"))
            nxt = [o for o in vl.getOutgoing()]
            via = nxt[0].getViaLaneID() if nxt else ""
        if conn.getTLSID():
            stop_marks.append((junction_piece, conn.getTLSID(), conn.getTLLinkIndex()))
        entry = conn.getToLane().getIndex()
        action, hint, exit_no = _maneuver(rn, E, i, conn, lane_b)
        if action is not None:
            man.append((junction_piece, action, hint, exit_no))
        if action == Action.ENTER_ROUNDABOUT:
            for rb in net.getRoundabouts():
                if E[i + 1].getID() in rb.getEdges():
                    rb_marks.append((junction_piece, set(rb.getEdges()), set(rb.getNodes())))
        if hint == Hint.MERGE or _is_merge(E, i):
            merge_marks.append(junction_piece)
    # concatenate; record each piece's start s on the raw polyline
    raw, starts, s_acc = [], [], 0.0
    for pts, _, _, _ in pieces:
        pts = _dedupe(np.asarray(pts, dtype=np.float64))
        if raw:
            gap = float(np.linalg.norm(pts[0] - raw[-1][-1]))
            if gap > 0.5:
                raise NoRouteError(f"route: {gap:.2f} m gap before lane piece (edges {edges})")
            s_acc += gap
        starts.append(s_acc)
        s_acc += float(arc_length(pts)[-1])
        raw.append(pts)
    starts.append(s_acc)
    poly = _dedupe(np.concatenate(raw))
    if len(poly) < 2:
        raise NoRouteError(f"route: degenerate centerline along edges {edges}")
    xy = smooth_centerline(_resample(poly, RESAMPLE_M))
    s = arc_length(xy)
    scale = s[-1] / s_acc  # map raw arc length onto the smoothed one
    def rs(v: float) -> float:
        return float(v * scale)
    speed = np.zeros(len(xy))
    lane_at = []
    for k, (_pts, lid, spd, _) in enumerate(pieces):
        s0, s1 = rs(starts[k]), rs(starts[k + 1])
        lane_at.append((s0, s1, lid))
        speed[(s >= s0) & (s <= s1 + 1e-9)] = spd
    speed[speed <= 0] = pieces[-1][2]
    maneuvers = np.array([[rs(starts[p]), a, h, x] for p, a, h, x in man],
                         dtype=np.float64).reshape(-1, 4)
    return RoutePlan(
        edges=list(edges), xy=xy, s=s, maneuvers=maneuvers, speed_limit=speed, lane_at=lane_at,
        stop_lines=[(rs(starts[p]), t, li) for p, t, li in stop_marks],
        junctions=[(rs(starts[k]), rs(starts[k + 1])) for k, pc in enumerate(pieces)
                   if pc[3] == "internal"],
        lane_changes=[(rs(starts[p] + a), rs(starts[p] + a + d)) for p, a, d in change_marks],
        merges=[rs(starts[p]) for p in merge_marks],
        roundabout_entries=[(rs(starts[p]), e, n) for p, e, n in rb_marks])


def _is_merge(E, i: int) -> bool:
    """The route joins edge i+1 from a ramp / side road while another road feeds it too."""
    nxt = E[i + 1]
    incoming = [e for e in nxt.getIncoming() if e.getFunction() != "internal"]
    return len(incoming) >= 2 and E[i].getPriority() < max(e.getPriority() for e in incoming)


def _ring_exit_number(rn: RoadNetwork, E, j: int) -> int:
    """The exit the route takes from the ring it drives on from edge index ``j``: the exits
    passed on the ring up to and including it (>= 1)."""
    exit_no = 0
    while j < len(E) and E[j].getID() in rn.roundabout_edges:
        node = E[j].getToNode()
        outs = [o for o in node.getOutgoing() if o.getID() not in rn.roundabout_edges
                and o.getFunction() != "internal"]
        if outs:
            exit_no += 1
        if j + 1 < len(E) and E[j + 1].getID() not in rn.roundabout_edges:
            break
        j += 1
    return max(exit_no, 1)


def _maneuver(rn: RoadNetwork, E, i: int, conn, lane) -> tuple[int | None, int, int]:
    """(action, hint, exit number) for the junction between edge i and i+1; action None = none."""
    a, b = E[i].getID(), E[i + 1].getID()
    in_rb, next_rb = a in rn.roundabout_edges, b in rn.roundabout_edges
    if next_rb and not in_rb:
        return Action.ENTER_ROUNDABOUT, Hint.TAKE_ROUNDABOUT_EXIT, _ring_exit_number(rn, E, i + 1)
    if in_rb and not next_rb:
        # leaving the ring: the exit, a hint-only maneuver with the number the entry said (the
        # SNG core keeps "take the Nth exit" as the current instruction until here)
        j = i
        while j > 0 and E[j - 1].getID() in rn.roundabout_edges:
            j -= 1
        return Action.NONE, Hint.TAKE_ROUNDABOUT_EXIT, _ring_exit_number(rn, E, j)
    if in_rb:
        return None, Hint.NONE, 0
    hint = Hint.NONE
    if rn.is_highway(b) and not rn.is_highway(a) and not rn.is_ramp(b):
        hint = Hint.ENTER_HIGHWAY
    elif rn.is_highway(a) and not rn.is_highway(b):
        hint = Hint.EXIT_HIGHWAY
    elif rn.is_ramp(b) and not rn.is_ramp(a):
        hint = Hint.ENTER_RAMP if not rn.is_highway(a) else Hint.EXIT_HIGHWAY
    elif rn.is_ramp(a) and rn.is_highway(b):
        hint = Hint.ENTER_HIGHWAY
    elif rn.is_tunnel(b) and not rn.is_tunnel(a):
        hint = Hint.ENTER_TUNNEL
    elif _is_merge(E, i):
        hint = Hint.MERGE
    d = conn.getDirection()
    choices = {o.getID() for o in E[i].getToNode().getOutgoing()
               if o.getFunction() != "internal" and any(ln.allows("passenger")
                                                       for ln in o.getLanes())}
    turn_only = {c.getDirection() for c in lane.getOutgoing()}
    if d in ("l", "r") and hint == Hint.NONE and turn_only == {d}:
        # a lane that only turns: the driver has to get into the turn lane
        if len({ln.getIndex() for ln in E[i].getLanes()}) > 1:
            hint = Hint.ENTER_LEFT_TURN_LANE if d == "l" else Hint.ENTER_RIGHT_TURN_LANE
    action = DIRECTION_ACTION.get(d)
    if action is None:
        return None, hint, 0
    if action == Action.STRAIGHT:
        # SUMO calls gentle bends "straight"; a navigation API says keep left / right there
        dh = _turn_angle_deg(lane, conn.getToLane())
        if dh > STRAIGHT_MAX_DEG:
            action = Action.KEEP_LEFT
        elif dh < -STRAIGHT_MAX_DEG:
            action = Action.KEEP_RIGHT
    if action == Action.STRAIGHT and len(choices - {b}) == 0:
        # nothing else to choose at this junction: no maneuver unless a hint says something
        return (Action.NONE, hint, 0) if hint != Hint.NONE else (None, hint, 0)
    if action in (Action.KEEP_LEFT, Action.KEEP_RIGHT) and len(choices - {b}) == 0:
        return (Action.NONE, hint, 0) if hint != Hint.NONE else (None, hint, 0)
    return action, hint, 0


def _turn_angle_deg(lane_in, lane_out) -> float:
    """Heading change [deg] from the end of lane_in to 20 m into lane_out (left positive)."""
    a = np.asarray(lane_in.getShape())[:, :2]
    b = np.asarray(lane_out.getShape())[:, :2]
    y0 = math.atan2(*(a[-1] - a[-2])[::-1])
    sb = arc_length(b)
    p = np.array([np.interp(min(20.0, sb[-1]), sb, b[:, 0]),
                  np.interp(min(20.0, sb[-1]), sb, b[:, 1])])
    y1 = math.atan2(*(p - a[-1])[::-1])
    return math.degrees(math.atan2(math.sin(y1 - y0), math.cos(y1 - y0)))


def max_curvature(xy: np.ndarray, window_m: float = 3.5) -> float:
    """Largest |curvature| [1/m] of a polyline: yaw gradient averaged over window_m (as the
    expert's own curvature estimate)."""
    if len(xy) < 3:
        return 0.0
    s = arc_length(xy)
    d = np.gradient(xy, s, axis=0)
    k = np.gradient(np.unwrap(np.arctan2(d[:, 1], d[:, 0])), s)
    w = max(1, int(round(window_m / RESAMPLE_M)))
    if len(k) > w:
        k = np.convolve(k, np.ones(w) / w, mode="valid")
    return float(np.max(np.abs(k)))


def shortest_edges(rn: RoadNetwork, origin: str, destination: str) -> list[str]:
    for eid, what in ((origin, "origin"), (destination, "destination")):
        if not rn.net.hasEdge(eid):
            raise NoRouteError(f"route: {what} edge {eid!r} not in {rn.path}")
    path, _ = rn.net.getShortestPath(rn.net.getEdge(origin), rn.net.getEdge(destination),
                                     vClass="passenger")
    if not path:
        raise NoRouteError(f"route: no path from {origin} to {destination} in {rn.path}")
    return [e.getID() for e in path]


def random_route(rn: RoadNetwork, rng: random.Random, min_len: float = 250.0,
                 max_len: float = 900.0, tries: int = 60, relax: bool = True,
                 accept: Callable[[RoutePlan], bool] | None = None,
                 origins: set[str] | None = None) -> RoutePlan:
    """A random origin-destination route of a length in [min_len, max_len] with maneuvers.

    Prefers routes with at least one maneuver other than straight (turn, roundabout, ramp);
    with ``accept``, the first route it accepts instead (a route it refuses is never returned).
    ``origins``: the edge ids a route may start on (None: any drivable edge). Routes through
    a light link held red (``RoadNetwork.held_red_links``: hand-switched lights of 10,000 s
    phases) are never drawn: the expert would stand at it for the whole scene.
    """
    edges = [e for e in rn.drivable_edges if e.getLength() > 20.0
             and (origins is None or e.getID() in origins)]
    if not edges:
        raise NoRouteError(f"route: {rn.path} has no edge longer than 20 m"
                           + (" among the allowed origins" if origins is not None else ""))
    fallback = None
    for _ in range(tries):
        # destination: the end of a random drive of the wanted length from the origin (most
        # random pairs on a large map are too far apart); the route is the shortest path to it
        o = rng.choice(edges)
        want, walked, d = rng.uniform(min_len, max_len), 0.0, o
        for _ in range(200):
            outs = sorted((e for e in d.getOutgoing() if e.allows("passenger")),
                          key=lambda e: e.getID())
            if not outs or walked >= want:
                break
            d = rng.choice(outs)
            walked += d.getLength()
        if o is d:
            continue
        path, _ = rn.net.getShortestPath(o, d, vClass="passenger")
        if not path or len(path) < 2:
            continue
        length = sum(e.getLength() for e in path)
        if not min_len <= length <= max_len:
            continue
        try:
            plan = plan_route(rn, [e.getID() for e in path])
        except NoRouteError:
            continue
        acts = set(plan.maneuvers[:, 1].astype(int).tolist())
        if max_curvature(plan.xy) > MAX_ROUTE_CURVATURE:
            continue  # hairpins (e.g. ramp to the opposite arterial) a car cannot take
        if Action.U_TURN in acts:
            continue  # dead-end turnarounds are not navigation maneuvers worth learning
        if rn.held_red_links and any((tls, li) in rn.held_red_links
                                     for _, tls, li in plan.stop_lines):
            continue  # a light held red for the scene (network.HELD_RED_HORIZON_S): no drive
        if accept is not None:
            if accept(plan):
                return plan
            continue
        if acts - {Action.STRAIGHT, Action.NONE}:
            return plan
        fallback = fallback or plan
    if fallback is None:
        if relax:  # small maps: accept shorter routes before giving up
            try:
                return random_route(rn, rng, min_len / 2.0, max_len, tries, relax=False,
                                    accept=accept, origins=origins)
            except NoRouteError:
                # maps with very few routes in range (highway 0 has one of 150-350 m) need a
                # longer search; a route found by the searches above is the same as before
                return random_route(rn, rng, min_len / 2.0, max_len, tries * LONG_SEARCH_FACTOR,
                                    relax=False, accept=accept, origins=origins)
        raise NoRouteError(f"route: no route of {min_len:.0f}-{max_len:.0f} m found in "
                           f"{rn.path.name}")
    return fallback


def runout_edges(rn: RoadNetwork, plan: RoutePlan, min_length_m: float = RUNOUT_M) -> list[str]:
    """Edges that continue ``plan`` past its end for at least ``min_length_m`` [m] of lane.

    From the plan's last lane, each step takes the straightest passenger connection (smallest
    heading change, ``_turn_angle_deg``; U-turns never) out of the current lane, or out of any
    lane of the current edge when that lane leads nowhere (then the nearest lane first). On a
    roundabout ring it leaves the ring at the next exit (a route that ends on the ring was
    told the exit at its end: driving on round the ring would change that exit number). Stops
    at a dead end, or where the next edge is one of the route's or of the run-out (no loops).
    Fewer edges (none at a dead end) when the network ends sooner.
    """
    if not math.isfinite(min_length_m) or min_length_m < 0:
        raise ValueError(f"runout_edges: min_length_m must be finite and >= 0, got {min_length_m}")
    if not plan.edges or not plan.lane_at:
        raise ValueError(f"runout_edges: plan has no edges / lanes ({plan.edges!r})")
    net = rn.net
    taken = set(plan.edges)
    lane = net.getLane(plan.lane_at[-1][2])
    out: list[str] = []
    covered = 0.0
    while covered < min_length_m:
        edge = lane.getEdge()
        on_ring = edge.getID() in rn.roundabout_edges
        best, best_key = None, None
        for ln in edge.getLanes():
            for c in ln.getOutgoing():
                to = c.getToLane()
                if (c.getDirection() == "t" or to.getEdge().getID() in taken
                        or to.getEdge().getFunction() == "internal" or not to.allows("passenger")):
                    continue
                stays_on_ring = on_ring and to.getEdge().getID() in rn.roundabout_edges
                key = (stays_on_ring, ln is not lane, abs(ln.getIndex() - lane.getIndex()),
                       abs(_turn_angle_deg(ln, to)), to.getIndex())
                if best_key is None or key < best_key:
                    best, best_key = c, key
        if best is None:
            break
        via = best.getViaLaneID()
        while via:  # internal lanes through the junction count towards the run-out
            vl = net.getLane(via)
            covered += float(vl.getLength())
            nxt = vl.getOutgoing()
            via = nxt[0].getViaLaneID() if nxt else ""
        lane = best.getToLane()
        out.append(lane.getEdge().getID())
        taken.add(out[-1])
        covered += float(lane.getLength())
    return out


def locate_on(plan: RoutePlan, point: np.ndarray, s_min: float, s_max: float) -> float:
    """Arc length [m] on ``plan`` of the point of its centerline nearest to ``point`` (on the
    segments between vertices), searched between ``s_min`` and ``s_max``."""
    pt = np.asarray(point, dtype=np.float64).reshape(-1)
    if pt.shape != (2,) or not np.all(np.isfinite(pt)):
        raise ValueError(f"locate_on: point must be a finite (x, y), got {point!r}")
    i0 = max(int(np.searchsorted(plan.s, s_min)) - 1, 0)
    i1 = min(int(np.searchsorted(plan.s, s_max)) + 1, len(plan.s) - 1)
    if i1 <= i0:
        return float(plan.s[i0])
    a = plan.xy[i0:i1]
    ab = plan.xy[i0 + 1:i1 + 1] - a
    u = np.clip(((pt - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12), 0.0, 1.0)
    d = np.hypot(*(pt - a - u[:, None] * ab).T)
    j = int(d.argmin())
    return float(plan.s[i0 + j] + u[j] * (plan.s[i0 + j + 1] - plan.s[i0 + j]))


def edges_end_s(plan: RoutePlan, num_edges: int) -> float:
    """[m] arc length at which the plan leaves its first ``num_edges`` edges: the end of the
    lane piece of edge ``num_edges - 1`` (where the next junction's internal lanes start)."""
    if not 1 <= num_edges <= len(plan.edges):
        raise ValueError(f"edges_end_s: num_edges must be in [1, {len(plan.edges)}], "
                         f"got {num_edges}")
    normal = [s1 for _, s1, lid in plan.lane_at if not lid.startswith(":")]
    return float(normal[num_edges - 1])


def truncate_plan(plan: RoutePlan, num_edges: int) -> RoutePlan:
    """The part of ``plan`` along its first ``num_edges`` edges, in the same arc lengths: what
    the route up to its goal offers (scenario sites, families), without a run-out past it."""
    if num_edges == len(plan.edges):
        return plan
    cut = edges_end_s(plan, num_edges)
    keep = plan.s <= cut
    def before(items: list, key=lambda it: it[0]) -> list:
        return [it for it in items if key(it) < cut]
    return RoutePlan(
        edges=list(plan.edges[:num_edges]), xy=plan.xy[keep], s=plan.s[keep],
        maneuvers=plan.maneuvers[plan.maneuvers[:, 0] < cut].reshape(-1, 4),
        speed_limit=plan.speed_limit[keep],
        lane_at=[(s0, min(s1, cut), lid) for s0, s1, lid in plan.lane_at if s0 < cut],
        stop_lines=before(plan.stop_lines), junctions=before(plan.junctions),
        lane_changes=before(plan.lane_changes), merges=before(plan.merges, key=lambda m: m),
        roundabout_entries=before(plan.roundabout_entries))


@dataclass
class ExtendedRoute:
    """A route with its closed-loop run-out: ``plan`` drives on past the route's end."""
    plan: RoutePlan          # lane-level plan over the route's edges + the run-out's
    route: RoutePlan         # ``plan`` cut at the route's last edge (same arc lengths)
    end_s: float             # [m] arc length on ``plan`` of the original route's end point
    runout_edges: list[str]  # edges past the route's end (empty: dead end / no run-out)


def extend_route(rn: RoadNetwork, plan: RoutePlan, runout_m: float = RUNOUT_M) -> ExtendedRoute:
    """``plan`` continued by a run-out of at least ``runout_m`` [m] (``runout_edges``), planned
    lane by lane over edges + run-out. The original end point is located on the new centerline
    (lane choices near the end may move it a little). A run-out edge that makes the plan fail
    or adds a turn tighter than ``MAX_ROUTE_CURVATURE`` or changes the route's own maneuvers
    (action, hint, exit number) is dropped with those after it; with no run-out left the plan is
    the original one."""
    extra = runout_edges(rn, plan, runout_m)
    n = len(plan.edges)
    while extra:
        try:
            ext = plan_route(rn, list(plan.edges) + extra)
        except NoRouteError:
            extra = extra[:-1]
            continue
        cut = edges_end_s(ext, n)
        if max_curvature(ext.xy[ext.s >= cut - 5.0]) > MAX_ROUTE_CURVATURE:
            extra = extra[:-1]
            continue
        route = truncate_plan(ext, n)
        if not np.array_equal(route.maneuvers[:, 1:], plan.maneuvers[:, 1:]):
            extra = extra[:-1]
            continue
        end_s = locate_on(ext, plan.xy[-1], cut - 20.0, cut + 20.0)
        return ExtendedRoute(ext, route, end_s, extra)
    return ExtendedRoute(plan, plan, plan.length, [])

"""A loaded SUMO network with the geometry the world needs: lanes, junctions, drivable area.

Coordinates are SUMO's network coordinates (metres, x east, y north), which are the world frame of
the project.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sumolib
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union
from shapely.strtree import STRtree

SHOULDER_M = 0.3  # [m] paved margin beside lanes and junctions (SUMO shapes are curb-exact)
# [m] paved margin beside a junction's internal lanes: a junction is paved beyond its lane
# markings (curb radii; SUMO's junction shape can be cut inside the internal lanes' own sweep),
# and a turning car's front corners sweep outside the lane it follows (off-tracking: 0.4-0.9 m
# on the 8-15 m radii of city turns)
JUNCTION_SHOULDER_M = 1.0
# [s] a light link that shows no green (nor yellow, off, or stop-then-go) this long from t = 0 is
# "held red": SUMO's game maps switch some lights by hand and give their phases 10,000 s, so a
# route through such a link waits at red for the whole scene (routing.random_route avoids them)
HELD_RED_HORIZON_S = 300.0
PASSABLE_LIGHT_STATES = frozenset("GgysOo")  # SUMO link states a car may drive on
HIGHWAY_SPEED_MPS = 22.0  # [m/s] edges at or above this speed (or typed motorway) count as highway


@dataclass
class LaneGeom:
    lane_id: str
    edge_id: str
    index: int
    shape: np.ndarray   # (n, 2) centerline
    width: float        # [m]
    internal: bool


def held_red_links(root: ET.Element, horizon_s: float = HELD_RED_HORIZON_S
                   ) -> set[tuple[str, int]]:
    """(tls id, link index) of every link of a static light program (``<tlLogic>``, the first
    program of each light) that shows no passable state (PASSABLE_LIGHT_STATES) during the first
    ``horizon_s`` of the simulation; the program's cycle position at t = 0 is -offset mod cycle
    (SUMO: phase 0 begins at t = offset). Actuated programs switch on demand: never held."""
    out: set[tuple[str, int]] = set()
    seen: set[str] = set()
    for tl in root.iter("tlLogic"):
        tls = tl.get("id", "")
        if tls in seen or tl.get("type", "static") != "static":
            continue
        seen.add(tls)
        phases = [(float(p.get("duration", "0")), p.get("state", "")) for p in tl.iter("phase")]
        cycle = sum(d for d, _ in phases)
        if not phases or cycle <= 0:
            continue
        n = max(len(st) for _, st in phases)
        passable = [False] * n
        t = -(-float(tl.get("offset", "0")) % cycle)   # start of phase 0 relative to t = 0
        while t < horizon_s:
            for d, st in phases:
                if t + d > 0 and t < horizon_s:
                    for i, c in enumerate(st):
                        passable[i] = passable[i] or c in PASSABLE_LIGHT_STATES
                t += d
        out.update((tls, i) for i in range(n) if not passable[i])
    return out


class RoadNetwork:
    """Wraps ``sumolib.net.Net`` (with internal lanes) and caches geometry as numpy arrays."""

    def __init__(self, net_file: str | Path):
        path = Path(net_file)
        if not path.is_file():
            raise ValueError(f"{path}: network file does not exist")
        if path.stat().st_size == 0:
            raise ValueError(f"{path}: network file is empty")
        try:
            tree = ET.parse(path)
        except ET.ParseError as err:
            raise ValueError(f"{path}: malformed network XML ({err})") from None
        try:
            self.net = sumolib.net.readNet(str(path), withInternal=True)
        except Exception as err:  # sumolib raises bare exceptions on bad content
            raise ValueError(f"{path}: not a readable SUMO network ({err})") from None
        self.path = path
        self.name = path.name.replace(".net.xml", "")
        self.lanes: dict[str, LaneGeom] = {}
        for edge in self.net.getEdges(withInternal=True):
            internal = edge.getFunction() == "internal"
            for lane in edge.getLanes():
                if not lane.allows("passenger"):
                    continue
                shape = np.asarray(lane.getShape(), dtype=np.float64)[:, :2]
                self.lanes[lane.getID()] = LaneGeom(lane.getID(), edge.getID(), lane.getIndex(),
                                                    shape, float(lane.getWidth()), internal)
        if not any(not g.internal for g in self.lanes.values()):
            raise ValueError(f"{path}: network has no lanes for passenger cars")
        self.drivable_edges = [e for e in self.net.getEdges(withInternal=False)
                               if any(ln.allows("passenger") for ln in e.getLanes())]
        self.roundabout_edges: set[str] = set()
        for rb in self.net.getRoundabouts():
            self.roundabout_edges.update(rb.getEdges())
        self.junction_shapes: list[np.ndarray] = []
        for node in self.net.getNodes():
            shp = node.getShape()
            if len(shp) >= 3:
                self.junction_shapes.append(np.asarray(shp, dtype=np.float64)[:, :2])
        self.held_red_links = held_red_links(tree.getroot())
        (x0, y0), (x1, y1) = self.net.getBBoxXY()
        self.bbox = (float(x0), float(y0), float(x1), float(y1))
        self._drivable = None
        self._parts: list[np.ndarray] | None = None
        self._segments: tuple[np.ndarray, ...] | None = None

    # ---- classification used by the maneuver hints --------------------------------------------
    def is_highway(self, edge_id: str) -> bool:
        e = self.net.getEdge(edge_id)
        t = e.getType() or ""
        return ("motorway" in t and "link" not in t) or ("trunk" in t and "link" not in t) or (
            e.getSpeed() >= HIGHWAY_SPEED_MPS and "link" not in t)

    def left_neighbour(self, lane_id: str) -> str | None:
        """The same-direction lane left of ``lane_id`` (SUMO index + 1) that cars may use, or
        None (no such lane, or an unknown lane)."""
        return self._neighbour(lane_id, +1)

    def right_neighbour(self, lane_id: str) -> str | None:
        """The same-direction lane right of ``lane_id`` (SUMO index - 1) that cars may use, or
        None."""
        return self._neighbour(lane_id, -1)

    def _neighbour(self, lane_id: str, step: int) -> str | None:
        edge_id, idx = lane_id.rsplit("_", 1)
        if not self.net.hasEdge(edge_id):
            return None
        edge = self.net.getEdge(edge_id)
        k = int(idx) + step
        if not 0 <= k < len(edge.getLanes()) or not edge.getLanes()[k].allows("passenger"):
            return None
        return f"{edge_id}_{k}"

    def is_ramp(self, edge_id: str) -> bool:
        return "_link" in (self.net.getEdge(edge_id).getType() or "")

    def is_tunnel(self, edge_id: str) -> bool:
        e = self.net.getEdge(edge_id)
        params = e.getParams() if hasattr(e, "getParams") else {}
        return params.get("tunnel", "no") not in ("no", "") or "tunnel" in (e.getType() or "")

    # ---- drivable area --------------------------------------------------------------------------
    def drivable_parts(self) -> list[np.ndarray]:
        """The drivable area as simple polygons (Q, 2) whose union it is: each lane (centerline
        buffered by half its width plus a SHOULDER_M shoulder, JUNCTION_SHOULDER_M for a
        junction's internal lanes, round ends) and each junction shape (plus the shoulder).
        This is the form ``sng.collision.DrivableArea`` takes (a point is drivable when inside
        any polygon)."""
        if self._parts is None:
            geoms = []
            for g in self.lanes.values():
                if len(g.shape) >= 2 and np.ptp(g.shape, axis=0).max() > 0:
                    # round ends: consecutive lanes meeting at an angle leave no wedge between
                    # their ends (a flat end's corner is where the next lane's is not)
                    margin = JUNCTION_SHOULDER_M if g.internal else SHOULDER_M
                    geoms.append(LineString(g.shape).buffer(
                        g.width / 2.0 + margin, cap_style=1, join_style=2))
            for shp in self.junction_shapes:
                poly = Polygon(shp)
                poly = poly if poly.is_valid else poly.buffer(0)
                geoms.append(poly.buffer(SHOULDER_M, join_style=2))
            simple = []
            for geom in geoms:
                for part in getattr(geom, "geoms", [geom]):
                    if part.geom_type == "Polygon" and part.area > 1e-3:
                        simple.append(Polygon(part.exterior))  # lanes have no holes
            self._part_geoms = simple
            self._parts = [np.asarray(p.exterior.coords, dtype=np.float64)[:-1] for p in simple]
            self._tree = STRtree(simple)
        return self._parts

    def drivable_polygon(self):
        """Shapely union of ``drivable_parts`` (for plotting and area statistics)."""
        if self._drivable is None:
            self.drivable_parts()
            self._drivable = unary_union(self._part_geoms)
        return self._drivable

    def local_drivable(self, x: float, y: float, radius: float) -> list[np.ndarray]:
        """The ``drivable_parts`` that reach into the square of half-size ``radius`` at (x, y)."""
        parts = self.drivable_parts()
        idx = self._tree.query(box(x - radius, y - radius, x + radius, y + radius))
        return [parts[i] for i in sorted(int(i) for i in idx)]

    def lanes_near(self, x: float, y: float, radius: float) -> list[LaneGeom]:
        """Non-internal and internal lanes whose centerline comes within ``radius`` of (x, y),
        sorted by lane id.

        The same set as sumolib's ``getNeighboringLanes(x, y, radius, includeJunctions=True)``
        (distance to the lane shape extended to its edge's junction centres, internal lanes as
        they are), computed on all segments at once: 0.1-0.5 ms instead of ~8 ms a call."""
        if self._segments is None:
            self._build_segments()
        a, ab, ab2, owner = self._segments
        near = ((a[:, 0] - x) ** 2 + (a[:, 1] - y) ** 2 < (radius + self._seg_len_max) ** 2)
        a, ab, ab2, owner = a[near], ab[near], ab2[near], owner[near]
        ap = np.array([x, y]) - a
        u = np.clip((ap * ab).sum(1) / np.where(ab2 > 0, ab2, 1.0), 0.0, 1.0)
        d2 = ((ap - u[:, None] * ab) ** 2).sum(1)
        hit = np.unique(owner[d2 < radius * radius])
        return [self._segment_lanes[i] for i in hit]

    def _build_segments(self) -> None:
        """Segments of every passenger lane's junction-extended shape, lanes sorted by id."""
        ids = sorted(self.lanes)
        starts, vecs, owner = [], [], []
        for i, lid in enumerate(ids):
            lane = self.net.getLane(lid)
            pts = np.asarray(lane.getShape(True), dtype=np.float64)[:, :2]
            if len(pts) < 2:
                pts = np.concatenate([pts, pts])
            starts.append(pts[:-1])
            vecs.append(np.diff(pts, axis=0))
            owner.append(np.full(len(pts) - 1, i))
        a, ab = np.concatenate(starts), np.concatenate(vecs)
        ab2 = (ab * ab).sum(1)
        self._seg_len_max = float(np.sqrt(ab2.max())) if len(ab2) else 0.0
        self._segments = (a, ab, ab2, np.concatenate(owner))
        self._segment_lanes = [self.lanes[lid] for lid in ids]

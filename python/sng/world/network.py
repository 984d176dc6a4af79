"""A loaded SUMO network with the geometry the world needs: lanes, junctions, drivable area.

Coordinates are SUMO's network coordinates (metres, x east, y north), which are the world frame of
the project.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HIGHWAY_SPEED_MPS = 22.0  # [m/s] edges at or above this speed (or typed motorway) count as highway


@dataclass
class LaneGeom:
    lane_id: str
    edge_id: str
    index: int
    shape: np.ndarray   # (n, 2) centerline
    width: float        # [m]
    internal: bool


class RoadNetwork:
    """Wraps ``sumolib.net.Net`` (with internal lanes) and caches geometry as numpy arrays."""

    def __init__(self, net_file: str | Path):
        import sumolib

        path = Path(net_file)
        if not path.is_file():
            raise ValueError(f"{path}: network file does not exist")
        if path.stat().st_size == 0:
            raise ValueError(f"{path}: network file is empty")
        try:
            ET.parse(path)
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
        (x0, y0), (x1, y1) = self.net.getBBoxXY()
        self.bbox = (float(x0), float(y0), float(x1), float(y1))
        self._drivable = None

    # ---- classification used by the maneuver hints --------------------------------------------
    def is_highway(self, edge_id: str) -> bool:
        e = self.net.getEdge(edge_id)
        t = e.getType() or ""
        return ("motorway" in t and "link" not in t) or ("trunk" in t and "link" not in t) or (
            e.getSpeed() >= HIGHWAY_SPEED_MPS and "link" not in t)

    def is_ramp(self, edge_id: str) -> bool:
        return "_link" in (self.net.getEdge(edge_id).getType() or "")

    def is_tunnel(self, edge_id: str) -> bool:
        e = self.net.getEdge(edge_id)
        params = e.getParams() if hasattr(e, "getParams") else {}
        return params.get("tunnel", "no") not in ("no", "") or "tunnel" in (e.getType() or "")

    # ---- drivable area --------------------------------------------------------------------------
    def drivable_polygon(self):
        """Shapely (multi)polygon: union of every lane (buffered by half its width) and junction."""
        if self._drivable is None:
            from shapely.geometry import LineString, Polygon
            from shapely.ops import unary_union

            parts = []
            for g in self.lanes.values():
                if len(g.shape) >= 2:
                    parts.append(LineString(g.shape).buffer(g.width / 2.0, cap_style=2,
                                                            join_style=2))
            for shp in self.junction_shapes:
                poly = Polygon(shp)
                if not poly.is_valid:
                    poly = poly.buffer(0)
                parts.append(poly)
            self._drivable = unary_union(parts).buffer(0.05).buffer(-0.05)
        return self._drivable

    def local_drivable(self, x: float, y: float, radius: float) -> list[np.ndarray]:
        """Exterior rings (Q, 2) of the drivable area within a square of half-size ``radius``."""
        from shapely.geometry import box

        clip = self.drivable_polygon().intersection(box(x - radius, y - radius, x + radius,
                                                        y + radius))
        geoms = getattr(clip, "geoms", [clip])
        out = []
        for g in geoms:
            if g.geom_type == "Polygon" and not g.is_empty:
                out.append(np.asarray(g.exterior.coords, dtype=np.float64))
                out.extend(np.asarray(h.coords, dtype=np.float64) for h in g.interiors)
        return out

    def lanes_near(self, x: float, y: float, radius: float) -> list[LaneGeom]:
        """Non-internal and internal lanes whose centerline comes within ``radius`` of (x, y)."""
        found = self.net.getNeighboringLanes(x, y, radius, includeJunctions=True)
        return [self.lanes[ln.getID()] for ln, _ in sorted(found, key=lambda t: t[0].getID())
                if ln.getID() in self.lanes]

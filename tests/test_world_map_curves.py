"""Curves of the generated maps are drawn densely: a coarse polyline turns by several degrees at
each vertex, and a driver that follows the route centerline (the expert, any planner) gets a
curvature spike per vertex, so its speed limit and comfort ripple along the curve."""

from __future__ import annotations

import numpy as np
import pytest

from sng.world import maps
from sng.world.expert import ExpertParams, RouteGeometry
from sng.world.network import RoadNetwork
from sng.world.routing import plan_route

MAX_TURN_PER_VERTEX_DEG = 3.0


def _turns_deg(shape: np.ndarray) -> np.ndarray:
    d = np.diff(shape, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-6]
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return np.degrees(np.abs(np.diff(heading)))


@pytest.fixture(scope="module")
def nets(tmp_path_factory) -> dict[str, RoadNetwork]:
    d = tmp_path_factory.mktemp("curves")
    return {k: RoadNetwork(maps.build_map(k, 7, d / k)) for k in ("roundabout", "highway")}


def test_ramps_turn_at_most_3_deg_per_vertex(nets):
    edges = [e for e in nets["highway"].net.getEdges() if e.getID().startswith("ramp_")]
    assert edges, "highway: no ramp_* edges"
    worst = max(float(_turns_deg(np.asarray(ln.getShape())[:, :2]).max(initial=0.0))
                for e in edges for ln in e.getLanes())
    assert worst <= MAX_TURN_PER_VERTEX_DEG, f"ramps: {worst:.1f} deg at a vertex"


def test_roundabout_rings_have_a_vertex_every_2_m(nets):
    edges = [e for e in nets["roundabout"].net.getEdges() if e.getID().startswith("ring")]
    assert edges, "roundabout: no ring* edges"
    longest = max(float(np.hypot(*np.diff(np.asarray(ln.getShape())[:, :2], axis=0).T).max())
                  for e in edges for ln in e.getLanes())
    assert longest <= maps.CURVE_POINT_SPACING_M + 0.5, f"ring segment of {longest:.1f} m"


def test_junction_curves_have_netconverts_fine_detail(nets):
    """Internal lanes that turn by more than 30 deg are drawn with many points."""
    counts = []
    for e in nets["highway"].net.getEdges(withInternal=True):
        if not e.getID().startswith(":"):
            continue
        for ln in e.getLanes():
            shape = np.asarray(ln.getShape())[:, :2]
            if len(shape) > 2 and _turns_deg(shape).sum() > 30.0:
                counts.append(len(shape))
    assert counts, "no turning internal lane"
    assert min(counts) >= maps.INTERNAL_LINK_POINTS - 2, counts


def test_expert_speed_limit_does_not_ripple_along_a_ramp(nets):
    """Along an on-ramp the curvature speed limit follows the curve, without a dip per vertex."""
    net = nets["highway"].net
    ramp = next(e for e in net.getEdges() if e.getID().startswith("ramp_") and "_on" in e.getID())
    nxt = next(iter(ramp.getOutgoing()))
    plan = plan_route(nets["highway"], [ramp.getID(), nxt.getID()])
    geo = RouteGeometry(plan, ExpertParams())
    inside = (geo.s > 5.0) & (geo.s < ramp.getLength())
    v = geo.v_profile[inside]
    assert len(v) > 100 and np.all(np.isfinite(v))
    # total variation over the range: one slow-down and speed-up per curve of the S is ~2-6, a
    # dip at every vertex (the former 10 m polyline) ~16
    ratio = float(np.abs(np.diff(v)).sum() / max(v.max() - v.min(), 1e-6))
    assert ratio < 9.0, (f"speed limit ripples (variation / range {ratio:.1f}): "
                         f"{np.round(v[::10], 1)}")

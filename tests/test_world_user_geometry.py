"""Real-network geometry the expert must drive (issue 15): kinks in lane shapes rounded within
the lane, the drivable area at lane joins and junctions, lights held red by hand-switched
10,000 s phases, a lane shape of one repeated point."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from sng.world import maps
from sng.world.network import JUNCTION_SHOULDER_M, SHOULDER_M, RoadNetwork, held_red_links
from sng.world.routing import (
    KINK_MAX_SHIFT_M,
    RESAMPLE_M,
    SMOOTH_WINDOW_M,
    _moving_average,
    _resample,
    arc_length,
    max_curvature,
    smooth_centerline,
)


def _corner(deg: float, leg_m: float = 50.0) -> np.ndarray:
    th = math.radians(deg)
    return np.array([[-leg_m, 0.0], [0.0, 0.0], [leg_m * math.cos(th), leg_m * math.sin(th)]])


def _curvature(xy: np.ndarray) -> np.ndarray:
    h = np.unwrap(np.arctan2(np.gradient(xy[:, 1]), np.gradient(xy[:, 0])))
    return np.abs(np.gradient(h, arc_length(xy)))


@pytest.mark.parametrize("deg, factor", [(20.0, 0.35), (30.0, 0.35), (40.0, 0.5), (50.0, 0.9)])
def test_kink_is_rounded_within_the_lane(deg, factor):
    """The kink's curvature falls to `factor` of what the 2 m average alone leaves; the sharper
    the kink, the less a 0.4 m cut can round it (50 deg: a 3.9 m radius at most)."""
    poly = _corner(deg)
    raw = _resample(poly, RESAMPLE_M)
    xy = smooth_centerline(raw)
    fine = _resample(_moving_average(raw, SMOOTH_WINDOW_M), RESAMPLE_M)
    assert _curvature(xy).max() < factor * _curvature(fine).max()
    shift = max(LineString(poly).distance(Point(p)) for p in xy)
    assert shift < KINK_MAX_SHIFT_M + 0.35      # the 2 m average's own cut on top
    assert np.allclose(xy[0], poly[0]) and np.allclose(xy[-1], poly[-1], atol=1e-6)
    assert np.allclose(np.diff(arc_length(xy)), RESAMPLE_M, atol=0.05)


def test_straight_and_gentle_curves_stay_put():
    line = _resample(np.array([[0.0, 0.0], [100.0, 0.0]]), RESAMPLE_M)
    assert np.allclose(smooth_centerline(line)[:, 1], 0.0)
    t = np.linspace(0, math.pi / 2, 300)
    arc = np.stack([40 * np.sin(t), 40 - 40 * np.cos(t)], 1)        # r = 40 m
    xy = smooth_centerline(_resample(arc, RESAMPLE_M))
    assert max(LineString(arc).distance(Point(p)) for p in xy) < 0.1
    assert max_curvature(xy) == pytest.approx(1 / 40, rel=0.2)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_short_centerlines(n):
    xy = _resample(np.array([[0.0, 0.0], [0.5 * (n - 1) + 1e-9, 0.0]]), RESAMPLE_M)[:n]
    out = smooth_centerline(xy)
    assert len(out) >= 1 and np.all(np.isfinite(out))


def _tl(phases: list[tuple[float, str]], kind: str = "static", offset: float = 0.0,
        tls: str = "J") -> ET.Element:
    root = ET.Element("net")
    tl = ET.SubElement(root, "tlLogic", id=tls, type=kind, programID="0", offset=str(offset))
    for d, st in phases:
        ET.SubElement(tl, "phase", duration=str(d), state=st)
    return root


@pytest.mark.parametrize("phases, kind, offset, held", [
    ([(30, "Gr"), (3, "yr"), (30, "rG"), (3, "ry")], "static", 0, set()),          # cycles
    ([(4, "yr"), (2, "rr"), (10000, "Gr"), (4, "yr")], "static", 0, {("J", 1)}),   # game map
    ([(10000, "rG"), (4, "ry")], "static", 0, {("J", 0)}),
    ([(10000, "rG"), (10, "Gr")], "static", 5, set()),  # offset 5: the 10 s green at t = 0
    ([(10000, "rr")], "actuated", 0, set()),             # switches on demand: never held
    ([(10000, "rs"), (4, "rr")], "static", 0, {("J", 0)}),   # 's': stop, then drive
    ([], "static", 0, set()),
])
def test_held_red_links(phases, kind, offset, held):
    assert held_red_links(_tl(phases, kind, offset)) == held


def test_held_red_links_on_the_wheels_maps():
    game = Path(maps.sumo_home()) / "tools" / "game"
    cross = RoadNetwork(game / "cross" / "cross.net.xml")
    assert cross.held_red_links == set()    # its light cycles (33 s phases)
    a10 = RoadNetwork(game / "A10KW" / "osm.net.xml")
    assert a10.held_red_links and all(t.startswith("GS_") for t, _ in a10.held_red_links)


NET = """<?xml version="1.0" encoding="UTF-8"?>
<net version="1.16" junctionCornerDetail="5" limitTurnSpeed="5.50">
    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,100.00,60.00" origBoundary="0,0,1,1"
              projParameter="!"/>
    <edge id=":B_0" function="internal">
        <lane id=":B_0_0" index="0" speed="13.89" length="0.10" shape="50.00,-1.60 50.05,-1.60"/>
    </edge>
    <edge id="AB" from="A" to="B" priority="1">
        <lane id="AB_0" index="0" speed="13.89" length="50.00" shape="0.00,-1.60 50.00,-1.60"/>
    </edge>
    <edge id="BC" from="B" to="C" priority="1">
        <lane id="BC_0" index="0" speed="13.89" length="58.31"
              shape="50.05,-1.60 50.05,-1.60 100.00,58.40"/>
    </edge>
    <junction id="A" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0,0 0,-3.2"/>
    <junction id="B" type="priority" x="50.00" y="0.00" incLanes="AB_0" intLanes=":B_0_0"
              shape="50,0 50,-3.2"/>
    <junction id="C" type="dead_end" x="100.00" y="60.00" incLanes="BC_0" intLanes=""
              shape="100,60 100,57"/>
    <connection from="AB" to="BC" fromLane="0" toLane="0" via=":B_0_0" dir="l" state="M"/>
    <connection from=":B_0" to="BC" fromLane="0" toLane="0" dir="l" state="M"/>
</net>
"""


@pytest.fixture
def bent_net(tmp_path) -> RoadNetwork:
    """Two lanes meeting at a 50 deg corner at (50, -1.6), the second with a repeated point."""
    path = tmp_path / "bent.net.xml"
    path.write_text(NET)
    return RoadNetwork(path)


def test_drivable_area_has_no_wedge_at_a_lane_joint(bent_net):
    area = unary_union([Polygon(p) for p in bent_net.drivable_parts()])
    # outside the bend, 1.2 m from the joint: beyond both lanes' flat ends, inside round ones
    d = np.array([math.cos(math.radians(-65)), math.sin(math.radians(-65))])
    assert area.covers(Point(*(np.array([50.05, -1.6]) + 1.2 * d)))
    # the lanes' own margins are kept: 1.6 + 0.3 m beside AB, nothing beyond
    assert area.covers(Point(25.0, -1.6 - 1.6 - SHOULDER_M + 0.05))
    assert not area.covers(Point(25.0, -1.6 - 1.6 - SHOULDER_M - 0.05))


def test_internal_lanes_get_the_junction_margin(bent_net):
    parts = bent_net.drivable_parts()
    internal = LineString(bent_net.lanes[":B_0_0"].shape)
    widths = [Polygon(p).hausdorff_distance(internal) for p in parts
              if Polygon(p).contains(internal.centroid)]
    assert max(widths) >= bent_net.lanes[":B_0_0"].width / 2 + JUNCTION_SHOULDER_M - 1e-6


def test_lane_of_one_repeated_point_is_skipped_by_the_speed_limit():
    from sng.eval.data import ego_lane_speed_limit
    from sng.eval.handmade import straight_road_scene

    class S:  # the sample fields ego_lane_speed_limit reads
        ego_pose = np.array([50.0, 0.0, 0.0])
        lanes = [np.array([[50.0, 0.0], [50.0, 0.0]]), straight_road_scene().lanes[0]]
        lane_ids = ["dot_0", "e0_0"]

    assert ego_lane_speed_limit(S(), {"dot_0": 5.0, "e0_0": 13.89}) == 13.89


@pytest.mark.parametrize("future_x, speed_mps, gone_from", [
    ([5.0, 10.0, 15.0, 20.0], 10.0, None),      # 10 m/s
    ([5.0, 10.0, 15.0, 20.0], 0.0, None),       # its speed unknown (0): 5 m is no jump
    ([5.0, 10.0, 60.0, 65.0], 10.0, 2),         # a teleport at the third pose
    ([30.0, 35.0, 40.0, 45.0], 10.0, 0),        # at once
    ([5.0, np.nan, 15.0, 20.0], 10.0, None),    # a gap (out of range) is not a jump
    ([0.0, 0.1, 18.7, 18.8], 0.0, 2),           # queued, then 18.6 m in 0.5 s: a teleport
    ([18.6, 18.7, 18.8, 18.9], 0.0, 0),         # standing, then 18.6 m at once
    ([19.0, 38.0, 57.0, 76.0], 38.0, None),     # 38 m/s
    ([0.5, 2.0, 4.5, 8.0, 12.5], 0.0, None),    # 4 m/s^2 from rest
    ([], 0.0, None),
])
def test_drop_teleports(future_x, speed_mps, gone_from):
    from sng.sample import OBJ_VX
    from sng.world.scene import drop_teleports

    n = len(future_x)
    objects = np.zeros((1, 10))
    objects[0, OBJ_VX] = speed_mps
    future = np.zeros((1, n, 3))
    future[0, :, 0] = future_x
    out = drop_teleports(objects, future)
    assert out.shape == future.shape
    keep = n if gone_from is None else gone_from
    assert np.array_equal(out[0, :keep], future[0, :keep], equal_nan=True)
    assert np.isnan(out[0, keep:]).all()


def test_a_lane_change_is_no_teleport():
    from sng.sample import OBJ_VX
    from sng.world.scene import drop_teleports

    objects = np.zeros((1, 10))
    objects[0, OBJ_VX] = 10.0
    future = np.zeros((1, 4, 3))
    future[0, :, 0] = [5.0, 10.0, 15.0, 20.0]
    future[0, 1:, 1] = 3.5                      # SUMO changes lanes in one step
    assert np.array_equal(drop_teleports(objects, future), future)
    assert drop_teleports(np.zeros((0, 10)), np.zeros((0, 8, 3))).shape == (0, 8, 3)

"""Maps and routes of the traffic world: generators, bad input, route continuity, maneuvers."""

from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from sng.enums import Action, Hint
from sng.world import maps, routing
from sng.world.network import RoadNetwork

KINDS = ("grid", "roundabout", "highway")


@pytest.fixture(scope="module")
def map_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("maps")


@pytest.fixture(scope="module")
def nets(map_dir) -> dict[str, RoadNetwork]:
    return {k: RoadNetwork(maps.build_map(k, 7, map_dir / k)) for k in KINDS}


@pytest.mark.parametrize("kind", KINDS)
def test_generator_is_seeded(kind, tmp_path):
    a = maps.build_map(kind, 11, tmp_path / "a").read_bytes()
    b = maps.build_map(kind, 11, tmp_path / "b").read_bytes()
    c = maps.build_map(kind, 12, tmp_path / "c").read_bytes()
    assert a == b
    assert a != c


def test_grid_has_lanes_turn_lanes_and_lights(nets):
    rn = nets["grid"]
    counts = {e.getLaneNumber() for e in rn.drivable_edges}
    assert counts <= {1, 2, 3, 4} and len(counts) >= 2  # 1-3 lanes + a turn lane on approaches
    assert len(rn.net.getTrafficLights()) >= 4


def test_roundabout_town_has_roundabouts_of_3_to_5_arms(nets):
    rn = nets["roundabout"]
    rbs = rn.net.getRoundabouts()
    assert rbs
    for rb in rbs:
        assert 3 <= len(rb.getNodes()) <= 5


def test_highway_has_ramps_and_motorway(nets):
    rn = nets["highway"]
    ids = [e.getID() for e in rn.drivable_edges]
    assert any(rn.is_ramp(e) for e in ids)
    assert any(rn.is_highway(e) for e in ids)


def test_osm_import_from_pyrosm_extract(tmp_path):
    rn = RoadNetwork(maps.build_map("osm", 0, tmp_path))  # pyrosm's test_pbf, no download
    assert len(rn.drivable_edges) > 10
    plan = routing.random_route(rn, random.Random(0), min_len=100.0, max_len=2000.0)
    assert np.linalg.norm(np.diff(plan.xy, axis=0), axis=1).max() <= 0.5 + 1e-6


BAD_MAPS = [
    ("missing", None, "does not exist"),
    ("empty.net.xml", "", "empty"),
    ("broken.net.xml", "<net><edge id='a'>", "malformed"),
    ("nolanes.net.xml", '<net version="1.20"><location netOffset="0,0" convBoundary="0,0,1,1" '
     'origBoundary="0,0,1,1" projParameter="!"/></net>', "no lanes"),
]


@pytest.mark.parametrize("name,content,message", BAD_MAPS)
def test_bad_map_is_a_clear_error(tmp_path, name, content, message):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    with pytest.raises(ValueError, match=message) as err:
        RoadNetwork(path)
    assert str(path) in str(err.value)


@pytest.mark.parametrize("name,content,message", [
    ("map.txt", "x", "unknown map format"), ("empty.osm", "", "empty"),
    ("missing.osm", None, "does not exist")])
def test_bad_user_map_file(tmp_path, name, content, message):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    with pytest.raises(ValueError, match=message):
        maps.load_user_map(path, tmp_path / "out")


def test_unknown_kind():
    with pytest.raises(ValueError, match="unknown 'moon'"):
        maps.build_map("moon", 0, "/tmp")


@pytest.mark.parametrize("kind", KINDS)
def test_routes_are_continuous(nets, kind):
    rn = nets[kind]
    rng = random.Random(3)
    for _ in range(8):
        plan = routing.random_route(rn, rng)
        gaps = np.linalg.norm(np.diff(plan.xy, axis=0), axis=1)
        assert gaps.max() <= 0.5 + 1e-6
        # the centerline starts on the first lane and ends on the last one
        first = rn.lanes[plan.lane_at[0][2]].shape
        assert np.linalg.norm(plan.xy[0] - first[0]) < 3.0
        assert np.all(np.diff(plan.maneuvers[:, 0]) >= 0)
        assert np.all((plan.maneuvers[:, 0] >= 0) & (plan.maneuvers[:, 0] <= plan.length))


def _heading_change(plan: routing.RoutePlan, s: float) -> float:
    def yaw(at: float) -> float:
        i = int(np.clip(np.searchsorted(plan.s, at), 1, len(plan.s) - 1))
        d = plan.xy[i] - plan.xy[i - 1]
        return math.atan2(d[1], d[0])
    d = yaw(s + 30.0) - yaw(max(s - 8.0, 0.0))
    return math.degrees(math.atan2(math.sin(d), math.cos(d)))


def test_maneuver_actions_agree_with_turn_geometry(nets):
    seen = set()
    for kind in ("grid", "highway"):
        rn = nets[kind]
        rng = random.Random(5)
        for _ in range(20):
            plan = routing.random_route(rn, rng)
            for s, action, _, _ in plan.maneuvers:
                if s + 30.0 > plan.length or s < 8.0:
                    continue
                dh = _heading_change(plan, s)
                if action == Action.TURN_LEFT:
                    assert dh > 45.0, (kind, s, dh)
                elif action == Action.TURN_RIGHT:
                    assert dh < -45.0, (kind, s, dh)
                elif action == Action.STRAIGHT:
                    assert abs(dh) < 30.0, (kind, s, dh)
                seen.add(int(action))
    assert {Action.TURN_LEFT, Action.TURN_RIGHT, Action.STRAIGHT} <= seen


def test_roundabout_exit_numbers_count_exits_on_the_ring(nets):
    rn = nets["roundabout"]
    rb_edges = rn.roundabout_edges
    checked = 0
    for e_in in [e for e in rn.drivable_edges if e.getID().startswith("in")]:
        for e_out in [e for e in rn.drivable_edges if e.getID().startswith("out")]:
            try:
                plan = routing.plan_route(rn, routing.shortest_edges(rn, e_in.getID(),
                                                                     e_out.getID()))
            except routing.NoRouteError:
                continue
            entries = [m for m in plan.maneuvers if m[1] == Action.ENTER_ROUNDABOUT]
            if not entries or len([e for e in plan.edges if e.startswith("out")]) != 1:
                continue
            # exits passed on the first ring = ring edges travelled on it (every ring node
            # of a generated town has an arm or the link road)
            ring = []
            for e in plan.edges[1:]:
                if e not in rb_edges:
                    break
                ring.append(e)
            m = entries[0]
            assert m[2] == Hint.TAKE_ROUNDABOUT_EXIT
            assert int(m[3]) == len(ring), (plan.edges, m)
            checked += 1
    assert checked >= 3


def test_no_route_is_a_clear_error(nets):
    rn = nets["highway"]
    with pytest.raises(routing.NoRouteError, match="empty edge list"):
        routing.plan_route(rn, [])
    with pytest.raises(routing.NoRouteError, match="not in"):
        routing.shortest_edges(rn, "nope", rn.drivable_edges[0].getID())
    # the two carriageways are not connected: eastbound start to westbound end
    east = next(e for e in rn.drivable_edges if e.getID().startswith("he_0"))
    west = next(e for e in rn.drivable_edges if e.getID().endswith("hw_0"))
    with pytest.raises(routing.NoRouteError, match="no path"):
        routing.shortest_edges(rn, east.getID(), west.getID())
    with pytest.raises(routing.NoRouteError, match="no connection"):
        routing.plan_route(rn, [east.getID(), west.getID()])


def test_drivable_parts_cover_every_route(nets):
    from sng import collision

    for kind, rn in nets.items():
        area = collision.DrivableArea(rn.drivable_parts())
        plan = routing.random_route(rn, random.Random(1))
        assert all(area.Contains(p) for p in plan.xy[::4]), kind


def _lane_strip(shape, width: float, trim_m: float):
    """Lane polygon without trim_m at either end (where lanes meet at junctions)."""
    from shapely.geometry import LineString
    from shapely.ops import substring

    line = LineString(shape)
    if line.length <= 2 * trim_m:
        return None
    return substring(line, trim_m, line.length - trim_m).buffer(width / 2, cap_style="flat")


@pytest.mark.parametrize("seed", range(6))
def test_joining_road_leaves_each_roundabout_towards_the_other(tmp_path, seed):
    rn = RoadNetwork(maps.build_map("roundabout", seed, tmp_path))
    if not rn.net.hasEdge("link_ab"):
        pytest.skip(f"seed {seed}: one roundabout, no joining road")
    centres = [np.mean([n.getCoord() for n in rn.net.getNodes()
                        if n.getID().startswith(f"r{k}_")], axis=0) for k in (0, 1)]
    link = rn.net.getEdge("link_ab")
    for k, node in ((0, link.getFromNode()), (1, link.getToNode())):
        out = np.asarray(node.getCoord()) - centres[k]
        towards = centres[1 - k] - centres[k]
        angle = math.acos(np.dot(out, towards) / np.linalg.norm(out) / np.linalg.norm(towards))
        assert angle < 0.5, (seed, k, node.getID(), angle)
    # and it does not run over the rings' lanes
    rings = [_lane_strip(ln.getShape(), ln.getWidth(), 0.0) for e in rn.net.getEdges()
             if e.getID().startswith("ring") for ln in e.getLanes()]
    for eid in ("link_ab", "link_ba"):
        for ln in rn.net.getEdge(eid).getLanes():
            strip = _lane_strip(ln.getShape(), ln.getWidth(), 3.0)
            assert max(strip.intersection(r).area for r in rings) < 0.5, (seed, ln.getID())


@pytest.mark.parametrize("seed", [0, 3, 1002])
def test_highway_ramps_do_not_overlap_the_arterials(tmp_path, seed):
    rn = RoadNetwork(maps.build_map("highway", seed, tmp_path))
    arterial = [_lane_strip(ln.getShape(), ln.getWidth(), 0.0) for e in rn.net.getEdges()
                if e.getType() == "highway.primary" for ln in e.getLanes()]
    ramps = [e for e in rn.net.getEdges() if e.getID().startswith("ramp_")]
    assert ramps
    for e in ramps:
        for ln in e.getLanes():
            strip = _lane_strip(ln.getShape(), ln.getWidth(), 1.0)
            worst = max(strip.intersection(a).area for a in arterial)
            assert worst < 0.5, (seed, ln.getID(), worst)


def test_random_routes_have_no_hairpins(nets):
    for kind, rn in nets.items():
        for k in range(4):
            plan = routing.random_route(rn, random.Random(f"hairpin-{k}"), 250.0, 900.0)
            assert routing.max_curvature(plan.xy) <= routing.MAX_ROUTE_CURVATURE, (kind, k)


@pytest.mark.parametrize("seed", [1001, 1002, 2001])
def test_a_map_with_few_routes_in_range_still_gives_one(tmp_path, seed):
    # highway 0 has a single 150-350 m route: the closed-loop suite's --seed 1 and 2 used to
    # fail with NoRouteError there; a longer last search finds it
    import random

    rn = RoadNetwork(maps.build_map("highway", 0, tmp_path))
    plan = routing.random_route(rn, random.Random(f"scene-{seed}"), 150.0, 350.0)
    assert 75.0 <= sum(rn.net.getEdge(e).getLength() for e in plan.edges) <= 350.0

"""Closed-loop run-out: the route the world gives the ego goes on past the goal (issue 5: the
expert braked for the route's end ~150 m before the goal; Bench2Drive routes are completed when
their end is reached, not stopped at)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from sng.world import maps, routing
from sng.world.closed_loop import GOAL_MARGIN_M, ClosedLoopWorld
from sng.world.network import RoadNetwork
from sng.world.scene import SceneSpec, WorldCache

# a 227 m grid route that ends at a junction with a way on (no red light when the expert gets
# there with seed 1): with the run-out the expert drives through its goal
THROUGH_ROUTE = ("D2C2", "D2C2.117.60", "C2C3", "C2C3.99.70")
# a 209 m route that ends on an edge into the grid's fringe: a dead end (only a U-turn leaves it)
DEAD_END_ROUTE = ("right1D1.41.80", "D1D0", "D1D0.99.70", "D0right0")


@pytest.fixture(scope="module")
def grid(tmp_path_factory) -> str:
    return str(maps.build_map("grid", 3, tmp_path_factory.mktemp("runout")))


@pytest.fixture(scope="module")
def rn(grid: str) -> RoadNetwork:
    return WorldCache().net(grid)


def _front(world: ClosedLoopWorld) -> float:
    return world.params.ego_length - world.params.rear_overhang


def test_runout_continues_the_routes_last_lane(rn: RoadNetwork) -> None:
    plan = routing.plan_route(rn, list(THROUGH_ROUTE))
    ext = routing.extend_route(rn, plan)
    assert ext.runout_edges and ext.plan.edges == list(THROUGH_ROUTE) + ext.runout_edges
    assert not set(ext.runout_edges) & set(THROUGH_ROUTE)
    # the first run-out edge is reached by a connection out of the route's last lane
    last = rn.net.getLane(plan.lane_at[-1][2])
    assert ext.runout_edges[0] in {c.getTo().getID() for c in last.getOutgoing()}
    # the run-out covers RUNOUT_M (lanes and junctions; the 2 m smoothing shortens it a little)
    assert ext.plan.length - ext.end_s >= 0.95 * routing.RUNOUT_M
    # up to the goal the extended centerline is the route's own
    assert ext.end_s == pytest.approx(plan.length, abs=1.0)
    on = plan.s <= plan.length - 2.0
    ex = np.interp(plan.s[on], ext.plan.s, ext.plan.xy[:, 0])
    ey = np.interp(plan.s[on], ext.plan.s, ext.plan.xy[:, 1])
    assert np.max(np.hypot(ex - plan.xy[on, 0], ey - plan.xy[on, 1])) < 0.3
    # the route's own maneuvers and stop lines, at the same arc lengths; the run-out adds its own
    assert len(ext.route.maneuvers) == len(plan.maneuvers)
    np.testing.assert_allclose(ext.route.maneuvers, plan.maneuvers, atol=0.5)
    assert len(ext.route.stop_lines) == len(plan.stop_lines)
    assert len(ext.plan.stop_lines) > len(plan.stop_lines)
    assert ext.route.s[-1] <= ext.end_s + 1.0 and ext.route.edges == list(THROUGH_ROUTE)


def test_dead_end_route_has_no_runout(rn: RoadNetwork) -> None:
    plan = routing.plan_route(rn, list(DEAD_END_ROUTE))
    assert routing.runout_edges(rn, plan) == []
    ext = routing.extend_route(rn, plan)
    assert ext.plan is plan and ext.route is plan and ext.end_s == plan.length


@pytest.mark.parametrize("bad", [math.nan, -1.0, math.inf])
def test_runout_length_is_checked(rn: RoadNetwork, bad: float) -> None:
    plan = routing.plan_route(rn, list(THROUGH_ROUTE))
    with pytest.raises(ValueError, match="min_length_m"):
        routing.runout_edges(rn, plan, bad)
    with pytest.raises(ValueError, match="runout_m"):
        ClosedLoopWorld(SceneSpec(str(rn.path), 1), render=False, runout_m=bad)


@pytest.mark.parametrize("length_m", [0.0, 1.0, 100.0, 1e6])
def test_runout_edges_lengths(rn: RoadNetwork, length_m: float) -> None:
    plan = routing.plan_route(rn, list(THROUGH_ROUTE))
    extra = routing.runout_edges(rn, plan, length_m)
    if length_m == 0.0:
        assert extra == []
        return
    assert extra, "a 1 m run-out takes one edge"
    assert len(set(extra)) == len(extra) and not set(extra) & set(THROUGH_ROUTE)  # no loops
    lane_m = sum(rn.net.getEdge(e).getLength() for e in extra)
    if length_m <= 100.0:
        # stops as soon as it covers the length (its last edge is what takes it past)
        assert lane_m - rn.net.getEdge(extra[-1]).getLength() < length_m
    else:
        # runs until a dead end or a loop: the last edge has no way on that is not taken
        last = rn.net.getEdge(extra[-1])
        taken = set(extra) | set(THROUGH_ROUTE)
        assert all(c.getDirection() == "t" or c.getTo().getID() in taken
                   for ln in last.getLanes() for c in ln.getOutgoing())


def test_locate_on_rejects_nan(rn: RoadNetwork) -> None:
    plan = routing.plan_route(rn, list(THROUGH_ROUTE))
    with pytest.raises(ValueError, match="point"):
        routing.locate_on(plan, np.array([math.nan, 0.0]), 0.0, plan.length)
    assert routing.locate_on(plan, plan.xy[10], 0.0, plan.length) == pytest.approx(plan.s[10])


def test_truncate_plan_keeps_all_edges_as_is(rn: RoadNetwork) -> None:
    plan = routing.plan_route(rn, list(THROUGH_ROUTE))
    assert routing.truncate_plan(plan, len(plan.edges)) is plan
    for bad in (0, len(plan.edges) + 1):
        with pytest.raises(ValueError, match="num_edges"):
            routing.edges_end_s(plan, bad)


def _drive_to_goal(grid: str, edges: tuple[str, ...], runout_m: float, steps: int = 10_000):
    world = ClosedLoopWorld(SceneSpec(grid, 1, vehicles=5, max_duration_s=60.0,
                                      route_edges=edges), render=False, runout_m=runout_m)
    obs = world.reset()
    planner = world.expert_planner()
    poses = [obs.ego_pose]
    for _ in range(steps):
        if obs.done:
            break
        obs = world.step(planner.plan(obs)).state
        poses.append(obs.ego_pose)
    world.close()
    return world, obs, np.array(poses)


def test_expert_drives_through_the_goal(grid: str) -> None:
    world, obs, _ = _drive_to_goal(grid, THROUGH_ROUTE, routing.RUNOUT_M)
    base = routing.plan_route(world.rn, list(THROUGH_ROUTE))
    # the goal is where it was: the original end, less the margins
    assert world.goal_s == pytest.approx(base.length - GOAL_MARGIN_M - _front(world), abs=1.0)
    assert world.plan.length > world.route_end_s + 90.0
    assert obs.done and obs.route_s >= world.goal_s and obs.t < 60.0
    assert len(obs.route_xy) == len(world.plan.xy)      # the ego is given the run-out
    assert obs.ego_state["vx"] > 5.0, obs.ego_state     # through the goal, not stopping at it
    # without the run-out the expert brakes for the route's end and crawls into its goal
    old, obs0, _ = _drive_to_goal(grid, THROUGH_ROUTE, 0.0)
    assert old.plan.length == pytest.approx(base.length) and old.goal_s == pytest.approx(
        world.goal_s, abs=1.0)
    assert obs0.done and obs0.ego_state["vx"] < 2.0, obs0.ego_state


def test_dead_end_goal_and_drive_as_without_runout(grid: str) -> None:
    a, _, poses_a = _drive_to_goal(grid, DEAD_END_ROUTE, routing.RUNOUT_M, steps=40)
    b, _, poses_b = _drive_to_goal(grid, DEAD_END_ROUTE, 0.0, steps=40)
    assert a.goal_s == b.goal_s and a.route_end_s == a.plan.length == b.plan.length
    assert np.array_equal(poses_a, poses_b)


def test_random_routes_keep_their_start_with_a_runout(rn: RoadNetwork) -> None:
    # the run-out changes the lanes chosen near the end at most: the start, where the ego is
    # put, stays (arc length and pose)
    for k in range(6):
        plan = routing.random_route(rn, random.Random(f"scene-{k}"), 150.0, 350.0)
        ext = routing.extend_route(rn, plan)
        q = plan.s[plan.s <= 100.0]
        for j in range(2):
            np.testing.assert_allclose(np.interp(q, ext.plan.s, ext.plan.xy[:, j]),
                                       np.interp(q, plan.s, plan.xy[:, j]), atol=0.05)
        assert ext.end_s == pytest.approx(plan.length, abs=1.5)


def test_runout_length_covers_the_experts_brake_onset(rn: RoadNetwork) -> None:
    from sng.world.closed_loop import RUNOUT_SPEED_WINDOW_M, runout_length_m
    from sng.world.expert import ExpertParams

    p = ExpertParams()
    plan = routing.plan_route(rn, list(THROUGH_ROUTE))
    v = float(plan.speed_limit[plan.s >= plan.length - RUNOUT_SPEED_WINDOW_M].max())
    onset = (v * p.speed_factor) ** 2 / (2 * p.brake_onset)
    assert runout_length_m(plan, p, 0.0) == 0.0                       # no run-out stays none
    assert runout_length_m(plan, p, 1.0) == pytest.approx(onset)      # the braking decides
    assert runout_length_m(plan, p, 1e4) == 1e4                       # the minimum decides
    fast = routing.RoutePlan(**{**plan.__dict__, "speed_limit": np.full_like(plan.s, 25.0)})
    assert runout_length_m(fast, p) == pytest.approx((25.0 * p.speed_factor) ** 2
                                                     / (2 * p.brake_onset))
    for bad in (math.nan, -1.0):
        with pytest.raises(ValueError, match="min_m"):
            runout_length_m(plan, p, bad)


def test_observed_drivable_area_covers_a_4s_plan_at_speed(grid: str) -> None:
    # with the run-out the expert reaches its goal at full speed; its 4 s plan then reaches up
    # to ~100 m ahead, past the dataset's 60 m area (a highway replan failed DAC there)
    from shapely.geometry import Point, Polygon
    from shapely.ops import unary_union

    world = ClosedLoopWorld(SceneSpec(grid, 1, vehicles=0, route_edges=THROUGH_ROUTE),
                            render=False)
    with world:
        obs = world.reset()
    area = unary_union([Polygon(p).buffer(0) for p in obs.drivable_area])
    ahead = (world.plan.s >= obs.route_s) & (world.plan.s <= obs.route_s + 100.0)
    outside = [xy for xy in world.plan.xy[ahead] if not area.covers(Point(xy))]
    assert not outside, f"{len(outside)} route points within 100 m ahead are not drivable"


@pytest.mark.parametrize("lateral_m", [0.0, 1.5, 3.0, 6.0, 20.0])
def test_off_road_check_on_near_parts_is_the_whole_areas(rn: RoadNetwork, lateral_m: float) -> None:
    from sng.world import checks
    from sng.world.closed_loop import OFF_ROAD_RADIUS_M

    plan = routing.plan_route(rn, list(THROUGH_ROUTE))
    d = np.gradient(plan.xy, plan.s, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    for k in range(0, len(plan.s), 25):
        x = plan.xy[k, 0] - lateral_m * np.sin(yaw[k])
        y = plan.xy[k, 1] + lateral_m * np.cos(yaw[k])
        pose = np.array([x, y, yaw[k]])
        assert checks.ego_off_road(pose, rn.local_drivable(x, y, OFF_ROAD_RADIUS_M)) == \
            checks.ego_off_road(pose, rn.local_drivable(x, y, 60.0)), (k, lateral_m)


def test_a_route_ending_on_a_roundabout_ring_runs_out_at_its_exit(tmp_path) -> None:
    # roundabout town 3, route of the demo (roundabout3_r4): it ends on the ring, told to take
    # the first exit; driving on round the ring would make that the second
    rn = WorldCache().net(str(maps.build_map("roundabout", 3, tmp_path)))
    plan = routing.plan_route(rn, ["in0_1", "ring0_1"])
    ext = routing.extend_route(rn, plan, 1e3)
    assert ext.runout_edges and ext.runout_edges[0] not in rn.roundabout_edges
    assert np.array_equal(ext.plan.maneuvers[: len(plan.maneuvers), 1:], plan.maneuvers[:, 1:])
    assert int(ext.plan.maneuvers[0, 3]) == int(plan.maneuvers[0, 3]) == 1

"""World pieces behind the staged events: a parked obstruction stays put, the lead brakes as
staged, the expert's ring give-way reads right indicators, sites are found on suitable lanes."""

from __future__ import annotations

import random

import numpy as np
import pytest

from sng.world import maps
from sng.world.expert import Environment, ExpertDriver, ExpertState
from sng.world.network import RoadNetwork
from sng.world.routing import random_route, route_side_lanes
from sng.world.scenarios import BRAKE_DECEL, EmergencyBrake, Overtaking
from sng.world.scene import WorldCache
from sng.world.sim import TrafficSim


@pytest.fixture(scope="module")
def grid(tmp_path_factory: pytest.TempPathFactory) -> RoadNetwork:
    return RoadNetwork(maps.build_map("grid", 0, tmp_path_factory.mktemp("g")))


@pytest.fixture(scope="module")
def town(tmp_path_factory: pytest.TempPathFactory) -> RoadNetwork:
    return RoadNetwork(maps.build_map("roundabout", 3, tmp_path_factory.mktemp("r")))


def _plan_with_site(rn: RoadNetwork, scenario, seed: int = 1):
    rng = random.Random(f"scene-{seed}")
    for _ in range(40):
        plan = random_route(rn, rng, 150.0, 350.0)
        site = scenario.find_site(plan, rn, 5.0)
        if site is not None:
            return plan, site
    raise AssertionError("no route with a site")


def test_overtaking_site_is_on_a_lane_with_a_free_neighbour(grid: RoadNetwork) -> None:
    _, site = _plan_with_site(grid, Overtaking())
    assert grid.left_neighbour(site.lane_id) is not None
    assert not site.lane_id.startswith(":")
    assert 45.0 <= site.s <= 165.0 + 1e-9
    lane_len = grid.net.getLane(site.lane_id).getLength()
    assert 0.0 < site.lane_pos <= lane_len


def test_route_side_lanes_name_the_lane_beside_the_obstruction(grid: RoadNetwork) -> None:
    plan, site = _plan_with_site(grid, Overtaking())
    rows = route_side_lanes(plan, grid)
    assert rows.shape == (len([p for p in plan.lane_at if p[1] > p[0]]), 4)
    assert np.all(rows[1:, 0] >= rows[:-1, 1] - 1e-9)  # ordered, not overlapping
    assert np.all(rows[:, 2] >= 0) and np.all(rows[:, 3] <= 0)
    at = [r for r in rows if r[0] <= site.s < r[1]]
    assert len(at) == 1
    lane = grid.lanes[site.lane_id]
    left = grid.lanes[grid.left_neighbour(site.lane_id)]
    assert at[0][2] == pytest.approx(0.5 * (lane.width + left.width))
    for (_s0, _s1, lid), row in zip(plan.lane_at, rows):
        if lid.startswith(":"):  # a junction's internal lane: no lane beside it
            assert row[2] == row[3] == 0.0


@pytest.mark.parametrize("lane_id", ["", "nosuchedge_0", "A0B0_99"])
def test_left_neighbour_of_unknown_lanes_is_none(grid: RoadNetwork, lane_id: str) -> None:
    assert grid.left_neighbour(lane_id or "x_0") is None


def test_parked_obstruction_stays_past_the_teleport_time(grid: RoadNetwork) -> None:
    _, site = _plan_with_site(grid, Overtaking())
    sc = Overtaking()
    with TrafficSim(grid, seed=1, vehicles=10) as sim:
        sc.stage(sim, site)
        x0 = sim.rear_and_speed(sc.vid)
        for _ in range(300):   # 30 s, past SUMO's 20 s time-to-teleport
            sim.step()
        x1 = sim.rear_and_speed(sc.vid)
    assert np.allclose(x0, x1, atol=1e-6) and x1[2] == 0.0


def test_lead_brakes_at_the_staged_deceleration(grid: RoadNetwork) -> None:
    sc = EmergencyBrake()
    plan, site = _plan_with_site(grid, sc)
    s_lead = next(a for a, b in sc._straight if b - a >= 31.0)
    with TrafficSim(grid, seed=1, vehicles=0) as sim:
        sc.stage(sim, site, plan, 6.0)
        speeds = []
        for _ in range(200):
            _, _, v = sim.rear_and_speed(sc.vid)
            if sc.phase != "follow":
                speeds.append(v)   # from the step the lead began to brake
            # the ego 10 m behind the lead on a straight: the trigger's conditions hold
            sc.step(sim, sim.time, s_lead - 10.0, lambda x, y: (s_lead, 0.0))
            sim.step()
            if sc.phase == "holding":
                break
        v_end = sim.vehicle_speed(sc.vid)
    assert sc.happened and sc.phase == "holding"
    dv = -np.diff(speeds)
    assert len(dv) >= 5 and speeds[0] >= 5.0
    assert np.allclose(dv[:-1], BRAKE_DECEL * sim.step_s, atol=1e-6) and v_end == 0.0


def _ring_plan(rn: RoadNetwork):
    rng = random.Random("ring")
    for _ in range(40):
        plan = random_route(rn, rng, 100.0, 300.0)
        if plan.roundabout_entries:
            return plan
    raise AssertionError("no route through a roundabout")


@pytest.mark.parametrize("signals, busy", [(None, True), ([0], True), ([2], True), ([1], False),
                                           ([3], False)])
def test_ring_give_way_ignores_vehicles_indicating_right(town: RoadNetwork, signals,
                                                         busy: bool) -> None:
    plan = _ring_plan(town)
    expert = ExpertDriver(plan)
    s_e, edges, _ = plan.roundabout_entries[0]
    p = expert.params
    st = ExpertState(s=s_e - p.stop_margin - (p.ego_length - p.rear_overhang) - 10.0, v=0.0)
    ex, ey, _ = expert.geo.pose(s_e)
    ring_lane = f"{min(edges)}_0"
    obj = np.array([[ex + 4.0, ey, 0.0, 4.6, 1.85, 1.5, 0.0, 0.0, 1.0, 7.0]])
    env = Environment(obj, {}, [ring_lane], signals)
    assert expert.give_way.ring_busy(st, env) is busy


def test_dataset_scenes_reject_a_staged_event(grid: RoadNetwork) -> None:
    from sng.world.scene import SceneSpec, simulate

    with pytest.raises(ValueError, match="scenario"):
        simulate(SceneSpec(str(grid.path), seed=1, scenario="overtaking"), WorldCache())


def test_closed_loop_world_rejects_an_unknown_scenario(grid: RoadNetwork) -> None:
    from sng.world.closed_loop import ClosedLoopWorld
    from sng.world.scene import SceneSpec

    world = ClosedLoopWorld(SceneSpec(str(grid.path), seed=1, scenario="parade"), render=False)
    with pytest.raises(ValueError, match="parade"):
        world.reset()
    world.close()


@pytest.mark.parametrize("scenario", ["overtaking", "emergency_brake"])
@pytest.mark.parametrize("seed", [1, 2, 1001, 1002, 2001])
def test_staging_succeeds_across_seeds(grid: RoadNetwork, scenario: str, seed: int) -> None:
    # seed 1002 used to fail: the obstruction's stop lay 4 mm behind its rounded depart position
    from sng.world.closed_loop import ClosedLoopWorld
    from sng.world.scene import SceneSpec

    world = ClosedLoopWorld(SceneSpec(str(grid.path), seed=seed, vehicles=30,
                                      min_route_m=150.0, max_route_m=350.0, scenario=scenario),
                            render=False)
    world.reset()
    try:
        assert world.sim.has_vehicle(world.scenario.vid)
    finally:
        world.close()

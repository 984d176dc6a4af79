"""Closed-loop world: the expert as a planner drives through SUMO traffic, same seed same result."""

from __future__ import annotations

import numpy as np
import pytest

from sng.eval.config import PdmConfig
from sng.eval.simulation import simulate_plans
from sng.geometry import ego_to_world
from sng.world import maps
from sng.world.closed_loop import ClosedLoopWorld
from sng.world.scene import SceneSpec


@pytest.fixture(scope="module")
def grid(tmp_path_factory) -> str:
    return str(maps.build_map("grid", 3, tmp_path_factory.mktemp("cl")))


def _drive(path: str, seed: int, steps: int, render: bool = False):
    world = ClosedLoopWorld(SceneSpec(path, seed, max_duration_s=60.0), render=render)
    obs = world.reset()
    planner = world.expert_planner()
    results, poses = [], [obs.ego_pose]
    for _ in range(steps):
        r = world.step(planner.plan(obs))
        results.append(r)
        obs = r.state
        poses.append(obs.ego_pose)
        if obs.done:
            break
    world.close()
    return results, np.array(poses), obs


def test_expert_planner_drives_the_route_safely(grid):
    results, poses, obs = _drive(grid, 1, 80, render=True)
    assert obs.image_front is not None and obs.image_front.shape == (256, 512, 3)
    assert sum(r.progress_m for r in results) > 20.0
    assert not any(r.collisions for r in results)
    assert not any(r.off_road for r in results)
    assert not any(r.red_light for r in results)
    assert not any(r.invalid_trajectory for r in results)
    assert set(obs.ego_state) == {"x", "y", "yaw", "vx", "vy", "ax", "ay", "yaw_rate"}
    assert obs.route_xy.shape[1] == 2 and obs.maneuvers.shape[1] == 4
    assert len(obs.object_lanes) == len(obs.objects)


def test_route_s_is_the_egos_arc_length_not_the_nearest_vertex(grid):
    # The expert plans from obs.route_s while its plan is expressed from obs.ego_pose: an arc
    # length rounded to the centerline's 0.5 m vertices (up to 0.25 m off) made every plan start
    # with an acceleration step of up to 2 m/s^2 (issue 5: lon. jerk of the closed-loop expert).
    world = ClosedLoopWorld(SceneSpec(grid, 1, max_duration_s=60.0), render=False)
    obs = world.reset()
    planner = world.expert_planner()
    geo = world._expert.geo
    along, on_vertex = [], 0
    for _ in range(40):
        obs = world.step(planner.plan(obs)).state
        x, y, yaw = geo.pose(obs.route_s)
        ex, ey = obs.ego_pose[0] - x, obs.ego_pose[1] - y
        along.append(abs(ex * np.cos(yaw) + ey * np.sin(yaw)))
        on_vertex += bool(np.any(np.abs(geo.s - obs.route_s) < 1e-9))
    world.close()
    assert max(along) < 0.02, max(along)
    assert on_vertex < 5


def test_same_seed_same_result(grid):
    _, a, _ = _drive(grid, 2, 30)
    _, b, _ = _drive(grid, 2, 30)
    assert np.array_equal(a, b)


@pytest.mark.parametrize("bad", [np.full((8, 3), np.nan), np.zeros((7, 3)), np.zeros((0, 3))])
def test_invalid_trajectory_brakes_and_is_reported(grid, bad):
    world = ClosedLoopWorld(SceneSpec(grid, 1), render=False)
    obs = world.reset()
    v0 = obs.ego_state["vx"]
    # the tracker's actuator lag (nuPlan's, 0.2 s): the brake acts from the second step on
    first, second = world.step(bad), world.step(bad)
    world.close()
    assert first.invalid_trajectory and second.invalid_trajectory
    assert v0 > 0.0 and second.state.ego_state["vx"] < first.state.ego_state["vx"] <= v0
    assert second.state.ego_state["ax"] < 0.0


def test_step_before_reset():
    with pytest.raises(RuntimeError, match="reset"):
        _unreset_step()


def _unreset_step():
    world = object.__new__(ClosedLoopWorld)
    world.sim = None
    world.step(np.zeros((8, 3)))


def test_the_worlds_ego_drives_a_plan_as_the_scorer_simulates_it(grid):
    """By default the world moves its ego with the PDM score's tracker (TrackerEgo): each step
    lands where the first 0.1 s of the scorer's simulation of the command puts it."""
    cfg = PdmConfig()
    world = ClosedLoopWorld(SceneSpec(grid, 1, max_duration_s=60.0), render=False)
    obs = world.reset()
    planner = world.expert_planner()
    try:
        for _ in range(30):
            plan = planner.plan(obs)
            tracker = world.ego_motion
            st = simulate_plans(plan, obs.ego_state["vx"], cfg.tracker, cfg.ego, cfg.num_steps,
                                tracker.accel_mps2, tracker.steer_rad)
            want = ego_to_world(np.array([[st.x[0, 1], st.y[0, 1], st.yaw[0, 1]]]),
                                obs.ego_pose)[0]
            obs = world.step(plan).state
            np.testing.assert_allclose(obs.ego_pose[:2], want[:2], atol=1e-6)
            assert obs.ego_state["vx"] == pytest.approx(float(st.speed[0, 1]), abs=1e-9)
    finally:
        world.close()
    assert obs.ego_state["vx"] > 1.0  # it drove

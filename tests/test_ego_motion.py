"""The closed loops' ego motion (sng.ego_motion, sng.eval.simulation.TrackerEgo): one step of the
world's ego is the first step of the PDM score's own simulation of the plan."""

from __future__ import annotations

import numpy as np
import pytest

from sng.eval.config import PdmConfig
from sng.eval.handmade import straight_plan
from sng.eval.simulation import TrackerEgo, simulate_plans
from sng.geometry import ego_to_world


def curved_plan(speed_mps: float, curvature_1pm: float) -> np.ndarray:
    """(8, 3) ego-frame plan on an arc of constant curvature at constant speed."""
    s = speed_mps * 0.5 * np.arange(1, 9)
    yaw = curvature_1pm * s
    return np.stack([np.sin(yaw) / curvature_1pm, (1 - np.cos(yaw)) / curvature_1pm, yaw], -1)


def scorer_step(plan, pose, speed, accel, steer, cfg):
    """The world pose, speed and actuators after the first 0.1 s of the scorer's simulation."""
    st = simulate_plans(plan, speed, cfg.tracker, cfg.ego, cfg.num_steps, accel, steer)
    local = np.array([[st.x[0, 1], st.y[0, 1], st.yaw[0, 1]]])
    return (ego_to_world(local, pose)[0], float(st.speed[0, 1]), float(st.accel[0, 1]),
            float(st.steer[0, 1]))


def test_tracker_ego_steps_as_the_scorer_simulates_and_carries_its_actuators() -> None:
    cfg = PdmConfig()
    ego = TrackerEgo(cfg)
    pose, v = np.array([12.0, -4.0, 2.5]), 8.0
    ego.reset(v)
    accel, steer = 0.0, 0.0
    for k, plan in enumerate([curved_plan(9.0, 0.05), curved_plan(9.0, 0.05),
                              straight_plan(6.0, -2.0), curved_plan(7.0, -0.08)]):
        want_pose, want_v, accel, steer = scorer_step(plan, pose, v, accel, steer, cfg)
        moved = ego.step(pose, v, plan, cfg.tracker.dt_s)
        np.testing.assert_allclose(moved.pose[:2], want_pose[:2], atol=1e-9, err_msg=f"step {k}")
        assert np.cos(moved.pose[2] - want_pose[2]) == pytest.approx(1.0, abs=1e-12)
        assert moved.speed_mps == pytest.approx(want_v, abs=1e-9)
        assert moved.accel_mps2 == pytest.approx((want_v - v) / cfg.tracker.dt_s, abs=1e-9)
        assert (ego.accel_mps2, ego.steer_rad) == pytest.approx((accel, steer), abs=1e-12)
        pose, v = moved.pose, moved.speed_mps
    assert abs(steer) > 1e-3  # the arcs steered: the carried steering angle was not trivially 0
    ego.reset(v)
    assert (ego.accel_mps2, ego.steer_rad) == (0.0, 0.0)


def test_tracker_ego_follows_a_straight_plan_and_brakes_on_none() -> None:
    ego = TrackerEgo()
    ego.reset(10.0)
    yaw = np.pi / 2                                 # heading north: the plan turns with the ego
    pose, v = np.array([5.0, -3.0, yaw]), 10.0
    for _ in range(10):                             # 1 s of a 10 m/s plan
        moved = ego.step(pose, v, straight_plan(10.0), 0.1)
        pose, v = moved.pose, moved.speed_mps
    assert v == pytest.approx(10.0, abs=0.05)
    np.testing.assert_allclose(pose, [5.0, 7.0, yaw], atol=0.05)
    assert abs(moved.yaw_rate_rps) < 1e-6 and abs(moved.accel_mps2) < 0.5
    speeds = [v]
    for _ in range(10):                             # an invalid plan: braking straight ahead
        moved = ego.step(pose, v, None, 0.1)        # (the tracker's actuator lag: a step late)
        assert moved.speed_mps <= v and moved.pose[1] >= pose[1] - 1e-9
        assert moved.pose[0] == pytest.approx(5.0, abs=1e-6)
        pose, v = moved.pose, moved.speed_mps
        speeds.append(v)
    assert speeds[-1] < speeds[0] - 3.0 and moved.accel_mps2 < -3.0


def test_tracker_ego_step_must_be_the_trackers() -> None:
    with pytest.raises(ValueError, match="must be the tracker's dt_s"):
        TrackerEgo().step(np.zeros(3), 5.0, straight_plan(5.0), 0.05)

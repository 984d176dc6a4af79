"""Navigation following, open-loop L2 and the baseline planners on hand-made scenes."""

from __future__ import annotations

import numpy as np
import pytest

from sng.eval.handmade import straight_plan, straight_road_scene, t_junction_scene
from sng.eval.navigation import aggregate_navigation, navigation_following
from sng.eval.openloop import l2_errors, openloop_l2
from sng.eval.planners import (
    ConstantVelocity,
    ExpertReplay,
    Observation,
    PdmClosedPlanner,
    Planner,
)
from sng.eval.route import RouteProgress
from sng.geometry import resample_polyline, world_to_ego


def follow_route(scene, route_xy: np.ndarray, speed: float) -> np.ndarray:
    """(8, 3) ego-frame plan along route_xy from the ego at constant speed."""
    s0 = RouteProgress(route_xy, scene.ego_pose).s_ego
    poses = resample_polyline(route_xy, s0 + speed * 0.5 * np.arange(1, 9))
    return world_to_ego(poses, scene.ego_pose)


def test_right_branch_succeeds_wrong_exit_fails() -> None:
    left = t_junction_scene(route_turns_left=True)
    right_route = t_junction_scene(route_turns_left=False).route_xy
    good = navigation_following(left, follow_route(left, left.route_xy, 6.0))
    assert good.maneuver == "turn_left" and good.branch_decided
    assert good.adherence == 1.0 and not good.wrong_branch and good.success
    bad = navigation_following(left, follow_route(left, right_route, 6.0))
    assert bad.branch_decided and bad.wrong_branch and not bad.success
    ahead = navigation_following(left, straight_plan(6.0))   # straight on through the junction
    assert ahead.wrong_branch and not ahead.success
    # Stopping before the junction decides nothing.
    slow = navigation_following(left, straight_plan(1.0))
    assert not slow.branch_decided and not slow.wrong_branch
    agg = aggregate_navigation([good, bad, ahead, slow])
    assert agg["wrong_branch_rate"] == pytest.approx(2 / 3)
    assert agg["branches_decided"] == 3
    assert agg["success_by_maneuver"]["turn_left"] == {"n": 4, "success_rate": 0.5}


def test_route_adherence_share_of_poses() -> None:
    scene = straight_road_scene("adherence")
    plan = straight_plan(10.0)
    plan[4:, 1] = 3.5    # last 4 of 8 poses in the next lane
    assert navigation_following(scene, plan).adherence == 0.5
    assert navigation_following(scene, straight_plan(10.0)).adherence == 1.0
    with pytest.raises(ValueError, match="plan must be a finite"):
        bad = straight_plan(10.0)
        bad[0, 0] = np.nan
        navigation_following(scene, bad)


def test_aggregate_empty() -> None:
    agg = aggregate_navigation([])
    assert agg["scenes"] == 0 and np.isnan(agg["route_adherence"])


def test_openloop_l2() -> None:
    expert = straight_plan(10.0)
    plan = expert.copy()
    plan[:, 1] += 1.0                       # 1 m lateral everywhere
    plan[5, 0] += 2.0                       # and at 3 s also 2 m longitudinal
    m = openloop_l2(np.stack([plan, expert]), np.stack([expert, expert]))
    assert m["l2_1s"] == pytest.approx(0.5)
    assert m["l2_3s"] == pytest.approx(np.sqrt(5) / 2)
    assert m["b2d_avg_l2"] == pytest.approx(0.5)
    assert np.isnan(openloop_l2(np.zeros((0, 8, 3)), np.zeros((0, 8, 3)))["l2_1s"])
    with pytest.raises(ValueError, match="must match"):
        l2_errors(np.zeros((2, 8, 3)), np.zeros((1, 8, 3)))
    with pytest.raises(ValueError, match="NaN"):
        l2_errors(np.full((1, 8, 3), np.nan), np.zeros((1, 8, 3)))


def test_baseline_planners() -> None:
    scene = straight_road_scene("baselines", speed_mps=8.0)
    planners: list[Planner] = [ExpertReplay(), ConstantVelocity(), PdmClosedPlanner()]
    for p in planners:
        assert isinstance(p, Planner)
        obs = Observation.from_scene(scene, privileged=p.privileged)
        plan = p.plan(obs)
        assert plan.shape == (8, 3) and np.all(np.isfinite(plan))
    np.testing.assert_allclose(ConstantVelocity().plan(Observation.from_scene(scene))[:, 0],
                               8.0 * 0.5 * np.arange(1, 9))
    with pytest.raises(ValueError, match="privileged"):
        ExpertReplay().plan(Observation.from_scene(scene))
    # The public observation carries no future of objects or of the expert.
    obs = Observation.from_scene(scene)
    assert obs.expert is None and obs.scene.expert is None

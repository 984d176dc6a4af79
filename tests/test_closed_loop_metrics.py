"""Closed-loop bookkeeping without a world: penalties, aggregates, comfort segments, plan shift."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from sng.eval.closed_loop import shift_plan
from sng.eval.closed_loop_metrics import (
    PENALTY,
    RouteResult,
    RouteTally,
    aggregate_closed_loop,
    comfortness,
    route_completion,
    route_families,
)
from sng.eval.config import PdmConfig
from sng.eval.handmade import straight_plan


def result(name: str, completion: float, infractions: dict[str, int], families: list[str],
           eff: float | None = 1.0) -> RouteResult:
    inf = {k: 0 for k in PENALTY} | infractions
    penalty = float(np.prod([PENALTY[k] ** n for k, n in inf.items()]))
    success = completion >= 0.99 and not any(inf.values())
    return RouteResult(name, "p", 100.0, completion, penalty, completion * penalty, success, inf,
                       families, eff, 1.0, 10.0, 1.0, 0.5)


def test_aggregate_driving_score_and_families() -> None:
    rs = [result("a", 1.0, {}, ["merging"]),
          result("b", 1.0, {"collision_vehicle": 1, "red_light": 1}, ["traffic_signs"]),
          result("c", 0.5, {"scenario_timeout": 1}, ["merging"], eff=None)]
    agg = aggregate_closed_loop(rs, num_routes=4)        # one route missing: counts 0
    assert agg["driving_score"] == pytest.approx(100 * (1 + 0.6 * 0.7 + 0.5 * 0.7) / 4)
    assert agg["success_rate"] == pytest.approx(25.0)
    assert agg["efficiency"] == pytest.approx(100.0)
    assert agg["multi_ability"]["merging"] == {"n": 2, "success_rate": 50.0}
    assert agg["multi_ability"]["traffic_signs"] == {"n": 1, "success_rate": 0.0}
    assert agg["multi_ability"]["overtaking"] == {"n": 0, "success_rate": None}
    assert agg["multi_ability_mean"] == pytest.approx(25.0)
    assert agg["infractions"]["collision_vehicle"] == 1
    assert agg["realtime_factor"] == pytest.approx(10.0)
    empty = aggregate_closed_loop([], num_routes=2)
    assert empty["driving_score"] == 0.0 and empty["multi_ability_mean"] is None


def test_route_tally_counts_each_contact_once_and_blames_by_navsim_rules() -> None:
    from sng.eval.handmade import straight_road_scene, vehicle

    scene = straight_road_scene("tally", speed_mps=5.0)
    ahead = vehicle(50.0 + 1.4 + 2.3 + 2.0, 0.0, object_id=1)   # the ego runs into it
    behind = vehicle(50.0 - 0.9 - 2.0, 0.0, vx=8.0, object_id=2)  # runs into the ego's back
    traffic = vehicle(80.0, 3.5, vx=10.0, object_id=3)           # surrounding traffic
    objects = np.stack([ahead, behind, traffic])
    calls = []

    def contact():
        calls.append(1)
        return scene

    tally = RouteTally(PdmConfig())
    for k in range(3):   # the same two contacts on three steps: counted on the first only
        tally.add_step(scene.ego_pose, 5.0, objects, [1, 2], red_light=k == 1, off_road=k == 2,
                       progress_m=0.5, contact_scene=contact)
    tally.add_step(scene.ego_pose, 5.0, np.zeros((0, 10)), [9], False, False, 0.5, contact)
    assert tally.infractions["collision_vehicle"] == 2   # id 1 at fault, id 9 not seen: blamed
    assert tally.collisions_not_at_fault == 1 and len(calls) == 2
    assert tally.infractions["red_light"] == 1 and tally.off_road_progress_m == 0.5
    assert tally.efficiency == pytest.approx([5.0 / 6.0] * 3)  # 5 m/s / mean(0, 8, 10)
    done = route_completion(0.0, 2.0, 2.0, tally.off_road_progress_m)
    assert done == pytest.approx(0.75)
    r = tally.result("r", "p", 100.0, done, ["merging"], 0.4, 1.0, 0.5, plans_scored=3)
    assert r.infractions["scenario_timeout"] == 1          # 0.75 < COMPLETION_DONE
    assert r.penalty == pytest.approx(0.6 ** 2 * 0.7 * 0.7)
    assert not r.success and r.plans_scored == 3 and len(r.trajectory) == 4
    assert r.comfortness is None                            # fewer than 20 frames
    assert route_completion(10.0, 5.0, 20.0, 0.0) == 0.0    # clipped to [0, 1]
    assert route_completion(0.0, 30.0, 20.0, 0.0) == 1.0


def test_comfortness_segments() -> None:
    cfg = PdmConfig()
    t = np.arange(60) * 0.1
    v = np.full(60, 10.0)
    x = 10.0 * t
    zeros = np.zeros(60)
    assert comfortness(x, zeros, zeros, v, 0.1, cfg.comfort, 7) == 1.0
    v2 = v.copy()
    # 6 m/s^2 braking from 2.5 s to 3.5 s, inside the second 20-frame segment only
    v2[25:] = 10.0 - 6.0 * np.minimum(t[25:] - t[25], 1.0)
    assert comfortness(x, zeros, zeros, v2, 0.1, cfg.comfort, 7) == pytest.approx(2 / 3)
    assert comfortness(x[:10], zeros[:10], zeros[:10], v[:10], 0.1, cfg.comfort, 7) is None


def test_shift_plan() -> None:
    plan = straight_plan(10.0)
    same = shift_plan(plan, np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0]), 0.0, 10.0)
    np.testing.assert_allclose(same, plan, atol=1e-9)
    # 0.5 s later the ego is 5 m ahead: the first pose is the old 1.0 s pose, 5 m ahead.
    later = shift_plan(plan, np.zeros(3), np.array([5.0, 0.0, 0.0]), 0.5, 10.0)
    np.testing.assert_allclose(later[:7, 0], plan[1:, 0] - 5.0, atol=1e-9)
    assert later[7, 0] == pytest.approx(plan[7, 0] - 5.0)   # held past the horizon
    # Between knots, constant speed stays constant speed (the spline, not a polyline).
    mid = shift_plan(plan, np.zeros(3), np.array([2.5, 0.0, 0.0]), 0.25, 10.0)
    np.testing.assert_allclose(np.diff(mid[:7, 0]), 5.0, atol=1e-9)


def test_route_families() -> None:
    plan = SimpleNamespace(merges=[120.0], lane_changes=[], stop_lines=[(50.0, "t", 0)],
                           maneuvers=np.array([[80.0, 3, 1, 0]]))
    assert route_families(plan) == ["merging", "traffic_signs", "give_way"]
    plain = SimpleNamespace(merges=[], lane_changes=[], stop_lines=[],
                            maneuvers=np.array([[80.0, 2, 1, 0]]))
    assert route_families(plain) == []


def test_collision_at_fault_in_closed_loop() -> None:
    from sng.eval.closed_loop_metrics import collision_at_fault
    from sng.eval.handmade import straight_road_scene, vehicle

    def obs(ego_speed: float):
        return straight_road_scene("contact", speed_mps=ego_speed)

    cfg = PdmConfig()
    stopped_ahead = vehicle(50.0 + 1.4 + 2.3 + 2.0, 0.0)        # overlapping the ego's nose
    assert collision_at_fault(obs(5.0), stopped_ahead, cfg)
    assert not collision_at_fault(obs(0.0), stopped_ahead, cfg)  # ego stopped
    from_behind = vehicle(50.0 - 0.9 - 2.0, 0.0, vx=8.0)        # runs into the ego's back
    assert not collision_at_fault(obs(5.0), from_behind, cfg)


def test_replan_object_futures_and_scores() -> None:
    """Object futures come from the following replans (NaN once unseen); a plan into a car that
    really stops ahead scores NC 0, and invalid replans are left out."""
    from sng.eval.handmade import straight_road_scene, vehicle
    from sng.eval.replans import score_replans, with_object_futures

    scenes = []
    for k in range(10):  # replans 0.5 s apart; car 7 leaves the scene after replan 3
        cars = [vehicle(70.0, 0.0, object_id=3)]          # stopped 20 m ahead in the ego lane
        if k <= 3:
            cars.append(vehicle(60.0 + 5.0 * k, 3.5, vx=10.0, object_id=7))
        scenes.append(straight_road_scene(f"r{k}", objects=cars))
    full = with_object_futures(scenes)
    fut = full[0].objects_future                          # (2 objects, 8, 3)
    assert fut.shape == (2, 8, 3)
    np.testing.assert_allclose(fut[0, :, 0], 70.0)        # the stopped car, all 8 poses
    np.testing.assert_allclose(fut[1, :3, 0], [65.0, 70.0, 75.0])
    assert np.isnan(fut[1, 3:]).all()                     # unseen after replan 3
    assert np.isnan(full[-1].objects_future).all()        # nothing follows the last replan
    # a queued car that SUMO teleports 18 m ahead is gone from the jump on, as in the datasets
    jump = [straight_road_scene(f"t{k}", objects=[vehicle(70.0 + (18.0 if k >= 3 else 0.0), 0.0,
                                                          object_id=5)]) for k in range(5)]
    fut = with_object_futures(jump)[0].objects_future
    np.testing.assert_allclose(fut[0, :2, 0], 70.0)
    assert np.isnan(fut[0, 2:]).all()
    drive_on, stop = straight_plan(10.0), straight_plan(10.0, accel_mps2=-3.0)
    out = score_replans(scenes, [drive_on] + [stop] * 9, valid=[True] + [False] * 9)
    assert out["plans_scored"] == 1 and out["per_replan"]["nc"] == [0.0]
    assert out["pdm"]["pdms"] == 0.0
    with pytest.raises(ValueError, match="plans"):
        score_replans(scenes[:2], [drive_on])

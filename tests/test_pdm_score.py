"""PDM score sanity: hand-made scenes where each sub-metric flips (issue 5)."""

from __future__ import annotations

import numpy as np
import pytest

from sng.enums import ObjectClass
from sng.eval import metrics
from sng.eval.config import PdmConfig
from sng.eval.handmade import LANE_WIDTH_M, straight_plan, straight_road_scene, vehicle
from sng.eval.pdm import PdmScorer
from sng.eval.reference import ReferencePlanner
from sng.sample import FUTURE_DT_S

T = FUTURE_DT_S * np.arange(1, 9)


def lane_change_plan(speed: float, lateral_m: float, duration_s: float = 4.0) -> np.ndarray:
    """Smooth (quintic) lateral move to lateral_m over duration_s at constant speed."""
    u = np.clip(T / duration_s, 0, 1)
    y = lateral_m * (10 * u**3 - 15 * u**4 + 6 * u**5)
    dy = lateral_m * (30 * u**2 - 60 * u**3 + 30 * u**4) / duration_s
    return np.stack([speed * T, y, np.arctan2(dy, speed)], -1)


@pytest.fixture(scope="module")
def reference() -> ReferencePlanner:
    return ReferencePlanner()


def score(ref: ReferencePlanner, scene, plan: np.ndarray) -> dict:
    return ref.score_with_reference(scene, plan).row(0)


def test_expert_on_free_road_scores_high(reference: ReferencePlanner) -> None:
    scene = straight_road_scene("free")
    scene.speed_limit_mps = 10.0
    r = score(reference, scene, straight_plan(10.0))
    assert r["nc"] == r["dac"] == r["ttc"] == r["c"] == 1.0
    assert r["ep"] > 0.95 and r["pdms"] > 0.98
    assert abs(r["progress_m"] - 40.0) < 0.5


def test_plan_into_stopped_car_gives_nc_0(reference: ReferencePlanner) -> None:
    scene = straight_road_scene("stopped_car", objects=[vehicle(80.0, 0.0)])
    r = score(reference, scene, straight_plan(10.0))
    assert r["nc"] == 0.0 and r["pdms"] == 0.0
    assert r["first_collision_step"] > 0
    # The reference brakes behind it and scores clean.
    ref = reference.plan(scene)
    assert ref.result.nc[ref.best] == 1.0


def test_static_object_collision_gives_nc_half(reference: ReferencePlanner) -> None:
    cone = vehicle(80.0, 0.0, length=0.5, width=0.5, object_class=ObjectClass.STATIC)
    r = score(reference, straight_road_scene("cone", objects=[cone]), straight_plan(10.0))
    assert r["nc"] == 0.5


def test_rear_ended_by_faster_car_is_not_at_fault(reference: ReferencePlanner) -> None:
    chaser = vehicle(40.0, 0.0, vx=20.0)
    r = score(reference, straight_road_scene("rear", objects=[chaser]), straight_plan(10.0))
    assert r["nc"] == 1.0


def test_lateral_collision_at_fault_only_when_leaving_lane(reference: ReferencePlanner) -> None:
    # A car alongside in the left lane, same speed.
    side = vehicle(51.4, LANE_WIDTH_M, vx=10.0)
    scene = straight_road_scene("side", objects=[side])
    assert score(reference, scene, straight_plan(10.0))["nc"] == 1.0
    r = score(reference, scene, lane_change_plan(10.0, LANE_WIDTH_M))
    assert r["nc"] == 0.0
    # The same car drifting into the ego's lane: lateral hit, ego in its lane, not at fault.
    drifter = vehicle(51.4, LANE_WIDTH_M, vx=10.0, vy=-1.2)
    r = score(reference, straight_road_scene("drift", objects=[drifter]), straight_plan(10.0))
    assert r["nc"] == 1.0


def test_tailgating_gives_ttc_0_without_collision(reference: ReferencePlanner) -> None:
    lead = vehicle(50.0 + 1.4 + 2.3 + 2.25 + 5.0, 0.0, vx=10.0)  # 5 m gap at 10 m/s
    r = score(reference, straight_road_scene("tailgate", objects=[lead]), straight_plan(10.0))
    assert r["nc"] == 1.0 and r["ttc"] == 0.0
    far = vehicle(50.0 + 1.4 + 2.3 + 2.25 + 25.0, 0.0, vx=10.0)
    assert score(reference, straight_road_scene("follow", objects=[far]),
                 straight_plan(10.0))["ttc"] == 1.0


def test_one_corner_off_road_gives_dac_0(reference: ReferencePlanner) -> None:
    scene = straight_road_scene("offroad")
    # Left road edge at y = 5.25; ego width 1.85 m: a move to y = 3.5 stays in, 4.6 puts the left
    # corners out.
    assert score(reference, scene, lane_change_plan(10.0, LANE_WIDTH_M))["dac"] == 1.0
    r = score(reference, scene, lane_change_plan(10.0, 4.6))
    assert r["dac"] == 0.0 and r["pdms"] == 0.0


def test_hard_braking_gives_comfort_0() -> None:
    """NAVSIM's C (ego_is_comfortable) on the simulated states: braking at 4 m/s^2 from 15 m/s
    (the lagged, applied deceleration overshoots it) takes the order-2 fit of the longitudinal
    acceleration below -4.05; at 3 m/s^2 it stays above. (The tests of each filter:
    test_pdm_navsim_rules.py.)"""
    scorer = PdmScorer()
    scene = straight_road_scene("brake", speed_mps=15.0)
    res = scorer.score(scene, np.stack([straight_plan(15.0, -4.0), straight_plan(15.0, -3.0)]))
    assert res.c.tolist() == [0.0, 1.0]
    sig = res.extra["comfort_signals"]
    bounds = scorer.config.comfort
    assert sig["lon_accel"][0].min() < bounds.min_lon_accel_mps2 < sig["lon_accel"][1].min()


def test_stopping_short_lowers_ep(reference: ReferencePlanner) -> None:
    scene = straight_road_scene("short")
    scene.speed_limit_mps = 10.0
    full = score(reference, scene, straight_plan(10.0))
    short = score(reference, scene, straight_plan(10.0, -3.0))
    assert short["ep"] < 0.6 * full["ep"]
    assert short["pdms"] < full["pdms"]
    assert short["nc"] == short["dac"] == 1.0


def test_ep_is_one_when_nobody_can_progress() -> None:
    cfg = PdmConfig()
    ep = metrics.ego_progress(np.array([1.0, 0.0, -2.0]), np.ones(3), 3.0, cfg)
    assert ep.tolist() == [1.0, 1.0, 1.0]
    ep = metrics.ego_progress(np.array([10.0, 5.0, -2.0]), np.array([1.0, 1.0, 1.0]), 20.0, cfg)
    np.testing.assert_allclose(ep, [0.5, 0.25, 0.0])


def test_pdms_formula() -> None:
    cfg = PdmConfig()
    one = np.ones(1)
    assert metrics.pdm_score(one, one, one * 0, one, one, cfg)[0] == pytest.approx(7 / 12)
    assert metrics.pdm_score(one * 0.5, one, one, one, one * 0, cfg)[0] == pytest.approx(5 / 12)


@pytest.mark.parametrize("batch", [0, 1, 3])
def test_batch_sizes(batch: int) -> None:
    scorer = PdmScorer()
    scene = straight_road_scene("batch", objects=[vehicle(80.0, 0.0)])
    plans = np.repeat(straight_plan(10.0, -3.0)[None], batch, axis=0)
    res = scorer.score(scene, plans)
    assert res.pdms.shape == (batch,)
    if batch:
        assert np.all(res.pdms == res.pdms[0])   # duplicates score the same


def test_bad_plans_raise() -> None:
    scorer = PdmScorer()
    scene = straight_road_scene("bad")
    with pytest.raises(ValueError, match=r"plans must have shape"):
        scorer.score(scene, np.zeros((7, 3)))
    plan = straight_plan(10.0)
    plan[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"plans\[0, 3, 1\] must be finite, got nan"):
        scorer.score(scene, plan)
    with pytest.raises(ValueError, match=r"Scene.ego_pose: contains NaN"):
        straight_road_scene("nan").__class__(scene_id="x", ego_pose=[np.nan, 0, 0],
                                             ego_state=[0, 0, 0, 0], route_xy=[[0, 0], [1, 0]],
                                             drivable_area=[])


def test_reference_stops_at_red_light_not_at_green() -> None:
    ref = ReferencePlanner()
    red = straight_road_scene("red_light")
    red.traffic_lights = np.array([[80.0, 0.0, 0.0], [80.0, LANE_WIDTH_M, 0.0]])
    green = straight_road_scene("green_light")
    green.traffic_lights = np.array([[80.0, 0.0, 2.0]])
    stop = ref.plan(red)
    go = ref.plan(green)
    nose = 50.0 + 1.4 + 2.3
    assert stop.plan[-1, 0] + 50.0 + 1.4 + 2.3 < 80.0       # the nose stays before the line
    assert stop.weighted_progress_m < 80.0 - nose
    assert go.weighted_progress_m > 35.0
    # An expert that waits at the red light then keeps EP; without the light it would not.
    waiting = straight_plan(10.0, -10.0 ** 2 / (2 * (80.0 - 1.0 - nose)))
    assert ref.score_with_reference(red, waiting).row(0)["ep"] > 0.9


def test_contact_before_the_plan_is_not_counted() -> None:
    # A stopped car already overlapping the ego's nose at t = 0: NC ignores it, TTC too.
    scene = straight_road_scene("overlap", objects=[vehicle(50.0 + 1.4 + 2.3 + 1.0, 0.0)])
    res = PdmScorer().score(scene, straight_plan(0.0))
    assert res.nc[0] == 1.0 and res.ttc[0] == 1.0


def test_reference_gives_no_credit_to_proposals_that_hit_a_crossing_vehicle() -> None:
    """A vehicle crossing the road 25 m ahead (northbound at 3 m/s, on the ego's path from about
    1.5 s): the IDM sees it only while it is on the path (time-indexed forecast, as PDM-Closed's
    occupancy per step), so the fast proposals brake too late and hit it; they get no progress
    credit, and the reference keeps a collision-free proposal whose progress is EP's reference."""
    free = straight_road_scene("free", speed_mps=10.0)
    cross = straight_road_scene("cross", speed_mps=10.0, objects=[
        vehicle(75.0, -8.0, yaw=np.pi / 2, vy=3.0, object_id=1)])
    ref_free, ref_cross = ReferencePlanner().plan(free), ReferencePlanner().plan(cross)
    r = ref_cross.result
    assert r.nc[ref_cross.best] == 1.0
    assert (r.nc == 0).any() and (r.nc == 1).any()
    hit = r.nc == 0
    assert ref_cross.weighted_progress_m == pytest.approx(r.progress_m[ref_cross.best])
    assert ref_cross.weighted_progress_m < ref_free.weighted_progress_m
    # Proposals that hit the crossing vehicle do not set EP's reference.
    assert not np.any(r.pdms[hit] > 0)


def test_reference_keeps_the_centerline_when_proposals_tie() -> None:
    """Standing 2.5 m before a red line every proposal waits (< 5 m: EP 1) and scores the same;
    the offset ones end a few cm further along the route (their box centre moves aside and
    forward): the reference keeps a centerline proposal (PDM-Closed's argmax meets its
    centerline proposals first) rather than step 1 m aside for 2 cm. Among the centerline's,
    the one that makes most progress."""
    scene = straight_road_scene("red_close", speed_mps=0.0)
    line_x = 50.0 + 1.4 + 2.3 + 2.5
    scene.traffic_lights = np.array([[line_x, 0.0, 0.0], [line_x, LANE_WIDTH_M, 0.0]])
    ref = ReferencePlanner()
    plan = ref.plan(scene)
    assert np.ptp(plan.result.pdms) == 0.0
    assert plan.result.progress_m.max() > plan.result.progress_m[plan.best]
    per_offset = len(ref.config.speed_fractions)
    assert ref.config.lateral_offsets_m[plan.best // per_offset] == 0.0
    centre = slice(per_offset, 2 * per_offset)
    assert plan.result.progress_m[plan.best] == plan.result.progress_m[centre].max()

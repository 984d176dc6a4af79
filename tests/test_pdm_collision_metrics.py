"""The C++ NC / TTC / DAC scoring (sng._pdm.CollisionScorer, behind sng.eval.pdm) against the
former Python implementation, kept here only as the reference (and as the baseline of
python/benchmarks/pdm_score.py): random scenes and plans must give identical scores."""

from __future__ import annotations

import numpy as np
import pytest
from sng import _pdm, collision
from sng.eval import geometry, metrics
from sng.eval.config import PdmConfig
from sng.eval.geometry import ego_to_world, wrap_angle
from sng.eval.handmade import (
    LANE_WIDTH_M,
    handmade_suite,
    straight_plan,
    straight_road_scene,
    vehicle,
)
from sng.eval.pdm import PdmScorer, SceneContext, collision_params
from sng.eval.scene import CLASS_STATIC
from sng.eval.simulation import center_boxes, simulate_plans

_BUMPER_STRIP_M = 0.02


# ---- the former Python implementation (sng.eval.metrics / SceneContext.areas) ----------------

def polyline_distance(points: np.ndarray, polylines: list[np.ndarray]) -> np.ndarray:
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.full((len(points), len(polylines)), np.inf)
    for j, line in enumerate(polylines):
        line = np.asarray(line, dtype=float)
        if len(line) == 1:
            out[:, j] = np.linalg.norm(points - line[0], axis=1)
        elif len(line) >= 2:
            out[:, j] = np.abs(geometry.project_points(points, line)[1])
    return out


def drivable_area(ctx: SceneContext) -> collision.DrivableArea:
    """The scene's sng._collision.DrivableArea, built once per context (as the former code)."""
    if not hasattr(ctx, "_python_area"):
        ctx._python_area = collision.DrivableArea(ctx.scene.drivable_area)
    return ctx._python_area


def python_areas(ctx: SceneContext, boxes: np.ndarray) -> metrics.EgoAreas:
    boxes = np.asarray(boxes, float).reshape(-1, 5)
    n = len(boxes)
    area = drivable_area(ctx)
    off_road = ~area.CornersInside(boxes).all(axis=1)
    multiple = np.zeros(n, dtype=bool)
    junction = np.zeros(n, dtype=bool)
    if ctx.lanes:
        dist = polyline_distance(boxes[:, :2], ctx.lanes)
        own = np.argmin(dist, axis=1)
        junction = ctx.lane_internal[own]
        corners = collision.BoxCorners(boxes)
        for lane_index in np.unique(own):
            rows = np.flatnonzero(own == lane_index)
            lane = ctx.lanes[lane_index]
            pts = corners[rows].reshape(-1, 2)
            if len(lane) >= 2:
                lat = np.abs(geometry.project_points(pts, lane)[1])
            else:
                lat = np.linalg.norm(pts - lane[0], axis=1)
            multiple[rows] = lat.reshape(-1, 4).max(axis=1) > ctx.config.lane_half_width_m
    return metrics.EgoAreas(multiple, off_road, junction)


def bearing(from_boxes: np.ndarray, to_xy: np.ndarray) -> np.ndarray:
    d = to_xy[..., :2] - from_boxes[..., :2]
    return np.abs(wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - from_boxes[..., 2]))


def python_collision_type(ego_box, ego_speed, obj_box, obj_speed, config: PdmConfig) -> int:
    if ego_speed <= config.stopped_speed_mps:
        return metrics.STOPPED_EGO
    if obj_speed <= config.stopped_speed_mps:
        return metrics.STOPPED_TRACK
    if bearing(ego_box[None], obj_box[None])[0] > config.behind_angle_rad:
        return metrics.ACTIVE_REAR
    bumper = ego_box.copy()
    shift = 0.5 * (ego_box[3] - _BUMPER_STRIP_M)
    bumper[0] += shift * np.cos(ego_box[2])
    bumper[1] += shift * np.sin(ego_box[2])
    bumper[3] = _BUMPER_STRIP_M
    if collision.BoxesOverlap(collision.Box2(*bumper), collision.Box2(*obj_box)):
        return metrics.ACTIVE_FRONT
    return metrics.ACTIVE_LATERAL


def python_at_fault(kind: int, areas_any: bool) -> bool:
    return kind in (metrics.STOPPED_TRACK, metrics.ACTIVE_FRONT) or (
        kind == metrics.ACTIVE_LATERAL and areas_any)


def no_at_fault_collision(hits, ego_boxes, ego_speed, ctx: SceneContext, config: PdmConfig):
    score, first = 1.0, -1
    if not hits.any():
        return score, first
    seen = {int(o) for o in np.flatnonzero(hits[0])}
    for t, o in np.argwhere(hits):
        if o in seen:
            continue
        seen.add(int(o))
        kind = python_collision_type(ego_boxes[t], float(ego_speed[t]), ctx.obj_boxes[o, t],
                                     float(ctx.obj_speed[o, t]), config)
        areas = (bool(python_areas(ctx, ego_boxes[t][None]).any()[0])
                 if kind == metrics.ACTIVE_LATERAL else False)
        if not python_at_fault(kind, areas):
            continue
        value = config.static_collision_score if ctx.obj_class[o] == CLASS_STATIC else 0.0
        score = min(score, value)
        if first < 0 or t < first:
            first = int(t)
    return score, first


def ttc_projection_boxes(ego_boxes, ego_speed, horizons_s) -> np.ndarray:
    h = np.asarray(horizons_s)
    d = ego_speed[..., None] * h
    out = np.repeat(ego_boxes[..., None, :], len(h), axis=-2)
    out[..., 0] += d * np.cos(ego_boxes[..., None, 2])
    out[..., 1] += d * np.sin(ego_boxes[..., None, 2])
    return out


def time_to_collision(hits, projected, obj_xy, collided_before, ctx, config) -> float:
    idx = np.argwhere(hits)
    if len(idx):
        idx = idx[~collided_before[idx[:, 0], idx[:, 2]]]
    if not len(idx):
        return 1.0
    boxes = projected[idx[:, 0], idx[:, 1]]
    ang = bearing(boxes, obj_xy[idx[:, 0], idx[:, 1], idx[:, 2]])
    if (ang < config.ahead_angle_rad).any():
        return 0.0
    lateral = ang <= config.behind_angle_rad
    if lateral.any() and python_areas(ctx, np.unique(boxes[lateral], axis=0)).any().any():
        return 0.0
    return 1.0


def python_collision_scores(ctx: SceneContext, boxes: np.ndarray,
                            speed: np.ndarray) -> dict[str, np.ndarray]:
    """Drop-in for sng.eval.pdm.collision_scores: the former per-plan Python loops."""
    cfg = ctx.config
    b, n = speed.shape
    flat = boxes.reshape(-1, 5)
    num_obj = len(ctx.obj_boxes)
    dac = drivable_area(ctx).CornersInside(flat).reshape(b, n, 4).all(axis=(1, 2)).astype(float)
    nc, first, ttc = np.ones(b), np.full(b, -1), np.ones(b)
    if num_obj:
        steps_ahead = np.round(np.asarray(cfg.ttc_horizons_s) / cfg.tracker.dt_s).astype(int)
        time_index = np.minimum(np.arange(n)[:, None] + steps_ahead[None], n - 1)
        steps = np.tile(np.arange(n), b)
        hits = collision.CollisionMatrixAt(flat, ctx.obj_boxes, steps).reshape(b, n, num_obj)
        for i in np.flatnonzero(hits.any(axis=(1, 2))):
            nc[i], first[i] = no_at_fault_collision(hits[i], boxes[i], speed[i], ctx, cfg)
        k = len(cfg.ttc_horizons_s)
        proj = ttc_projection_boxes(boxes, speed, cfg.ttc_horizons_s)
        obj_t = ctx.obj_boxes[:, time_index]
        ttc_steps = np.tile(time_index.reshape(-1), b)
        ttc_hits = collision.CollisionMatrixAt(proj.reshape(-1, 5), ctx.obj_boxes, ttc_steps)
        ttc_hits = ttc_hits.reshape(b, n, k, num_obj)
        ttc_hits &= (speed > cfg.ttc_min_speed_mps)[..., None, None]
        collided_before = np.logical_or.accumulate(hits, axis=1)
        obj_xy = np.moveaxis(obj_t[..., :2], 0, 2)
        for i in np.flatnonzero(ttc_hits.any(axis=(1, 2, 3))):
            ttc[i] = time_to_collision(ttc_hits[i], proj[i], obj_xy, collided_before[i], ctx,
                                       cfg)
    return {"nc": nc, "first_collision_step": first, "ttc": ttc, "dac": dac}


# ---- tests -------------------------------------------------------------------------------------

def busy_scenes(n: int, seed: int) -> list:
    """Straight two-lane roads with 12 vehicles (some static) and random plans' worth of
    trouble: standing, slower, crossing into the ego lane."""
    rng = np.random.default_rng(seed)
    scenes = []
    for i in range(n):
        objs = []
        for k in range(12):
            lane = int(rng.integers(0, 2))
            cls = CLASS_STATIC if rng.random() < 0.2 else 1
            y = lane * LANE_WIDTH_M + rng.normal(0, 0.5)
            objs.append(vehicle(50.0 + rng.uniform(-20, 70), y,
                                yaw=rng.normal(0, 0.3), vx=rng.uniform(0, 14), object_id=k,
                                object_class=cls))
        scenes.append(straight_road_scene(f"busy{seed}_{i}", speed_mps=float(rng.uniform(0, 14)),
                                          objects=objs))
    return scenes


def random_plans(scene, rng, b: int) -> np.ndarray:
    v = float(scene.ego_state[0])
    plans = [straight_plan(v * rng.uniform(0.0, 1.6), accel_mps2=rng.uniform(-3, 2),
                           lateral_m=rng.uniform(-4, 5)) for _ in range(b)]
    return np.stack(plans) if plans else np.zeros((0, 8, 3))


def boxes_and_speed(scene, plans, cfg: PdmConfig):
    states = simulate_plans(plans, float(scene.ego_state[0]), cfg.tracker, cfg.ego, cfg.num_steps)
    world = ego_to_world(states.poses(), scene.ego_pose)
    return center_boxes(world, cfg.ego), states.speed


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cpp_scores_equal_the_python_reference(seed: int) -> None:
    cfg = PdmConfig()
    rng = np.random.default_rng(100 + seed)
    scenes = busy_scenes(12, seed) + handmade_suite()
    flips = {"nc": 0, "ttc": 0, "dac": 0}
    for scene in scenes:
        ctx = SceneContext(scene, cfg)
        for b in (0, 1, 2, 3, 17):
            boxes, speed = boxes_and_speed(scene, random_plans(scene, rng, b), cfg)
            got = ctx.collisions.Score(boxes, speed)
            want = python_collision_scores(ctx, boxes, speed)
            for key in ("nc", "first_collision_step", "ttc", "dac"):
                np.testing.assert_array_equal(got[key], want[key],
                                              err_msg=f"{scene.scene_id} {key}")
            for key in flips:
                flips[key] += int((want[key] < 1).sum())
    # The random scenes exercise every branch (not only clear roads).
    assert all(v > 0 for v in flips.values()), flips


def test_areas_and_collision_type_equal_the_python_reference() -> None:
    cfg = PdmConfig()
    rng = np.random.default_rng(7)
    for scene in handmade_suite() + busy_scenes(2, 9):
        ctx = SceneContext(scene, cfg)
        centre = np.asarray(scene.ego_pose[:2])
        boxes = np.column_stack([centre + rng.uniform(-30, 30, (200, 2)),
                                 rng.uniform(-np.pi, np.pi, 200), np.full(200, 4.8),
                                 np.full(200, 2.0)])
        got, want = ctx.areas(boxes), python_areas(ctx, boxes)
        for key in ("multiple_lanes", "off_road", "in_intersection"):
            np.testing.assert_array_equal(getattr(got, key), getattr(want, key), err_msg=key)
        for i in range(0, 200, 2):
            for v_ego, v_obj in ((0.0, 3.0), (5.0, 0.0), (5.0, 3.0)):
                a, o = boxes[i], boxes[i + 1]
                assert metrics.collision_type(a, v_ego, o, v_obj, cfg) == \
                    python_collision_type(a, v_ego, o, v_obj, cfg)
    for kind in range(5):
        for areas in (False, True):
            assert metrics.is_at_fault(kind, areas) == python_at_fault(kind, areas)


def test_empty_one_duplicates_nan() -> None:
    cfg = PdmConfig()
    plans = straight_plan(10.0)[None]
    table = [
        ("empty", []),
        ("one ahead standing", [vehicle(80.0, 0.0, object_id=1)]),
        ("duplicates", [vehicle(80.0, 0.0, object_id=1), vehicle(80.0, 0.0, object_id=2)]),
    ]
    for name, objs in table:
        scene = straight_road_scene(name, speed_mps=10.0, objects=objs)
        ctx = SceneContext(scene, cfg)
        boxes, speed = boxes_and_speed(scene, plans, cfg)
        got = ctx.collisions.Score(boxes, speed)
        want = python_collision_scores(ctx, boxes, speed)
        for key in got:
            np.testing.assert_array_equal(got[key], want[key], err_msg=f"{name} {key}")
        assert (got["nc"][0] == 1.0) == (not objs), name
    # NaN: a vanished object is absent; a NaN ego box is refused, naming the field.
    scene = straight_road_scene("nan", speed_mps=10.0, objects=[vehicle(80.0, 0.0)])
    scene.objects_future[0, 2:] = np.nan
    ctx = SceneContext(scene, cfg)
    boxes, speed = boxes_and_speed(scene, plans, cfg)
    assert ctx.collisions.Score(boxes, speed)["nc"][0] == 1.0
    boxes[0, 5, 1] = np.nan
    with pytest.raises(ValueError, match=r"ego\[0\]\[5\]\.y must be finite, got nan"):
        ctx.collisions.Score(boxes, speed)
    with pytest.raises(ValueError, match="ego_speed must have shape"):
        ctx.collisions.Score(boxes[:, :3], speed)
    with pytest.raises(ValueError, match="ego_boxes must have shape"):
        ctx.collisions.Score(boxes[..., :4], speed)


def test_bad_params_name_the_field() -> None:
    cfg = PdmConfig()
    good = collision_params(cfg)
    assert good.ttc_horizon_steps == [0, 3, 6, 9]
    with pytest.raises(ValueError, match="lane_half_width_m must be finite and > 0, got 0"):
        _pdm.CollisionMetricParams(
            stopped_speed_mps=0.05, ttc_min_speed_mps=0.005, ahead_angle_rad=0.5,
            behind_angle_rad=2.6, static_collision_score=0.5, lane_half_width_m=0.0,
            ttc_horizons_s=[0.0], ttc_horizon_steps=[0])
    with pytest.raises(ValueError, match=r"ttc_horizons_s\[0\] must be finite and >= 0"):
        _pdm.CollisionMetricParams(
            stopped_speed_mps=0.05, ttc_min_speed_mps=0.005, ahead_angle_rad=0.5,
            behind_angle_rad=2.6, static_collision_score=0.5, lane_half_width_m=1.75,
            ttc_horizons_s=[float("nan")], ttc_horizon_steps=[0])


def test_context_cache_keeps_the_scenes_of_a_large_call() -> None:
    """Above 256 scenes the former cache was cleared mid-call (every context built twice)."""
    scorer = PdmScorer()
    scenes = [straight_road_scene(f"many{i}", speed_mps=5.0) for i in range(300)]
    first = scorer.contexts(scenes)
    again = scorer.contexts(scenes)
    assert all(a is b for a, b in zip(first, again))

"""The C++ NC / TTC / DAC scoring (sng._pdm.CollisionScorer, behind sng.eval.pdm) against a
Python implementation written after NAVSIM's PDMScorer loops (pdm_scorer.py:
_calculate_no_at_fault_collision, _calculate_ttc; get_collision_type; nuPlan's is_agent_ahead /
is_agent_behind) with shapely polygons as NAVSIM uses them, kept here as the reference: random
scenes and plans must give identical scores.
The lane / off-road / junction areas are the project's (centerline corridors, see the README)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sng import _pdm, collision
from sng.enums import ObjectClass
from sng.eval import metrics
from sng.eval.config import PdmConfig
from sng.eval.handmade import (
    LANE_WIDTH_M,
    handmade_suite,
    straight_plan,
    straight_road_scene,
    vehicle,
)
from sng.eval.metrics import collision_params
from sng.eval.pdm import PdmScorer, SceneContext
from sng.eval.simulation import center_boxes, simulate_plans
from sng.geometry import ego_to_world

# ---- the former Python implementation (sng.eval.metrics / SceneContext.areas) ----------------

def polyline_distance(points: np.ndarray, polylines: list[np.ndarray]) -> np.ndarray:
    """(N, L) distance of each point to the nearest point of each polyline (n >= 1 points)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.full((len(points), len(polylines)), np.inf)
    for j, line in enumerate(polylines):
        line = np.asarray(line, dtype=float)
        a, d = line[:-1], np.diff(line, axis=0)                              # (S, 2)
        best = np.linalg.norm(points - line[0], axis=1)
        if len(d):
            rel = points[:, None] - a[None]                                  # (N, S, 2)
            len2 = (d**2).sum(-1)
            u = np.clip((rel * d).sum(-1) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
            best = np.minimum(best, np.linalg.norm(rel - u[..., None] * d, axis=-1).min(1))
        out[:, j] = best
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
            dist = polyline_distance(corners[rows].reshape(-1, 2), [ctx.lanes[lane_index]])
            multiple[rows] = dist.reshape(-1, 4).max(axis=1) > ctx.config.lane_half_width_m
    return metrics.EgoAreas(multiple, off_road, junction)


def polygon(box: np.ndarray) -> shapely.Polygon:
    return shapely.Polygon(collision.BoxCorners(np.asarray(box, float)[None])[0])


def rear_axle(box: np.ndarray, config: PdmConfig) -> np.ndarray:
    d = config.ego.rear_axle_to_center_m
    return np.array([box[0] - d * np.cos(box[2]), box[1] - d * np.sin(box[2]), box[2]])


def relative_angle(pose: np.ndarray, xy: np.ndarray) -> float:
    """nuPlan's get_agent_relative_angle: arccos of the unit heading . unit direction."""
    v = np.asarray(xy[:2], float) - pose[:2]
    with np.errstate(invalid="ignore", divide="ignore"):
        dot = np.dot([np.cos(pose[2]), np.sin(pose[2])], v / np.linalg.norm(v))
    return float(np.arccos(np.clip(dot, -1.0, 1.0)))


def python_collision_type(ego_box, ego_speed, obj_box, obj_speed, config: PdmConfig) -> int:
    """NAVSIM's get_collision_type: the ego's rear axle, its polygon's front edge."""
    if ego_speed <= config.stopped_speed_mps:
        return metrics.STOPPED_EGO
    if obj_speed <= config.stopped_speed_mps:
        return metrics.STOPPED_TRACK
    if relative_angle(rear_axle(ego_box, config), obj_box) > config.behind_angle_rad:
        return metrics.ACTIVE_REAR
    corners = collision.BoxCorners(np.asarray(ego_box, float)[None])[0]   # FL, RL, RR, FR
    if shapely.LineString([corners[0], corners[3]]).intersects(polygon(obj_box)):
        return metrics.ACTIVE_FRONT
    return metrics.ACTIVE_LATERAL


def python_at_fault(kind: int, lanes_or_off_road: bool) -> bool:
    return kind in (metrics.STOPPED_TRACK, metrics.ACTIVE_FRONT) or (
        kind == metrics.ACTIVE_LATERAL and lanes_or_off_road)


def python_in_intersection(ctx: SceneContext, xy: np.ndarray) -> bool:
    if not ctx.lanes:
        return False
    return bool(ctx.lane_internal[int(np.argmin(polyline_distance(xy[:2], ctx.lanes)[0]))])


def first_speed(ctx: SceneContext, o: int) -> float:
    """is_track_stopped's speed: the object as first seen (0 for static objects)."""
    if ctx.obj_class[o] == ObjectClass.STATIC:
        return 0.0
    seen = np.flatnonzero(np.isfinite(ctx.obj_boxes[o, :, 0]))
    return float(ctx.obj_speed[o, seen[0]]) if len(seen) else 0.0


def python_collision_scores(ctx: SceneContext, boxes: np.ndarray,
                            speed: np.ndarray) -> dict[str, np.ndarray]:
    """Drop-in for sng.eval.pdm.collision_scores, NAVSIM's loops: time first, then proposals."""
    cfg = ctx.config
    b, n = speed.shape
    num_obj = len(ctx.obj_boxes)
    dac = drivable_area(ctx).CornersInside(boxes.reshape(-1, 5)).reshape(b, n, 4).all(
        axis=(1, 2)).astype(float)
    nc, first, ttc = np.ones(b), np.full(b, -1), np.ones(b)
    if not num_obj or not b:
        return {"nc": nc, "first_collision_step": first, "ttc": ttc, "dac": dac}
    present = np.isfinite(ctx.obj_boxes[..., 0])                       # (O, n)
    # Object polygons per step (None where absent) and shapely's vectorised intersects, as
    # NAVSIM's occupancy maps query them (STRtree "intersects").
    obj_poly = np.empty((n, num_obj), dtype=object)
    for o in range(num_obj):
        for t in range(n):
            obj_poly[t, o] = polygon(ctx.obj_boxes[o, t]) if present[o, t] else None

    def hits(box: np.ndarray, t: int) -> np.ndarray:
        return np.flatnonzero(present[:, t] & shapely.intersects(obj_poly[t], polygon(box)))

    areas = python_areas(ctx, boxes.reshape(-1, 5))
    lanes_or_off = (areas.multiple_lanes | areas.off_road).reshape(b, n)
    initial = [set(hits(boxes[i, 0], 0).tolist()) if cfg.ignore_initial_overlaps else set()
               for i in range(b)]
    # NC
    collided = [set(x) for x in initial]
    for t in range(n):
        for i in range(b):
            for o in hits(boxes[i, t], t):
                if o in collided[i]:
                    continue
                kind = python_collision_type(boxes[i, t], float(speed[i, t]),
                                             ctx.obj_boxes[o, t], first_speed(ctx, o), cfg)
                if python_at_fault(kind, bool(lanes_or_off[i, t])):
                    value = (cfg.static_collision_score if ctx.obj_class[o] == ObjectClass.STATIC
                             else 0.0)
                    nc[i] = min(nc[i], value)
                    first[i] = t if first[i] < 0 else min(first[i], t)
                else:
                    collided[i].add(int(o))
    # TTC
    ignored = [set(x) for x in initial]
    steps = np.round(np.asarray(cfg.ttc_horizons_s) / cfg.tracker.dt_s).astype(int)
    for t in range(n):
        for h, k in zip(cfg.ttc_horizons_s, steps):
            at = min(t + int(k), n - 1)
            for i in range(b):
                if speed[i, t] < cfg.ttc_min_speed_mps:
                    continue
                proj = boxes[i, t].copy()
                proj[0] += speed[i, t] * h * np.cos(proj[2])
                proj[1] += speed[i, t] * h * np.sin(proj[2])
                rear = rear_axle(boxes[i, t], cfg)
                for o in hits(proj, at):
                    if o in ignored[i]:
                        continue
                    ang = relative_angle(rear, ctx.obj_boxes[o, at])
                    flags = bool(lanes_or_off[i, t]) or python_in_intersection(ctx, rear)
                    if ang < cfg.ahead_angle_rad or (flags and not ang > cfg.behind_angle_rad):
                        ttc[i] = 0.0
                    else:
                        ignored[i].add(int(o))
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
            cls = ObjectClass.STATIC if rng.random() < 0.2 else 1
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


@pytest.mark.parametrize(("seed", "ignore_initial"), [(0, True), (1, True), (2, False)])
def test_cpp_scores_equal_the_python_reference(seed: int, ignore_initial: bool) -> None:
    cfg = PdmConfig(ignore_initial_overlaps=ignore_initial)
    rng = np.random.default_rng(100 + seed)
    scenes = busy_scenes(8, seed) + handmade_suite()
    flips = {"nc": 0, "ttc": 0, "dac": 0}
    for scene in scenes:
        ctx = SceneContext(scene, cfg)
        for b in (0, 1, 3, 11):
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
        got = ctx.geometry.InIntersection(boxes[:, :2])
        want = [python_in_intersection(ctx, p) for p in boxes[:, :2]]
        np.testing.assert_array_equal(got, want)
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
    assert good.rear_axle_to_center_m == cfg.ego.rear_axle_to_center_m
    assert good.ignore_initial_overlaps is True
    base = {"stopped_speed_mps": 0.05, "ttc_min_speed_mps": 0.005, "ahead_angle_rad": 0.5,
            "behind_angle_rad": 2.6, "static_collision_score": 0.5, "lane_half_width_m": 1.75,
            "ttc_horizons_s": [0.0], "ttc_horizon_steps": [0], "rear_axle_to_center_m": 1.4,
            "ignore_initial_overlaps": True}
    with pytest.raises(ValueError, match="lane_half_width_m must be finite and > 0, got 0"):
        _pdm.CollisionMetricParams(**{**base, "lane_half_width_m": 0.0})
    with pytest.raises(ValueError, match=r"ttc_horizons_s\[0\] must be finite and >= 0"):
        _pdm.CollisionMetricParams(**{**base, "ttc_horizons_s": [float("nan")]})
    with pytest.raises(ValueError, match="rear_axle_to_center_m must be finite, got inf"):
        _pdm.CollisionMetricParams(**{**base, "rear_axle_to_center_m": float("inf")})


def test_context_cache_keeps_the_scenes_of_a_large_call() -> None:
    """Above 256 scenes the former cache was cleared mid-call (every context built twice)."""
    scorer = PdmScorer()
    scenes = [straight_road_scene(f"many{i}", speed_mps=5.0) for i in range(300)]
    first = scorer.contexts(scenes)
    again = scorer.contexts(scenes)
    assert all(a is b for a, b in zip(first, again))

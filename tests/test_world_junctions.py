"""The junction recipe: maneuver tags, balanced steps, recovery samples, its maps and seeds."""

from __future__ import annotations

import math
import pickle
import struct

import numpy as np
import pytest

from sng.enums import Action, Hint
from sng.sample import MANEUVER_TAGS, TAGS, Sample
from sng.world import maps
from sng.world import sampling as smp
from sng.world.camera import FRONT_NARROW_CAMERA
from sng.world.dataset import decode_image
from sng.world.expert import ExpertDriver, Recovery
from sng.world.generate import (
    BENCHMARK_OSM_AREAS,
    JUNCTION_MAPS,
    SEED_RANGE,
    GenerateConfig,
    plan_tasks,
)
from sng.world.scene import SceneSpec, WorldCache, run_scene
from sng.world.shards import END, MAGIC, ShardReader


@pytest.mark.parametrize("action,hint,tag", [
    (Action.TURN_LEFT, Hint.NONE, "turn_left"),
    (Action.TURN_LEFT, Hint.ENTER_LEFT_TURN_LANE, "turn_left"),
    (Action.TURN_RIGHT, Hint.NONE, "turn_right"),
    (Action.ENTER_ROUNDABOUT, Hint.TAKE_ROUNDABOUT_EXIT, "roundabout"),
    (Action.STRAIGHT, Hint.NONE, "straight_junction"),
    (Action.KEEP_LEFT, Hint.NONE, "keep_lane"),
    (Action.KEEP_RIGHT, Hint.EXIT_HIGHWAY, "highway"),
    (Action.NONE, Hint.MERGE, "highway"),
    (Action.NONE, Hint.ENTER_HIGHWAY, "highway"),
    (Action.NONE, Hint.ENTER_TUNNEL, "lane_follow"),
])
def test_maneuver_tags(action, hint, tag):
    assert smp.maneuver_tag(action, hint) == tag
    assert tag in MANEUVER_TAGS


def test_recovery_offset_meets_the_centerline_smoothly():
    rec = Recovery(s0=10.0, length=20.0, d0=1.0, psi0=0.1)
    assert rec.offset(10.0) == pytest.approx((1.0, math.tan(0.1)))
    assert rec.offset(5.0) == pytest.approx((1.0, math.tan(0.1)))  # before: held
    assert rec.offset(30.0) == (0.0, 0.0) and rec.offset(100.0) == (0.0, 0.0)
    s = np.linspace(10.0, 30.0, 401)
    off, slope = rec.offsets(s)
    assert np.allclose(np.gradient(off, s)[1:-1], slope[1:-1], atol=2e-3)
    curv = np.gradient(slope, s)
    assert abs(curv[0]) < 2e-3 and abs(curv[-1]) < 2e-3  # zero lateral curvature at both ends
    # the heading error first carries the ego further out, then it comes back without overshoot
    assert off.max() > 1.0 and np.all(off[s > 20.0] >= -1e-9)
    one = [rec.offset(float(v)) for v in s[::50]]
    assert np.allclose(one, np.stack([off[::50], slope[::50]], 1))


def test_drift_history_ends_at_the_displacement():
    off, slope = smp.history_shift(0.0, 20.0, -0.8, 0.05).offsets(np.array([0.0, 20.0]))
    assert off == pytest.approx([0.0, -0.8]) and slope == pytest.approx([0.0, math.tan(0.05)])
    off, slope = smp.history_shift(0.0, 1.0, 0.5, 0.1).offsets(np.array([0.5]))  # parallel
    assert off == pytest.approx([0.5]) and slope == pytest.approx([math.tan(0.1)])


@pytest.mark.parametrize("kwargs,field", [
    ({"turn_period_s": 0.25}, "turn_period_s"), ({"follow_period_s": 0.0}, "follow_period_s"),
    ({"standing_period_s": math.nan}, "standing_period_s"),
    ({"recovery_fraction": 1.5}, "recovery_fraction"),
    ({"recovery_lateral_m": (1.0, 0.5)}, "recovery_lateral_m"),
    ({"recovery_heading_rad": -0.1}, "recovery_heading_rad"),
    ({"route_candidates": 0}, "route_candidates"), ({"tail_m": math.inf}, "tail_m")])
def test_bad_sampling_config_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        smp.Sampling(**kwargs)


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """One roundabout scene sampled by the junction recipe (every frame a recovery try) and
    the same scene as 2 Hz frames."""
    path = str(maps.build_map("roundabout", 7, tmp_path_factory.mktemp("maps")))
    cache = WorldCache()
    spec = {"map_path": path, "seed": 1, "max_duration_s": 45.0, "vehicles": 40}
    junction = run_scene(SceneSpec(**spec, sampling=smp.Sampling(recovery_fraction=1.0),
                                   narrow_camera=FRONT_NARROW_CAMERA), cache)
    plain = run_scene(SceneSpec(**spec), cache)
    return cache.net(path), junction, plain


def test_junction_samples_carry_tags_and_the_narrow_camera(scenes):
    _, junction, _ = scenes
    assert len(junction) > 50
    for s in junction:
        assert s.maneuver_tag in MANEUVER_TAGS and set(s.tags) <= set(TAGS)
        assert round(s.t * 10) == pytest.approx(s.t * 10, abs=1e-6)  # any 10 Hz step
        if s.next_maneuver is not None:
            assert s.next_maneuver_distance_m == pytest.approx(s.next_maneuver[0] - s.route_s)
    s = junction[len(junction) // 2]
    assert decode_image(s.image_front_narrow).shape == (128, 256, 3)
    assert np.allclose(s.camera_front_narrow, FRONT_NARROW_CAMERA.K)
    tags = {s.maneuver_tag for s in junction}
    assert "roundabout" in tags
    # inside the roundabout (its ring) the maneuver stays the current one, distance < 0
    assert any(s.maneuver_tag == "roundabout" and s.next_maneuver_distance_m < -5.0
               for s in junction)


def test_junction_recipe_samples_maneuvers_more_than_2_hz_frames(scenes):
    _, junction, plain = scenes
    def share(samples, pred):
        own = [s for s in samples if s.recovery_offset is None]
        return sum(pred(s) for s in own) / len(own)
    def turning(s):
        return abs(s.future[-1, 1]) > 2.0
    assert share(junction, turning) > share(plain, turning)
    def lane_follow(s):
        return s.maneuver_tag == "lane_follow"
    assert share(junction, lane_follow) < share(plain, lane_follow)


def test_recovery_samples_return_to_the_expert_path(scenes):
    from sng import collision
    from sng.world import checks

    rn, junction, _ = scenes
    nominal = {round(s.t, 1): s for s in junction if s.recovery_offset is None}
    rec = [s for s in junction if s.recovery_offset is not None]
    assert len(rec) > 10
    lo, hi = smp.Sampling().recovery_lateral_m
    for s in rec:
        n = nominal[round(s.t, 1)]
        d0, psi0 = s.recovery_offset
        assert "recovery" in s.tags and "recovery" not in n.tags
        assert lo / 4 - 1e-9 <= abs(d0) <= hi + 1e-9  # halved at most twice
        assert abs(psi0) <= smp.Sampling().recovery_heading_rad + 1e-9
        # the ego sits d0 beside the expert, heading psi0 off
        c, sn = math.cos(n.ego_pose[2]), math.sin(n.ego_pose[2])
        dx, dy = s.ego_pose[:2] - n.ego_pose[:2]
        assert -dx * sn + dy * c == pytest.approx(d0, abs=1e-6)
        assert math.remainder(s.ego_pose[2] - n.ego_pose[2], math.tau) == pytest.approx(
            psi0, abs=1e-6)
        # the same world, the same time; a different picture
        assert np.array_equal(s.objects, n.objects) and s.image_front != n.image_front
        # the future: the displaced pose is the ego frame's origin, the way back ends on the
        # expert's own future once the return is driven
        def world(smp_, pts):
            return smp_.ego_pose[:2] + np.stack(
                [pts[:, 0] * math.cos(smp_.ego_pose[2]) - pts[:, 1] * math.sin(smp_.ego_pose[2]),
                 pts[:, 0] * math.sin(smp_.ego_pose[2]) + pts[:, 1] * math.cos(smp_.ego_pose[2])],
                1)
        gap = np.linalg.norm(world(s, s.future) - world(n, n.future), axis=1)
        travel = np.linalg.norm(world(n, n.future)[-1] - n.ego_pose[:2])
        if travel > smp.RECOVERY_MAX_TIME_S * n.ego_state[0] + 1.0:
            assert gap[-1] < 0.05
        # a heading error away from the lane carries the ego out a little first (the quintic's
        # heading term peaks at 0.2 x length x tan(psi0)), never further
        longest = max(smp.RECOVERY_MIN_LENGTH_M, smp.RECOVERY_MAX_TIME_S * n.ego_state[0])
        assert gap.max() <= abs(d0) + 0.2 * longest * math.tan(abs(psi0)) + 0.1
        # the ego box stays in the drivable area at every pose
        area = collision.DrivableArea(rn.local_drivable(s.ego_pose[0], s.ego_pose[1], 60.0))
        poses = np.concatenate([s.ego_pose[None], np.c_[world(s, s.future), s.future[:, 2]
                                                        + s.ego_pose[2]]])
        for p in poses:
            assert area.ContainsBox(collision.Box2(*checks.ego_box(p)))


def test_recovery_way_back_is_comfortable(scenes):
    rn, _, _ = scenes
    import random

    from sng.world.routing import random_route

    plan = random_route(rn, random.Random(3))
    expert = ExpertDriver(plan)
    s = np.linspace(20.0, 20.0 + 4.0 * 8.0, 41)   # 8 m/s for 4 s at 10 Hz
    v = np.full(41, 8.0)
    rec = smp.recovery_for(expert, s, v, 1.2, 0.1)
    assert rec is not None and rec.length >= smp.RECOVERY_TIME_S * 8.0 - 1e-9
    assert smp.recovery_comfortable(expert, rec, s, v)
    # a return in 1 m is not
    assert not smp.recovery_comfortable(expert, Recovery(20.0, 1.0, 1.2, 0.1), s, v)


def test_junction_recipe_maps_cover_every_kind_and_keep_splits_apart():
    train = JUNCTION_MAPS["train"]
    n_train = sum(v if isinstance(v, int) else len(v) for v in train.values())
    assert n_train >= 40 and set(train) == {"grid", "roundabout", "highway", "osm"}
    areas = {s: set(JUNCTION_MAPS[s]["osm"]) for s in JUNCTION_MAPS}
    assert areas["train"].isdisjoint(areas["val"] | areas["test"] | set(BENCHMARK_OSM_AREAS))
    assert areas["val"].isdisjoint(areas["test"])
    assert set().union(*areas.values(), BENCHMARK_OSM_AREAS) <= set(maps.OSM_AREAS)
    tasks = plan_tasks(GenerateConfig(scenes=500, recipe="junctions"))
    bench = plan_tasks(GenerateConfig(scenes=200, recipe="benchmark"))
    def names(ts, split):
        return {(t.kind, t.map_seed, t.area) for t in ts if t.split == split}
    assert len(names(tasks, "train")) == n_train
    assert names(tasks, "train").isdisjoint(names(tasks, "val") | names(tasks, "test")
                                            | names(bench, "test"))
    def gen_seeds(ts):
        return {t.map_seed for t in ts if t.map_seed is not None}
    assert max(gen_seeds(tasks)) < SEED_RANGE <= min(gen_seeds(bench)) < 2 * SEED_RANGE
    seeds = [s for t in tasks for s in t.scene_seeds]
    assert len(seeds) == len(set(seeds)) == 500 and max(seeds) < maps.SUMO_SEED_MAX
    assert {t.split for t in bench} == {"test"}
    # the same config, the same plan; another seed, other maps and scenes
    again = plan_tasks(GenerateConfig(scenes=500, recipe="junctions"))
    assert [(t.map_seed, t.scene_seeds) for t in again] == [(t.map_seed, t.scene_seeds)
                                                            for t in tasks]
    other = plan_tasks(GenerateConfig(scenes=500, recipe="junctions", seed=1))
    assert gen_seeds(other).isdisjoint(gen_seeds(tasks))


def test_osm_areas_share_no_road(tmp_path):
    import osmium

    src = maps.pyrosm_extract("test_pbf")
    nodes = []
    for r, c in ((0, 0), (0, 1)):
        out = maps.clip_osm(src, maps.osm_tile_bounds("test", r, c), tmp_path / f"{r}{c}.osm")
        ids = {n.id for n in osmium.FileProcessor(str(out), osmium.osm.NODE)}
        ways = [("highway" in w.tags, [nd.ref for nd in w.nodes])
                for w in osmium.FileProcessor(str(out), osmium.osm.WAY)]
        assert ways and all(highway for highway, _ in ways)
        assert all(r in ids for _, refs in ways for r in refs)
        nodes.append(ids)
    assert nodes[0] and nodes[1] and nodes[0].isdisjoint(nodes[1])
    with pytest.raises(ValueError, match="atlantis"):
        maps.build_osm_area("atlantis_r0c0", tmp_path)
    with pytest.raises(ValueError, match="r5c0"):
        maps.osm_tile_bounds("test", 5, 0)


def test_every_osm_area_builds_a_routable_network(tmp_path):
    import random

    from sng.world.network import RoadNetwork
    from sng.world.routing import random_route

    for name in (maps.OSM_AREAS[0], "helsinki_r1c1"):
        rn = RoadNetwork(maps.build_osm_area(name, tmp_path))
        assert rn.path.name == f"osm_{name}.net.xml"
        plan = random_route(rn, random.Random(0))
        assert plan.length > 100.0


def test_sumo_seed_maps_into_range():
    assert maps.sumo_seed(0, "x") == 0 and maps.sumo_seed(2**31 - 1, "x") == 2**31 - 1
    for v in (4242 * 1000003, 2**31, -1, 10**30):
        m = maps.sumo_seed(v, "scene seed")
        assert 0 <= m <= maps.SUMO_SEED_MAX and m == maps.sumo_seed(v, "other")
    assert maps.sumo_seed(2**31, "x") != maps.sumo_seed(2**31 + 1, "x")
    with pytest.raises(TypeError, match="scene seed.*1.5"):
        maps.sumo_seed(1.5, "scene seed")
    with pytest.raises(ValueError, match="seed must be an integer >= 0, got -3"):
        GenerateConfig(seed=-3)


def test_generate_with_seed_4242_runs_sumo(tmp_path):
    """The seed handed to SUMO is derived (4242 x 1000003 for the first scene): it used to
    overflow SUMO's int and crash it."""
    from sng.world.cli import main
    from sng.world.dataset import load_manifest

    assert 4242 * 1000003 > maps.SUMO_SEED_MAX
    rc = main(["generate", "--out", str(tmp_path / "d"), "--scenes", "1", "--seed", "4242",
               "--duration", "8", "--vehicles", "10", "--workers", "1", "--quiet"])
    assert rc == 0
    m = load_manifest(tmp_path / "d")
    assert m["samples"] > 0 and not m["shards"][0]["failures"]


def _old_shard(path, sample: Sample) -> None:
    """A shard as written before the optional fields existed (record layout of shards.py)."""
    old = ("scene_id", "map_name", "t", "image_front", "camera_front", "camera_front_extrinsics",
           "ego_pose", "ego_state", "ego_history", "yaw_rate", "command", "future", "objects",
           "objects_future", "drivable_area", "lanes", "lane_ids", "traffic_lights", "route_s",
           "tags", "image_rear")
    with open(path, "wb") as f:
        f.write(MAGIC)
        def record(obj) -> int:
            off = f.tell()
            data = pickle.dumps(obj, protocol=5)
            f.write(struct.pack("<Q", len(data)) + data)
            return off
        scene = record({"scene_id": sample.scene_id, "route_xy": sample.route_xy,
                        "maneuvers": sample.maneuvers})
        one = record({k: getattr(sample, k) for k in old})
        index = record({"scenes": {sample.scene_id: scene}, "samples": [one]})
        f.write(struct.pack("<Q", index) + END)


def test_shards_written_before_the_new_fields_still_load(scenes, tmp_path):
    _, junction, _ = scenes
    path = tmp_path / "old.sng"
    _old_shard(path, junction[0])
    s = ShardReader(path)[0]
    assert s.image_front_narrow is None and s.camera_front_narrow is None
    assert s.maneuver_tag == "" and s.next_maneuver is None and s.recovery_offset is None
    assert math.isnan(s.next_maneuver_distance_m)
    assert np.array_equal(s.future, junction[0].future)


def test_sample_checks_the_new_fields(scenes):
    import dataclasses

    s = scenes[1][0]
    with pytest.raises(ValueError, match="maneuver_tag"):
        dataclasses.replace(s, maneuver_tag="fly")
    with pytest.raises(ValueError, match="recovery_offset"):
        dataclasses.replace(s, recovery_offset=np.zeros(3))
    with pytest.raises(ValueError, match="image_front_narrow"):
        dataclasses.replace(s, camera_front_narrow=None)

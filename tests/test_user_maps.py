"""User maps end to end (issue 15's rough edges): a real SUMO network that ships inside the
eclipse-sumo wheel (tools/game/cross, a 20 kB crossing), as .net.xml and .net.xml.gz, through
sng-world generate / preview and into open-loop evaluation. Tiny scenes: seconds in all."""

from __future__ import annotations

import gzip
import json
import math
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from sng.eval.data import load_scenes
from sng.world import cli as world_cli
from sng.world import maps


@pytest.fixture
def cross_gz(tmp_path, cross_net) -> Path:
    out = tmp_path / "cross.net.xml.gz"
    out.write_bytes(gzip.compress(cross_net.read_bytes()))
    return out


TINY = ["--scenes", "2", "--scenes-per-map", "2", "--vehicles", "5", "--workers", "1",
        "--quiet"]


def _generate(out: Path, map_file: Path, duration_s: float = 6.0) -> int:
    return world_cli.main(["generate", "--out", str(out), "--map", str(map_file),
                           "--duration", str(duration_s), *TINY])


def test_gz_map_is_read_and_named_by_content(tmp_path, cross_net, cross_gz):
    a = maps.load_user_map(cross_net, tmp_path / "a")
    b = maps.load_user_map(cross_gz, tmp_path / "b")
    assert a.read_bytes() == cross_net.read_bytes() == b.read_bytes()
    assert a.name == b.name == f"{maps.user_map_name(cross_net)}.net.xml"
    assert a.name.startswith("cross_") and len(a.name) == len("cross_.net.xml") + 10


def test_same_name_other_content_gets_another_id(tmp_path, cross_net):
    other = tmp_path / "x" / "cross.net.xml"
    other.parent.mkdir()
    other.write_text(cross_net.read_text().replace('speed="13.89"', 'speed="13.88"', 1))
    assert maps.user_map_name(other) != maps.user_map_name(cross_net)


def test_bad_gz_is_a_clear_error(tmp_path):
    bad = tmp_path / "broken.net.xml.gz"
    bad.write_bytes(b"not gzip at all")
    with pytest.raises(ValueError, match="broken.net.xml.gz: not a readable gzip"):
        maps.load_user_map(bad, tmp_path / "out")


def test_generate_on_gz_map_copies_it_into_the_dataset(tmp_path, cross_gz, cross_net):
    out = tmp_path / "ds"
    assert _generate(out, cross_gz) == 0
    m = json.loads((out / "manifest.json").read_text())
    name = maps.user_map_name(cross_net)
    assert m["samples"] > 0
    for shard in m["shards"]:
        assert shard["map"] == name
        assert shard["map_path"] == f"maps/{name}.net.xml"
        assert (out / shard["map_path"]).read_bytes() == cross_net.read_bytes()
    # evaluation scores against the dataset's own map: the lane speed limit is the map's
    scenes, samples = load_scenes(out, "train")
    assert scenes and all(s.scene_id.startswith(f"{name}-") for s in scenes)
    assert {s.speed_limit_mps for s in scenes} == {13.89}


def test_generate_with_net_xml_inside_maps_folder_reuses_it(tmp_path, cross_net):
    out = tmp_path / "ds"
    inside = out / "maps" / f"{maps.user_map_name(cross_net)}.net.xml"
    inside.parent.mkdir(parents=True)
    shutil.copyfile(cross_net, inside)
    assert _generate(out, inside) == 0
    assert sorted(p.name for p in (out / "maps").iterdir()) == [inside.name]


def test_zero_samples_is_an_error(tmp_path, cross_net, capsys):
    out = tmp_path / "ds"
    assert _generate(out, cross_net, duration_s=1.0) == 2
    err = capsys.readouterr().err
    assert "no samples: 2 scenes on map" in err and "raise --duration" in err
    assert not (out / "manifest.json").exists()


def test_preview_reads_gz_map(tmp_path, cross_gz):
    png = tmp_path / "p.png"
    assert world_cli.main(["preview", "--out", str(png), "--map", str(cross_gz),
                           "--time", "1"]) == 0
    img = cv2.imread(str(png))
    assert img is not None and img.shape[0] >= 256 and img.shape[1] >= 512


@pytest.fixture(scope="module")
def cross_ds(tmp_path_factory, cross_net) -> Path:
    """A dataset on one user map: every scene in train (one map -> one task)."""
    out = tmp_path_factory.mktemp("cross_ds")
    assert _generate(out, cross_net) == 0
    return out


def test_openloop_picks_the_only_split_with_data(cross_ds, tmp_path, capsys):
    from sng.eval import cli as eval_cli

    assert eval_cli.main(["openloop", "--data", str(cross_ds), "--out", str(tmp_path / "ev"),
                          "--planners", "constant_velocity", "--gallery", "0", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "'val' (the default) has no samples; evaluating 'train'" in err
    assert json.loads((tmp_path / "ev" / "openloop.json").read_text())["per_scene"][
        "constant_velocity"]


def test_openloop_empty_split_names_the_splits_with_data(cross_ds, tmp_path, capsys):
    from sng.eval import cli as eval_cli

    n = json.loads((cross_ds / "manifest.json").read_text())["splits"]["train"]["samples"]
    assert eval_cli.main(["openloop", "--data", str(cross_ds), "--out", str(tmp_path / "ev"),
                          "--split", "test", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"split 'test' has no samples; splits with samples: train ({n} samples)" in err
    with pytest.raises(ValueError, match=r"splits with samples: train \("):
        load_scenes(cross_ds, "val")


def test_choose_split_without_default_and_two_splits_is_an_error(tmp_path):
    from sng.eval.data import choose_split

    shards = [{"split": "train", "samples": 4}, {"split": "test", "samples": 2}]
    (tmp_path / "manifest.json").write_text(json.dumps({"shards": shards}))
    with pytest.raises(ValueError, match=r"pass --split, splits with samples: train \(4 "
                                         r"samples\), test \(2 samples\)"):
        choose_split(tmp_path, None)
    assert choose_split(tmp_path, "test") == ("test", None)
    with pytest.raises(ValueError, match="--split: unknown 'dev'"):
        choose_split(tmp_path, "dev")


@pytest.mark.parametrize("yaw_rad", [0.0, 0.7, math.pi / 2, -2.5])
def test_gallery_ego_triangle_points_along_the_heading(yaw_rad):
    from sng.eval.report import ego_marker

    style = ego_marker(yaw_rad)
    pts = style.get_transform().transform(style.get_path().vertices)
    pts = np.unique(pts.round(9), axis=0)  # the closed path repeats its first vertex
    tip = pts[np.argmax(np.linalg.norm(pts - pts.mean(0), axis=1))] - pts.mean(0)
    assert math.atan2(tip[1], tip[0]) == pytest.approx(math.atan2(math.sin(yaw_rad),
                                                                  math.cos(yaw_rad)), abs=1e-6)


def test_gallery_file_name_has_no_colon(tmp_path):
    from sng.eval.cli import write_openloop
    from sng.eval.evaluate import evaluate_open_loop
    from sng.eval.handmade import handmade_suite
    from sng.eval.planners import ConstantVelocity

    class Named(ConstantVelocity):
        name = "model:tiny/v1"

    scenes = handmade_suite()[:2]
    write_openloop(tmp_path, scenes, evaluate_open_loop(scenes, [Named()], progress=False), 2)
    assert (tmp_path / "worst_model_tiny_v1.png").is_file()
    assert not [p for p in tmp_path.rglob("*") if ":" in p.name]


def test_two_osm_files_named_alike_get_two_maps(tmp_path):
    """Every OSM download is map.osm: the dataset's maps (and so map and scene ids) differ."""
    from sng.world.network import RoadNetwork

    a, b = tmp_path / "a" / "map.osm.pbf", tmp_path / "b" / "map.osm"
    a.parent.mkdir()
    b.parent.mkdir()
    shutil.copyfile(maps.pyrosm_extract("test_pbf"), a)  # shipped in pyrosm: no download
    maps.clip_osm(a, maps.osm_tile_bounds("test", 1, 1), b)
    na, nb = maps.load_user_map(a, tmp_path / "maps"), maps.load_user_map(b, tmp_path / "maps")
    assert na != nb and na.name.startswith("map_") and nb.name.startswith("map_")
    assert len(RoadNetwork(nb).lanes) < len(RoadNetwork(na).lanes)


# ---- closed loop on a user map, scene families, route length, folders of maps ------------------

def _variant(cross_net: Path, folder: Path, speed: str) -> Path:
    """A copy of the cross map with another first speed limit: another content, another map."""
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"cross_{speed.replace('.', '')}.net.xml"
    out.write_text(cross_net.read_text().replace('speed="13.89"', f'speed="{speed}"', 1))
    return out


def test_closedloop_expert_completes_the_user_map_suite(tmp_path, cross_net, capsys):
    """The user-map suite of CI: two routes through the crossing's traffic light (scene family
    junction), expert in closed loop: every route completed without an infraction; a progress
    line per route on stderr."""
    from sng.eval import cli as eval_cli

    out = tmp_path / "cl"
    assert eval_cli.main(["closedloop", "--map", str(cross_net), "--routes", "2",
                          "--families", "junction", "--planners", "expert_replay",
                          "--out", str(out)]) == 0
    res = json.loads((out / "closedloop.json").read_text())["expert_replay"]
    name = maps.user_map_name(cross_net)
    assert [r["name"] for r in res["routes"]] == [f"{name}_r0", f"{name}_r1"]
    for r in res["routes"]:
        assert r["success"] and r["completion"] >= 0.99, r
        assert "traffic_signs" in r["families"]  # the route passes the crossing's light
    assert res["summary"]["driving_score"] == pytest.approx(100.0)
    assert list(res["maps"]) == [name] and res["maps"][name]["routes"] == 2
    suite = json.loads((out / "suite.json").read_text())
    assert {s["map_file"] for s in suite} == {str(out / "maps" / f"{name}.net.xml")}
    assert "## Per map" in (out / "closedloop.md").read_text()
    err = capsys.readouterr().err
    for i in (0, 1):
        assert f"[closedloop] expert_replay {i + 1}/2 {name}_r{i}: DS 100.0, RC " in err, err


def test_map_suite_is_seeded_and_per_map(tmp_path, cross_net):
    from sng.eval.closed_loop import map_suite_specs
    from sng.world.network import RoadNetwork

    folder = tmp_path / "maps_in"
    folder.mkdir()
    shutil.copyfile(cross_net, folder / "cross.net.xml")
    (folder / "cross.net.xml.gz").write_bytes(gzip.compress(cross_net.read_bytes()))  # same map
    other = _variant(cross_net, folder, "13.5")
    (folder / "notes.txt").write_text("not a map")
    a = map_suite_specs(folder, tmp_path / "m", seed=3, routes=3)
    assert a == map_suite_specs(folder, tmp_path / "m", seed=3, routes=3)  # same seed, same suite
    names = [maps.user_map_name(cross_net), maps.user_map_name(other)]
    assert sorted({s.map_name for s in a}) == sorted(names)
    assert [s.name for s in a if s.map_name == names[0]] == [f"{names[0]}_r{i}" for i in range(3)]
    rn = RoadNetwork(cross_net)
    for s in a:  # routes of 100-300 m (a map without one: down to 50 m)
        assert 50.0 <= sum(rn.net.getEdge(e).getLength() for e in s.route_edges) <= 300.0
        assert Path(s.map_file).parent == tmp_path / "m"
    assert map_suite_specs(cross_net, tmp_path / "m", seed=4, routes=3) != [
        s for s in a if s.map_name == names[0]]


@pytest.mark.parametrize("argv, message", [
    (["--map", "MISSING"], "--map: .*MISSING: map file or folder does not exist"),
    (["--map", "EMPTY_DIR"], "--map: folder .*EMPTY_DIR holds no map file"),
    (["--map", "CROSS", "--families", "motorway"],
     "families: motorway: cross_[0-9a-f]{10}.net.xml has no highway edge"),
    (["--map", "CROSS", "--families", "bridge"], "--families: unknown scene families"),
    (["--map", "CROSS", "--routes", "0"], "--routes: need an integer >= 1 with --map, got 0"),
    (["--map", "CROSS", "--min-route-m", "300", "--max-route-m", "100"],
     "--min-route-m, --max-route-m: need 0 < min <= max, got 300.0 and 100.0"),
    (["--map", "CROSS", "--suite", "smoke"], "--suite smoke and --map .*: give one of them"),
    (["--suite", "smoke", "--max-route-m", "100"], "--max-route-m: only with --map"),
    (["--map", "FOOTWAYS"], "--map: .*footways.net.xml: .*network has no lanes for passenger"),
])
def test_closedloop_map_errors_name_the_field(tmp_path, cross_net, capsys, argv, message):
    import re

    from sng.eval import cli as eval_cli

    (tmp_path / "EMPTY_DIR").mkdir()
    footways = tmp_path / "footways.net.xml"  # no lane a car may use: no routable edge
    footways.write_text(cross_net.read_text().replace("<lane ", '<lane allow="pedestrian" '))
    subst = {"MISSING": str(tmp_path / "MISSING"), "EMPTY_DIR": str(tmp_path / "EMPTY_DIR"),
             "CROSS": str(cross_net), "FOOTWAYS": str(footways)}
    argv = [subst.get(a, a) for a in argv]
    assert eval_cli.main(["closedloop", *argv, "--planners", "expert_replay",
                          "--out", str(tmp_path / "out")]) == 2
    assert re.search(message, capsys.readouterr().err)


def test_scene_families_of_cross_routes(cross_net):
    import random

    from sng.world.network import RoadNetwork
    from sng.world.routing import NoRouteError, plan_route, random_route
    from sng.world.sampling import scene_families

    rn = RoadNetwork(cross_net)
    # 1o -> 1fo passes a node where the arm only changes its lanes: no junction
    assert scene_families(plan_route(rn, ["1o", "1fo"]), rn) == set()
    # 4si -> 1o crosses the lit four-way crossing
    assert scene_families(plan_route(rn, ["4si", "1o"]), rn) == {"junction"}
    seen = []
    plan = random_route(rn, random.Random(0), 100.0, 300.0,
                        accept=lambda p: seen.append(p) or len(seen) >= 3)
    assert plan is seen[-1] and len(seen) == 3  # the first route accepted, none refused
    with pytest.raises(NoRouteError, match="among the allowed origins"):
        random_route(rn, random.Random(0), origins=set())


def test_generate_motorway_family_gives_motorway_driving(tmp_path):
    """The wheel's tools/game/highway map (motorway, ramps, a rural road): with --families
    motorway every sample is highway driving."""
    net = Path(maps.sumo_home()) / "tools" / "game" / "highway" / "highway.net.xml"
    out = tmp_path / "ds"
    assert world_cli.main(["generate", "--out", str(out), "--map", str(net), "--families",
                           "motorway", "--duration", "8", *TINY]) == 0
    m = json.loads((out / "manifest.json").read_text())
    assert m["samples"] > 0 and m["tag_histogram"]["highway"] == m["samples"]
    assert m["config"]["families"] == ["motorway"]


def test_generate_route_length_and_family_errors(tmp_path, cross_net, capsys):
    out = tmp_path / "ds"
    assert world_cli.main(["generate", "--out", str(out), "--map", str(cross_net),
                           "--min-route-m", "500", "--max-route-m", "400", *TINY]) == 2
    assert "min_route_m, max_route_m: need 0 < min <= max" in capsys.readouterr().err
    assert world_cli.main(["generate", "--out", str(out), "--map", str(cross_net),
                           "--families", "motorway", *TINY]) == 2
    err = capsys.readouterr().err
    assert "no samples: 2 scenes on map" in err and "has no highway edge" in err
    # routes longer than any on the map: the reason on stderr
    assert world_cli.main(["generate", "--out", str(out), "--map", str(cross_net),
                           "--min-route-m", "2000", "--max-route-m", "3000", *TINY]) == 2
    assert "no route of 1000-3000 m found" in capsys.readouterr().err


def test_generate_folder_of_maps_splits_by_map(tmp_path, cross_net):
    from sng.world.generate import GenerateConfig, plan_tasks

    folder = tmp_path / "maps_in"
    files = [_variant(cross_net, folder, v) for v in ("13.1", "13.2", "13.3")]
    tasks = plan_tasks(GenerateConfig(scenes=6, scenes_per_map=1, map_file=str(folder)))
    assert [t.map_file for t in tasks] == [str(f) for f in files] * 2
    by_map = {t.map_file: {u.split for u in tasks if u.map_file == t.map_file} for t in tasks}
    assert sorted(next(iter(s)) for s in by_map.values()) == ["test", "train", "val"]
    assert all(len(s) == 1 for s in by_map.values())  # splits never share a map


def test_preview_folder_of_maps_writes_one_picture_per_map(tmp_path, cross_net, cross_gz):
    folder = tmp_path / "maps_in"
    folder.mkdir()
    shutil.copyfile(cross_gz, folder / cross_gz.name)
    other = _variant(cross_net, folder, "13.5")
    out = tmp_path / "pics"
    assert world_cli.main(["preview", "--out", str(out), "--map", str(folder),
                           "--time", "1"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"{maps.user_map_name(f)}.png" for f in (cross_net, other))


def test_route_map_path_keeps_the_suites_converted_map(tmp_path, cross_net):
    """A map the suite converted (an OSM file: named by the OSM's hash, not by the network's)
    is driven as it lies in maps/, not copied again under another name."""
    from sng.eval.closed_loop import RouteSpec, route_map_path

    inside = tmp_path / "maps" / "osmfile_0123456789.net.xml"
    inside.parent.mkdir()
    shutil.copyfile(cross_net, inside)
    spec = RouteSpec("r", "user", 0, 0, map_file=str(inside), route_edges=("4si", "1o"))
    assert route_map_path(spec, tmp_path / "maps") == inside
    outside = RouteSpec("r", "user", 0, 0, map_file=str(cross_net))
    assert route_map_path(outside, tmp_path / "maps").name == (
        f"{maps.user_map_name(cross_net)}.net.xml")
    assert len(list((tmp_path / "maps").iterdir())) == 2


@pytest.mark.parametrize("frame_s, maneuver_s, time_s, want", [
    ([0.0, 10.0, 20.0, 30.0, 40.0], [50.0], None, 2),   # last frame 25 m or more before it
    ([30.0, 40.0], [50.0], None, 0),                     # starts closer: the first frame
    ([0.0, 10.0, 20.0], [], None, 2),                    # no maneuver: 10 s (t = 5 s each)
    ([0.0, 10.0, 20.0, 30.0], [50.0], 5.0, 1),           # --time given: that frame
    ([0.0, 10.0], [50.0], 99.0, 1),                      # past the end: the last frame
])
def test_preview_frame_is_the_approach_to_the_first_maneuver(frame_s, maneuver_s, time_s, want):
    from sng.world.preview import frame_index

    t = 5.0 * np.arange(len(frame_s))
    assert frame_index(np.array(frame_s), np.array(maneuver_s), t, time_s) == want
    with pytest.raises(ValueError, match="no frame"):
        frame_index(np.array([]), np.array(maneuver_s), np.array([]), time_s)


def test_preview_shows_the_whole_map_and_has_no_blank_panel(tmp_path, cross_net):
    from sng.world.preview import PANEL_PX, ROUTE_BGR

    png = tmp_path / "p.png"
    assert world_cli.main(["preview", "--out", str(png), "--map", str(cross_net)]) == 0
    img = cv2.imread(str(png))
    cam_h = img.shape[0] - PANEL_PX
    assert img.shape[1] == 2 * PANEL_PX and cam_h > 100
    quads = {"map": img[:PANEL_PX, :PANEL_PX], "bev": img[:PANEL_PX, PANEL_PX:],
             "camera": img[PANEL_PX:, :PANEL_PX], "text": img[PANEL_PX:, PANEL_PX:]}
    for name, q in quads.items():  # every panel holds a picture or text, none is one colour
        share = np.mean(np.all(q == np.median(q.reshape(-1, 3), 0), axis=-1))
        assert share < 0.97, (name, share)
    route = np.all(np.abs(quads["map"].astype(int) - ROUTE_BGR) < 30, axis=-1)
    assert route.sum() > 200  # the route is drawn on the whole map

"""sng.eval.diagnose: the PDMS loss split by cause, the spot each failure is at, and the
`sng-eval diagnose` / `openloop --map` commands on the wheel's cross map (tiny scenes)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from sng.eval import cli as eval_cli
from sng.eval.config import PdmConfig
from sng.eval.diagnose import (
    CAUSES,
    diagnose_planner,
    lane_kink_deg,
    split_loss,
    subcause,
    table,
)
from sng.eval.handmade import stopped_car, straight_plan, straight_road_scene
from sng.eval.metrics import pdm_score
from sng.eval.reference import ReferencePlanner
from sng.world import maps


@pytest.mark.parametrize("row, main, parts", [
    ({"nc": 1, "dac": 1, "ttc": 1, "c": 1, "ep": 1}, None, {}),
    ({"nc": 0, "dac": 1, "ttc": 1, "c": 1, "ep": 0}, "nc", {"nc": 1.0}),
    ({"nc": 0.5, "dac": 1, "ttc": 1, "c": 1, "ep": 1}, "nc_static", {"nc_static": 0.5}),
    ({"nc": 0, "dac": 0, "ttc": 0, "c": 0, "ep": 0}, "nc", {"nc": 1.0}),
    ({"nc": 1, "dac": 0, "ttc": 1, "c": 1, "ep": 0}, "dac", {"dac": 1.0}),
    ({"nc": 1, "dac": 1, "ttc": 0, "c": 1, "ep": 1}, "ttc", {"ttc": 5 / 12}),
    ({"nc": 1, "dac": 1, "ttc": 1, "c": 0, "ep": 0.4}, "ep",
     {"ep": 5 * 0.6 / 12, "comfort": 2 / 12}),
    # static hit and a shortfall: the multiplier's part first, the rest scaled by NC x DAC
    ({"nc": 0.5, "dac": 1, "ttc": 1, "c": 1, "ep": 0.0}, "nc_static",
     {"nc_static": 0.5, "ep": 0.5 * 5 / 12}),
])
def test_split_loss_adds_up_to_one_minus_pdms(row, main, parts):
    loss = split_loss(row)
    want = 1.0 - float(pdm_score(*(np.array([row[k]], float) for k in
                                   ("nc", "dac", "ttc", "ep", "c")), PdmConfig())[0])
    assert loss.total == pytest.approx(want)
    assert loss.main == main
    assert {k: v for k, v in loss.parts.items() if v > 0} == pytest.approx(parts)
    assert set(loss.parts) == set(CAUSES)


@pytest.mark.parametrize("lane, point, deg", [
    (np.array([[0.0, 0.0], [10.0, 0.0]]), (5, 0), 0.0),                      # 2 vertices
    (np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]), (10, 0), 0.0),         # straight
    (np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]), (10, 0), 90.0),       # corner
    (np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 0.0], [10.0, -10.0]]), (9, 0), 90.0),  # dup
    (np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]), (100, 100), 0.0),     # far away
    (np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 10.0 * math.tan(math.radians(50))]]),
     (10, 0), 50.0),
])
def test_lane_kink_deg(lane, point, deg):
    assert lane_kink_deg(lane, np.array(point, float)) == pytest.approx(deg, abs=1e-6)


def _diagnose(scene, plan, name="p"):
    ref = ReferencePlanner()
    res = ref.score_many_with_reference([scene], [plan[None]])
    return diagnose_planner(name, [scene], res, [{"split": "x", "sample_index": 3}], worst=5)


def test_plan_off_the_road_names_the_corner_gap_and_lane():
    scene = straight_road_scene(speed_mps=10.0)
    rep = _diagnose(scene, straight_plan(10.0, lateral_m=-6.0))   # 6 m right: off the road
    assert rep["causes"]["dac"]["samples"] == 1 and rep["causes"]["dac"]["main_cause_of"] == 1
    assert rep["pdms"] == 0.0 and rep["pdms_lost"] == pytest.approx(100.0)
    row = rep["worst"][0]
    assert row["main_cause"] == "dac" and row["split"] == "x" and row["sample_index"] == 3
    assert row["lane_id"] == "e0_0" and row["position"] == [50.0, 0.0]
    d = row["dac"]
    assert 0.0 < d["gap_m"] <= d["max_gap_m"] and d["max_gap_m"] > 2.0
    assert d["lane_id"] == "e0_0" and d["lane_kink_deg"] == 0.0
    assert d["corner"][1] < -3.5 / 2      # right of the road's edge
    assert subcause("dac", d) == "lane edge"
    assert rep["causes"]["dac"]["by_detail"]["lane edge"]["samples"] == 1


def test_plan_into_a_standing_car_names_the_object():
    scene = straight_road_scene(speed_mps=10.0, objects=[stopped_car(70.0, object_id=42)[0]])
    rep = _diagnose(scene, straight_plan(10.0))
    row = rep["worst"][0]
    assert row["main_cause"] == "nc" and rep["causes"]["nc"]["samples"] == 1
    assert row["nc"]["object_id"] == 42 and row["nc"]["object_standing"]
    assert row["nc"]["box_distance_m"] == pytest.approx(0.0, abs=1e-6)
    assert 0.0 < row["nc"]["centre_distance_m"] < 5.0
    assert subcause("nc", row["nc"]) == "standing object"


def test_slow_plan_loses_ep_and_causes_add_up():
    scenes = [straight_road_scene(f"s{i}", speed_mps=10.0) for i in range(3)]
    plans = [straight_plan(10.0), straight_plan(10.0, accel_mps2=-2.0), straight_plan(3.0)]
    ref = ReferencePlanner()
    res = ref.score_many_with_reference(scenes, [p[None] for p in plans])
    where = [{"split": "val", "sample_index": i} for i in range(3)]
    rep = diagnose_planner("p", scenes, res, where, worst=2)
    lost = sum(v["pdms_lost"] for v in rep["causes"].values())
    assert lost == pytest.approx(rep["pdms_lost"]) and rep["causes"]["ep"]["samples"] >= 2
    assert [r["sample_index"] for r in rep["worst"]] == [2, 1]   # slowest first
    assert rep["worst"][0]["ep"]["ego_speed_mps"] == 10.0
    assert rep["worst"][0]["ep"]["progress_m"] < rep["worst"][0]["ep"]["reference_progress_m"]
    assert subcause("ep", rep["worst"][0]["ep"]) == "moving, nothing ahead"
    text = table([rep])
    assert "| p | 3 |" in text and "- moving, nothing ahead" in text


def test_diagnose_planner_checks_lengths():
    with pytest.raises(ValueError, match="1 scenes, 0 results, 0 locations"):
        diagnose_planner("p", [straight_road_scene()], [], [])


# ---- the commands, on a real network of the eclipse-sumo wheel --------------------------------

TINY_MAP = ["--scenes", "2", "--scenes-per-map", "1", "--vehicles", "5", "--duration", "8",
            "--quiet"]


def test_openloop_map_generates_and_scores_every_split(tmp_path, cross_net):
    out = tmp_path / "ev"
    assert eval_cli.main(["openloop", "--map", str(cross_net), "--out", str(out),
                          "--planners", "expert_replay", "--gallery", "0", *TINY_MAP]) == 0
    manifest = json.loads((out / "dataset" / "manifest.json").read_text())
    assert manifest["config"]["map_file"] == str(cross_net) and manifest["samples"] > 0
    per_scene = json.loads((out / "openloop.json").read_text())["per_scene"]["expert_replay"]
    assert len(per_scene) == manifest["samples"]   # both shards' splits, every sample
    assert {s["split"] for s in manifest["shards"] if s["samples"]} == {"train"}


def test_openloop_map_limit_and_seed(tmp_path, cross_net):
    out = tmp_path / "ev"
    assert eval_cli.main(["openloop", "--map", str(cross_net), "--out", str(out), "--limit",
                          "3", "--seed", "5", "--planners", "constant_velocity", "--gallery",
                          "0", *TINY_MAP]) == 0
    assert json.loads((out / "dataset" / "manifest.json").read_text())["config"]["seed"] == 5
    rows = json.loads((out / "openloop.json").read_text())["per_scene"]["constant_velocity"]
    assert len(rows) == 3


@pytest.mark.parametrize("make, match", [
    (lambda d: d / "nothing.net.xml", r"error: --map: .*nothing.net.xml: map file or folder "
                                      r"does not exist\n$"),
    (lambda d: (d / "bad.net.xml").write_text("<net>") and d / "bad.net.xml",
     r"error: --map .*/bad.net.xml: .*malformed network XML"),
])
def test_openloop_bad_map_names_the_option_and_value(tmp_path, capsys, make, match):
    bad = make(tmp_path)
    assert eval_cli.main(["openloop", "--map", str(bad), "--out", str(tmp_path / "ev"),
                          *TINY_MAP]) == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err


def test_openloop_map_bad_option_is_named(tmp_path, cross_net, capsys):
    assert eval_cli.main(["openloop", "--map", str(cross_net), "--out", str(tmp_path / "e"),
                          "--scenes", "0", "--quiet"]) == 2
    assert "scenes must be >= 1, got 0" in capsys.readouterr().err


def test_openloop_needs_data_or_map(tmp_path, capsys):
    with pytest.raises(SystemExit):
        eval_cli.main(["openloop", "--out", str(tmp_path)])
    assert "one of the arguments --data --map is required" in capsys.readouterr().err


def test_diagnose_command_on_a_map(tmp_path, cross_net, capsys):
    out = tmp_path / "diag"
    assert eval_cli.main(["diagnose", "--map", str(cross_net), "--out", str(out),
                          "--planners", "expert_replay,constant_velocity", "--worst", "4",
                          *TINY_MAP]) == 0
    rep = json.loads((out / "diagnose.json").read_text())
    assert rep["source"]["map"] == str(cross_net)
    by_name = {p["planner"]: p for p in rep["planners"]}
    assert set(by_name) == {"expert_replay", "constant_velocity"}
    for p in by_name.values():
        assert sum(c["pdms_lost"] for c in p["causes"].values()) == pytest.approx(p["pdms_lost"])
        assert len(p["worst"]) <= 4
        for row in p["worst"]:
            assert row["scene_id"].startswith(maps.user_map_name(cross_net))
            assert row["split"] == "train" and isinstance(row["sample_index"], int)
            assert row["main_cause"] in CAUSES and len(row["position"]) == 2
    # constant velocity drives straight through the crossing's turns: it loses more than
    # the expert
    assert by_name["constant_velocity"]["pdms"] < by_name["expert_replay"]["pdms"]
    assert "| expert_replay |" in (out / "diagnose.md").read_text()
    assert "worst samples of constant_velocity" in capsys.readouterr().out


def test_standing_before_a_red_light_far_ahead_loses_ep_to_it():
    scene = straight_road_scene(speed_mps=0.0)
    scene.traffic_lights = np.array([[75.0, 0.0, 0.0]])   # red, 25 m ahead: room to roll up
    rep = _diagnose(scene, straight_plan(0.0))
    row = rep["worst"][0]
    assert row["main_cause"] == "ep" and row["ep"]["ego_standing"]
    assert row["ep"]["light_ahead"] == {"state": "red", "distance_m": 25.0}
    assert subcause("ep", row["ep"]) == "standing, red/yellow light ahead"

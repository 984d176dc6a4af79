"""sng-eval on the hand-made suite: files written, expert on top, constant velocity lower."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from sng.eval import cli


def test_handmade_report(tmp_path: Path) -> None:
    assert cli.main(["handmade", "--out", str(tmp_path), "--gallery", "2"]) == 0
    for name in ("openloop.json", "openloop.md", "openloop_metrics.png",
                 "worst_expert_replay.png", "worst_constant_velocity.png", "worst_pdm_closed.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    summary = json.loads((tmp_path / "openloop.json").read_text())["summary"]
    expert, cv = summary["expert_replay"], summary["constant_velocity"]
    assert expert["pdms"] >= 0.95
    assert cv["pdms"] < expert["pdms"] - 0.1
    assert expert["navigation"]["success_rate"] == 1.0
    assert cv["navigation"]["wrong_branch_rate"] == 1.0   # straight on at both T junctions
    assert expert["openloop"]["l2_3s"] == 0.0
    assert "| expert_replay |" in (tmp_path / "openloop.md").read_text()


def test_openloop_shows_progress_unless_quiet(tmp_path: Path,
                                             capsys: pytest.CaptureFixture) -> None:
    planners = ["--planners", "expert_replay,constant_velocity", "--gallery", "0"]
    assert cli.main(["handmade", "--out", str(tmp_path / "a"), *planners]) == 0
    err = capsys.readouterr().err
    for name in ("expert_replay", "constant_velocity"):
        assert f"[openloop] {name}: " in err and " scenes planned in " in err, err
    assert cli.main(["handmade", "--out", str(tmp_path / "b"), "--quiet", *planners]) == 0
    assert capsys.readouterr().err == ""


def test_unknown_planner_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert cli.main(["handmade", "--out", str(tmp_path), "--planners", "nope"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err


# ---- sng-eval junctions and models-table ------------------------------------------------------

@pytest.fixture(scope="module")
def junction_data(tmp_path_factory) -> Path:
    """Two short scenes on a grid and a roundabout map (15 junction samples, one scene)."""
    from sng.world.generate import GenerateConfig, generate

    out = tmp_path_factory.mktemp("junctions") / "data"
    generate(out, GenerateConfig(scenes=2, seed=7, scenes_per_map=1, max_duration_s=20.0,
                                 vehicles=20, kinds=("grid", "roundabout"), workers=1),
             progress=False)
    return out


def test_junctions_report(junction_data: Path, tmp_path: Path) -> None:
    from test_navigation_responsiveness import export_model

    for seed in (0, 1):
        export_model(tmp_path / f"stand_in_{seed}.pt")
    out = tmp_path / "out"
    planners = ("expert_replay,constant_velocity,path_oracle,"
                f"stand=model:{tmp_path}/stand_in_*.pt,one=model:{tmp_path}/stand_in_0.pt")
    assert cli.main(["junctions", "--data", str(junction_data), "--out", str(out),
                     "--planners", planners, "--compare", "stand", "constant_velocity",
                     "--resamples", "200"]) == 0
    rep = json.loads((out / "junctions.json").read_text())
    b = rep["benchmark"]
    assert b["junction_samples"] >= 10 and b["cluster_by"] == "scene"
    assert b["data_hash"][str(junction_data)].startswith("sha256:")
    assert b["order"] == ["expert_replay", "constant_velocity", "path_oracle", "stand", "one"]
    p = rep["planners"]
    expert = p["expert_replay"]["metrics"]
    assert expert["wrong_branch_rate"]["value"] == 0.0 and expert["success_rate"]["value"] == 1.0
    assert expert["wrong_branch_rate"]["n"] == b["junction_samples"]   # it decides every one
    assert expert["l2_mean"]["value"] == 0.0
    assert p["constant_velocity"]["metrics"]["wrong_branch_rate"]["value"] > 0.3
    assert b["responsiveness_eligible"]["mirror"] >= 5
    for name, follows in (("constant_velocity", 0.0), ("expert_replay", 0.0),
                          ("path_oracle", 1.0)):
        m = p[name]["metrics"]
        assert m["responsiveness/mirror/follows"]["value"] == follows, name
        assert m["responsiveness/mirror_text/follows"]["value"] == 0.0, name
    # the stand-in reads path and text: the full mirror moves it; two files = two seeds
    stand = p["stand"]
    assert stand["seeds"] == 2 and len(stand["files"]) == 2
    assert stand["metrics"]["responsiveness/mirror/follows"]["per_seed"] == [
        p["one"]["metrics"]["responsiveness/mirror/follows"]["value"]] * 2
    assert stand["metrics"]["responsiveness/mirror/follows"]["value"] > 0.5
    comp = rep["comparisons"][0]
    assert (comp["a"], comp["b"]) == ("stand", "constant_velocity")
    assert comp["metrics"]["responsiveness/mirror/follows"]["difference"] > 0.5
    rows = json.loads((out / "junctions_samples.json").read_text())
    assert set(rows) == {"expert_replay", "constant_velocity", "path_oracle", "stand#0",
                         "stand#1", "one"}
    assert len(rows["path_oracle"]) == b["junction_samples"]
    md = (out / "junctions.md").read_text()
    assert "| stand (2 seeds) |" in md and "## Paired differences" in md
    # models-table renders the same report into a README block
    models = tmp_path / "models"
    (models / "junction_benchmark").mkdir(parents=True)
    shutil.copy(out / "junctions.json", models / "junction_benchmark")
    (models / "README.md").write_text(README)
    assert cli.main(["models-table", "--models-dir", str(models)]) == 0
    text = (models / "README.md").read_text()
    assert "| stand (2 seeds) |" in text and "| stand - constant_velocity |" in text


def test_junctions_bad_input(junction_data: Path, tmp_path: Path,
                             capsys: pytest.CaptureFixture) -> None:
    assert cli.main(["junctions", "--data", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "has no manifest.json" in capsys.readouterr().err
    assert cli.main(["junctions", "--data", str(junction_data), "--out", str(tmp_path),
                     "--compare", "a", "b", "--limit", "3"]) == 2
    assert "--compare: no planner named 'a'" in capsys.readouterr().err
    assert cli.main(["junctions", "--data", str(junction_data), "--out", str(tmp_path),
                     "--planners", "x=model:/nonexistent/*.pt"]) == 2
    assert "matches no model file" in capsys.readouterr().err


README = """# Shipped models

Prose stays.

<!-- BEGIN GENERATED models-table:files -->
old table
<!-- END GENERATED models-table:files -->

Between.

<!-- BEGIN GENERATED models-table:results -->
<!-- END GENERATED models-table:results -->
<!-- BEGIN GENERATED models-table:junction_benchmark -->
<!-- END GENERATED models-table:junction_benchmark -->
"""


def test_models_table(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from test_navigation_responsiveness import export_model

    export_model(tmp_path / "stand_in.pt")
    evaluation = {"l2_mean": 1.25, "l2_1s": 0.25, "l2_2s": 0.5, "l2_4s": 2.5,
                  "wrong_branch_rate": 0.125, "junction_samples": 8.0,
                  "navigation": {"route_adherence": 0.9, "wrong_branch_rate": 0.5,
                                 "branches_decided": 4},
                  "responsiveness": {"mirror": {"n": 3, "follows": 2 / 3, "gain": 0.25}},
                  "data_root": "/data/x", "data_hash": "sha256:" + "ab" * 32}
    (tmp_path / "stand_in.json").write_text(json.dumps({
        "name": "stand_in", "config": {"arch": "stand"}, "navigation": "path_tbt",
        "training_data_hash": "sha256:" + "cd" * 32, "training_step": 620,
        "evaluation": {"test": evaluation, "val": {**evaluation, "l2_mean": float("nan")}}}))
    (tmp_path / "README.md").write_text(README)
    assert cli.main(["models-table", "--models-dir", str(tmp_path), "--check"]) == 1
    assert "out of date" in capsys.readouterr().err
    assert cli.main(["models-table", "--models-dir", str(tmp_path)]) == 0
    text = (tmp_path / "README.md").read_text()
    assert "old table" not in text and "Prose stays." in text and "Between." in text
    assert "| `stand_in.pt` | stand | path_tbt | 0.00 M |" in text
    assert "sha256:cdcdcdcdcdcd..." in text and "| 620 |" in text
    val_row = next(line for line in text.splitlines() if line.startswith("| val |"))
    test_row = next(line for line in text.splitlines() if line.startswith("| test |"))
    assert text.index(val_row) < text.index(test_row)                 # val, then test
    assert test_row == ("| test | stand_in | 1.250 | 0.250 | 0.500 | 2.500 | 0.125 (8) | "
                        "0.500 (4) | 0.900 | 0.67 / 0.25 (3) |")
    assert val_row.startswith("| val | stand_in | - |")                # NaN -> '-'
    assert "(no junction_benchmark/junctions.json: run sng-eval junctions)" in text
    # rendering again changes nothing
    assert cli.main(["models-table", "--models-dir", str(tmp_path), "--check"]) == 0
    (tmp_path / "README.md").write_text(README.replace("models-table:files", "models-table:nope"))
    assert cli.main(["models-table", "--models-dir", str(tmp_path)]) == 2
    assert "block 'nope': unknown" in capsys.readouterr().err
    (tmp_path / "README.md").write_text("# no blocks\n")
    assert cli.main(["models-table", "--models-dir", str(tmp_path)]) == 2
    assert "no '<!-- BEGIN GENERATED" in capsys.readouterr().err

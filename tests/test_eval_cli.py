"""sng-eval on the hand-made suite: files written, expert on top, constant velocity lower."""

from __future__ import annotations

import json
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


def test_unknown_planner_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert cli.main(["handmade", "--out", str(tmp_path), "--planners", "nope"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err

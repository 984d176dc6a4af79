"""On-policy data (sng.eval.onpolicy): the expert's label of a state it did not drive itself,
and the dataset a planner's closed-loop drive becomes."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sng.eval.closed_loop import map_suite_specs
from sng.eval.onpolicy import TAG, collect
from sng.eval.planners import PdmClosedPlanner
from sng.geometry import ego_to_world, world_to_ego
from sng.world import maps
from sng.world.closed_loop import ClosedLoopWorld, slow_recovery
from sng.world.dataset import SampleDataset, decode_image, load_manifest, map_file
from sng.world.scene import SceneSpec


@pytest.fixture(scope="module")
def grid(tmp_path_factory) -> Path:
    return maps.build_map("grid", 3, tmp_path_factory.mktemp("onpolicy"))


def _moving_state(grid: Path):
    world = ClosedLoopWorld(SceneSpec(str(grid), 1, max_duration_s=60.0), render=False)
    state = world.reset()
    expert = world.expert_planner()
    while state.ego_state["vx"] < 5.0 or abs(state.ego_state["yaw_rate"]) > 0.01:
        state = world.step(expert.plan(state)).state
    return world, state


def test_a_displaced_ego_is_labelled_with_the_way_back_not_a_jump_to_the_line(grid):
    world, state = _moving_state(grid)
    try:
        plain = world.expert_planner().label(state, recover=True)
        assert plain.recovered and plain.recovery_offset is None   # on the line already
        pose = np.asarray(state.ego_pose, float)
        yaw = pose[2]
        moved = pose + np.array([-0.6 * np.sin(yaw), 0.6 * np.cos(yaw), 0.0])  # 0.6 m left
        shifted = replace(state, ego_pose=moved)
        back = world.expert_planner().label(shifted, recover=True)
        jump = world.expert_planner().label(shifted, recover=False)
    finally:
        world.close()
    assert back.recovered
    np.testing.assert_allclose(back.recovery_offset, [0.6, 0.0], atol=0.02)
    # the expert's own plan, seen from the displaced ego: the line is 0.6 m to its right
    line = world_to_ego(ego_to_world(plain.plan, pose), moved)
    np.testing.assert_allclose(jump.plan, line, atol=1e-6)       # without recover: on the line
    assert line[0, 1] < -0.5
    assert back.plan[0, 1] > -0.3                                # starts where the ego is ...
    assert abs(back.plan[-1, 1] - line[-1, 1]) < 0.3             # ... and returns to the line
    assert np.all(np.diff(back.plan[:, 1]) <= 1e-6)              # monotonically, no overshoot
    np.testing.assert_allclose(back.plan[:, 0], line[:, 0], atol=0.3)   # the expert's speed


def test_a_slow_ego_far_off_its_heading_has_no_way_back():
    assert slow_recovery(10.0, 0.3, 0.15) is not None
    assert slow_recovery(10.0, 0.0, 1.2) is None


def test_a_drive_becomes_a_dataset_of_labelled_samples_and_a_stopped_run_resumes(
        grid, tmp_path: Path):
    out = tmp_path / "onpolicy"
    specs = map_suite_specs(grid, out / "maps", seed=0, routes=1)
    manifest = collect(specs, PdmClosedPlanner(), out, progress=False)
    ds = SampleDataset(out, "train")
    assert manifest["samples"] == len(ds) > 10 and manifest["splits"]["train"]["samples"] == len(ds)
    assert manifest["config"]["recipe"] == "onpolicy" and manifest["tag_histogram"][TAG] == len(ds)
    record = json.loads((out / "routes" / "00000.json").read_text())
    assert record["replans"] >= len(ds) + 12     # 4 replans of history, 8 of object futures
    prev_t = -1.0
    for s in ds:
        assert TAG in s.tags and s.t > prev_t
        prev_t = s.t
        assert map_file(out, s.map_id).is_file()
        assert decode_image(s.image_front).shape == (256, 512, 3)
        assert s.image_front_narrow is not None
        np.testing.assert_allclose(s.ego_history[-1, :3], 0.0, atol=1e-9)
        # the history is the drive's own: 0.5 s apart at its speeds
        steps = np.linalg.norm(np.diff(s.ego_history[:, :2], axis=0), axis=1)
        assert np.all(steps <= 0.5 * np.max(np.abs(s.ego_history[:, 3])) + 0.2)
        assert np.all(np.isfinite(s.future))
        assert s.objects_future.shape == (len(s.objects), 8, 3)
    # a second run finds every route's record and drives nothing: the same manifest
    class Refuses(PdmClosedPlanner):
        def plan(self, observation):
            raise AssertionError("a recorded route was driven again")

    again = collect(specs, Refuses(), out, progress=False)
    assert again["shards"] == manifest["shards"] and load_manifest(out) == again


def test_the_command_drives_one_planner_and_names_a_bad_choice(grid, tmp_path: Path,
                                                                capsys) -> None:
    from sng.eval.cli import main

    out = tmp_path / "cli"
    assert main(["onpolicy", "--planner", "pdm_closed,constant_velocity", "--map", str(grid),
                 "--out", str(out)]) == 2
    assert "--planner: one planner" in capsys.readouterr().err
    assert main(["onpolicy", "--planner", "pdm_closed", "--map", str(grid), "--routes", "0",
                 "--out", str(out)]) == 2
    assert "--routes" in capsys.readouterr().err
    assert main(["onpolicy", "--planner", "pdm_closed", "--map", str(grid), "--routes", "1",
                 "--quiet", "--out", str(out)]) == 0
    assert "samples from 1 routes" in capsys.readouterr().out
    assert load_manifest(out)["config"]["planner"] == "pdm_closed"

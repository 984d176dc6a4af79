"""The TorchScript adapter: a scripted stand-in with the shared model interface and extra files
is driven through TorchScriptPlanner; inputs reach the model with the contract's shapes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from model_stand_in import export_stand_in

from sng import features
from sng.eval.handmade import straight_road_scene
from sng.eval.model_planner import TorchScriptPlanner
from sng.eval.planners import Observation


class StandIn(torch.nn.Module):
    """x = vx * t; y = last valid path point's y * t / 4; yaw = number of real TBT tokens."""

    def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                ego: torch.Tensor) -> torch.Tensor:
        t = torch.arange(1, 9, dtype=torch.float32) * 0.5
        x = ego[:, 0:1] * t[None]
        y = path[:, -1, 1:2] * t[None] / 4.0
        yaw = tbt_mask.sum(dim=1, keepdim=True).float() * torch.ones_like(t)[None] \
            + 0.0 * image.mean() + 0.0 * command.float().sum() + 0.0 * path_mask.sum() \
            + 0.0 * tbt_ids.float().sum()
        return torch.stack([x, y, yaw], dim=-1)


def export(path: Path) -> None:
    export_stand_in(path, StandIn(), {"In": [4]})


def test_torchscript_planner(tmp_path: Path) -> None:
    path = tmp_path / "stand_in.pt"
    export(path)
    planner = TorchScriptPlanner(path, smooth=False)   # the stand-in's yaw carries the text
    assert planner.name == "model_raw:stand_in" and planner.needs_image
    scene = straight_road_scene("model", speed_mps=7.0)
    images = {"front": np.full((48, 64, 3), 128, np.uint8)}
    obs = Observation.from_scene(scene, images=images)
    plan = planner.plan(obs)
    assert plan.shape == (8, 3)
    np.testing.assert_allclose(plan[:, 0], 7.0 * 0.5 * np.arange(1, 9), rtol=1e-6)
    np.testing.assert_allclose(plan[:, 1], 0.0, atol=1e-6)   # straight route: path y = 0
    assert plan[0, 2] >= 3                                  # bos + some words + eos
    with pytest.raises(ValueError, match="no front image"):
        planner.plan(Observation.from_scene(scene))
    # by default the plan is smoothed as the node smooths it: here x = 7 t is kept, the
    # headings come from the fitted velocity (straight ahead), not the stand-in's yaw
    smoothed = TorchScriptPlanner(path).plan(obs)
    np.testing.assert_allclose(smoothed, features.smooth_plan(plan, scene.ego_state)[0])
    np.testing.assert_allclose(smoothed[:, :2], plan[:, :2], atol=1e-6)
    np.testing.assert_allclose(smoothed[:, 2], 0.0, atol=1e-6)


def test_smooth_plan_contract() -> None:
    t = 0.5 * np.arange(1, 9)
    jitter = 0.1 * (-1.0) ** np.arange(8)
    plan = np.stack([8.0 * t, jitter, 0.05 * (-1.0) ** np.arange(8)], axis=1)
    out, smoothed = features.smooth_plan(plan, np.array([8.0, 0.0, 0.0, 0.0]))
    assert smoothed and out.shape == (8, 3)
    assert np.sqrt(np.mean(out[:, 1] ** 2)) < 0.5 * np.sqrt(np.mean(jitter ** 2))   # rms
    kinked = plan.copy()
    kinked[3, 1] = 3.0
    out, smoothed = features.smooth_plan(kinked, np.array([8.0, 0.0]))
    assert not smoothed and np.array_equal(out, kinked)    # kept as the model wrote it
    bad = plan.copy()
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match="pose 2 value 0 is not finite"):
        features.smooth_plan(bad, np.array([8.0, 0.0]))
    with pytest.raises(ValueError, match="expected vx, vy"):
        features.smooth_plan(plan, np.array([8.0]))
    with pytest.raises(ValueError, match=r"plan: expected an \(n, 3\) array"):
        features.smooth_plan(plan[:, :2], np.array([8.0, 0.0]))


def test_missing_file_and_extra_files(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="does not exist"):
        TorchScriptPlanner(tmp_path / "none.pt")
    bare = tmp_path / "bare.pt"
    torch.jit.save(torch.jit.script(StandIn()), str(bare))
    with pytest.raises(ValueError, match="metadata.json is missing"):
        TorchScriptPlanner(bare)


def test_torchscript_planner_counterfactual(tmp_path: Path) -> None:
    """The planner feeds the counterfactual navigation: the stand-in's y follows the path's last
    point, so mirroring the path flips the plan's side; the text-only mirror leaves it."""
    from sng.eval.handmade import t_junction_scene

    path = tmp_path / "stand_in.pt"
    export(path)
    planner = TorchScriptPlanner(path, smooth=False)
    obs = Observation.from_scene(t_junction_scene(route_turns_left=True, speed_mps=6.0),
                                 images={"front": np.zeros((48, 64, 3), np.uint8)})
    base = planner.plan(obs)
    assert base[-1, 1] > 1.0                                 # the route turns left
    np.testing.assert_allclose(planner.plan(obs, counterfactual="mirror")[:, 1], -base[:, 1])
    np.testing.assert_allclose(planner.plan(obs, counterfactual="mirror_text")[:, 1], base[:, 1])
    f = planner.inputs(obs, counterfactual="swap_command")
    assert f["command"] != planner.inputs(obs)["command"]


def test_planner_specs_model_and_model_raw(tmp_path: Path) -> None:
    from sng.eval.cli import make_planners

    path = tmp_path / "stand_in.pt"
    export(path)
    smoothed, raw = make_planners(f"model:{path},model_raw:{path}")
    assert (smoothed.name, smoothed.smooth) == ("model:stand_in", True)
    assert (raw.name, raw.smooth) == ("model_raw:stand_in", False)

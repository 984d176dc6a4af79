"""Navigation responsiveness on hand-built plans with known answers, the counterfactual edits,
the path oracle, and the model adapter's edited inputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from model_stand_in import export_stand_in

from sng.enums import Command
from sng.eval.counterfactual import (
    FACTUAL,
    NavigationEdit,
    edit_command,
    edit_path,
    edit_text,
    mirror_text,
    navigation_planner,
)
from sng.eval.handmade import straight_plan, straight_road_scene, t_junction_scene
from sng.eval.model_planner import TorchScriptPlanner
from sng.eval.path_oracle import PathOracle, polyline_poses
from sng.eval.planners import ConstantVelocity, ExpertReplay, Observation, PdmClosedPlanner
from sng.eval.responsiveness import (
    VARIANT_NAMES,
    VARIANTS,
    NavigationReference,
    ResponsivenessConfig,
    aggregate_responsiveness,
    navigation_reference,
    response,
    sample_responsiveness,
)


def lateral_plan(y4: float) -> np.ndarray:
    """A plan that drifts linearly to y4 at 4 s."""
    plan = straight_plan(6.0)
    plan[:, 1] = y4 * np.arange(1, 9) / 8
    return plan


# ---- the metric on hand-built plans --------------------------------------------------------

@pytest.mark.parametrize("y_f,y_cf,change,follows,gain", [
    (5.0, -5.0, -10.0, True, 1.0),     # mirrors perfectly
    (5.0, 5.0, -10.0, False, 0.0),     # ignores the navigation
    (5.0, -0.5, -10.0, True, 0.55),    # changes side, moves 5.5 m: follows with gain 0.55
    (0.3, -0.3, -10.0, False, 0.06),   # changes side but moves < 1 m
    (5.0, 2.0, -10.0, False, 0.3),     # moves the right way, stays on the old side
    (-5.0, 5.0, -10.0, False, -1.0),   # mirrors the wrong way round
    (-4.0, 4.0, 8.0, True, 1.0),       # a right turn mirrored to the left
])
def test_response_known_answers(y_f, y_cf, change, follows, gain) -> None:
    got_follows, got_gain = response(lateral_plan(y_f), lateral_plan(y_cf), change)
    assert got_follows is follows
    assert got_gain == pytest.approx(gain)


def test_response_rejects_a_zero_change() -> None:
    with pytest.raises(ValueError, match="change_m must be finite and non-zero"):
        response(lateral_plan(1.0), lateral_plan(-1.0), 0.0)


class MirrorPlanner:
    """Hand-built: plans the navigation's lateral offset at 4 s on the side its inputs say
    (path, text or command: each read alone or together), like a perfect follower."""

    name = "mirror_planner"
    privileged = False
    takes_navigation_edits = True

    def __init__(self, reference: NavigationReference, reads: set[str]) -> None:
        self.reference, self.reads = reference, reads

    def plan(self, observation, edit=FACTUAL):
        sides = []
        if "path" in self.reads and edit.drop != "path":
            sides.append(-1.0 if edit.mirrors_path else 1.0)
        if "text" in self.reads and edit.drop != "text":
            sides.append(-1.0 if edit.mirrors_text else 1.0)
        if "command" in self.reads:
            sides.append(-1.0 if edit.swaps_command else 1.0)
        side = float(np.sign(np.sum(sides))) if sides else 0.0
        return lateral_plan(side * self.reference.nav_lateral_m)


def test_perfect_follower_scores_one_and_ignorer_zero() -> None:
    scene = t_junction_scene(True, 6.0, with_expert=True)
    ref = navigation_reference(scene)
    assert ref.command == Command.LEFT and "turn left" in ref.text
    assert ref.nav_lateral_m > 5.0 and ref.expert_lateral_m > 5.0
    obs = Observation.from_scene(scene)
    # reads path and text: every path / text variant follows with gain 1
    both = sample_responsiveness(MirrorPlanner(ref, {"path", "text"}), obs, ref)
    for v in ("mirror", "mirror_path", "mirror_text", "text_alone", "path_alone"):
        assert both[v]["eligible"], v
    assert both["mirror"] == {"eligible": True, "follows": True, "gain": 1.0}
    assert both["text_alone"]["follows"] and both["text_alone"]["gain"] == pytest.approx(1.0)
    assert both["path_alone"]["follows"] and both["path_alone"]["gain"] == pytest.approx(1.0)
    # one of two inputs mirrored: the sides cancel, the plan goes straight: not followed
    assert not both["mirror_path"]["follows"]
    assert both["mirror_path"]["gain"] == pytest.approx(0.5)
    assert both["swap_command"]["gain"] == 0.0        # it does not read the command
    # reads only the command: the swap follows with gain y_nav / y_exp
    cmd = sample_responsiveness(MirrorPlanner(ref, {"command"}), obs, ref)
    assert cmd["swap_command"]["follows"]
    assert cmd["swap_command"]["gain"] == pytest.approx(ref.nav_lateral_m / ref.expert_lateral_m)
    assert not cmd["mirror_path"]["follows"] and cmd["mirror_path"]["gain"] == 0.0
    # ignores navigation: 0 / 0 everywhere
    for planner in (ConstantVelocity(), ExpertReplay()):
        rows = sample_responsiveness(navigation_planner(planner),
                                     Observation.from_scene(scene, privileged=True), ref)
        agg = aggregate_responsiveness([rows])
        assert all(agg[v] == {"n": 1, "follows": 0.0, "gain": 0.0} for v in VARIANT_NAMES)


def test_eligibility() -> None:
    cfg = ResponsivenessConfig()
    by_name = {v.name: v for v in VARIANTS}
    straight = straight_road_scene("straight")
    ref = navigation_reference(straight)
    assert abs(ref.nav_lateral_m) < 0.1
    assert not any(ref.eligible(v, cfg) for v in VARIANTS)
    turn = navigation_reference(t_junction_scene(True, 6.0, with_expert=True))
    assert all(turn.eligible(v, cfg) for v in VARIANTS)
    # a text without left / right cannot be mirrored; path variants stay eligible
    no_side = NavigationReference(8.0, 8.0, Command.LEFT, "In 20 m, enter the roundabout.")
    assert not no_side.eligible(by_name["mirror_text"], cfg)
    assert not no_side.eligible(by_name["text_alone"], cfg)
    assert no_side.eligible(by_name["mirror_path"], cfg)
    # the swap needs a left / right command on the expert's side
    for command, ok in ((Command.LEFT, True), (Command.RIGHT, False), (Command.FORWARD, False)):
        r = NavigationReference(8.0, 8.0, command, "turn left")
        assert r.eligible(by_name["swap_command"], cfg) is ok
    assert not NavigationReference(8.0, 1.0, Command.LEFT, "x").eligible(
        by_name["swap_command"], cfg)
    with pytest.raises(ValueError, match="needs the expert future"):
        s = straight_road_scene("no_expert")
        s.expert = None
        navigation_reference(s)


def test_aggregate_with_no_eligible_sample() -> None:
    ref = navigation_reference(straight_road_scene("straight"))
    rows = sample_responsiveness(navigation_planner(ConstantVelocity()),
                                 Observation.from_scene(straight_road_scene("straight")), ref)
    agg = aggregate_responsiveness([rows])
    assert agg["mirror"]["n"] == 0 and np.isnan(agg["mirror"]["follows"])


# ---- edits ---------------------------------------------------------------------------------

@pytest.mark.parametrize("text,mirrored", [
    ("In 40 m (3 s), turn left.", "In 40 m (3 s), turn right."),
    ("In 40 m, turn right, then keep left.", "In 40 m, turn left, then keep right."),
    ("Enter the left turn lane, then turn Left", "Enter the right turn lane, then turn Right"),
    ("In 20 m, enter the roundabout, take the third exit.",
     "In 20 m, enter the roundabout, take the third exit."),
    ("leftover rightward", "leftover rightward"),     # whole words only
    ("", ""),
])
def test_mirror_text(text, mirrored) -> None:
    assert mirror_text(text) == mirrored
    assert mirror_text(mirrored) == text


def test_edits_of_path_text_command() -> None:
    path = np.array([[10.0, 1.0], [20.0, 4.0], [30.0, 9.0], [30.0, 9.0]])
    mask = np.array([1.0, 1.0, 1.0, 0.0])
    p, m = edit_path(path, mask, NavigationEdit("mirror_path"))
    np.testing.assert_array_equal(p[:, 1], -path[:, 1])
    np.testing.assert_array_equal(m, mask)
    assert path[0, 1] == 1.0                                    # input untouched
    p, m = edit_path(path, mask, NavigationEdit("mirror_text"))
    np.testing.assert_array_equal(p, path)
    p, m = edit_path(path, mask, NavigationEdit("mirror", drop="path"))
    assert not p.any() and not m.any()
    with pytest.raises(ValueError, match="do not match"):
        edit_path(path, mask[:3], FACTUAL)
    assert edit_text("turn left", NavigationEdit("mirror")) == "turn right"
    assert edit_text("turn left", NavigationEdit("mirror_path")) == "turn left"
    assert edit_text("turn left", NavigationEdit("mirror", drop="text")) == ""
    assert edit_command(Command.LEFT, NavigationEdit("swap_command")) == Command.RIGHT
    assert edit_command(Command.RIGHT, NavigationEdit("mirror")) == Command.LEFT
    assert edit_command(Command.FORWARD, NavigationEdit("mirror")) == Command.FORWARD
    assert edit_command(Command.LEFT, NavigationEdit("mirror_text")) == Command.LEFT
    with pytest.raises(ValueError, match="counterfactual: unknown 'flip'"):
        NavigationEdit("flip")
    with pytest.raises(ValueError, match="drop: unknown 'all'"):
        NavigationEdit(drop="all")


# ---- planners -------------------------------------------------------------------------------

def test_path_oracle_follows_its_path_only() -> None:
    for left in (True, False):
        scene = t_junction_scene(left, 6.0, with_expert=True)
        obs = Observation.from_scene(scene, privileged=True)
        oracle = PathOracle()
        plan = oracle.plan(obs)
        assert np.abs(plan[-1, 1] - scene.expert[-1, 1]) < 1.5      # 4 x 10 m chords
        rows = sample_responsiveness(oracle, obs, navigation_reference(scene))
        for v in ("mirror", "mirror_path", "path_alone"):
            assert rows[v]["follows"] and 0.9 < rows[v]["gain"] < 1.2, (left, v, rows[v])
        for v in ("mirror_text", "swap_command", "text_alone"):
            assert not rows[v]["follows"] and rows[v]["gain"] == 0.0, (left, v)
    straight = oracle.plan(obs, NavigationEdit(drop="path"))
    np.testing.assert_allclose(straight[:, 1:], 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="needs Observation.expert"):
        oracle.plan(Observation.from_scene(scene))


def test_polyline_poses_extends_past_the_end() -> None:
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 0.0], [10.0, 10.0]])   # repeated point
    poses = polyline_poses(line, np.array([5.0, 15.0, 25.0]))
    np.testing.assert_allclose(poses, [[5, 0, 0], [10, 5, np.pi / 2], [10, 15, np.pi / 2]],
                               atol=1e-12)
    with pytest.raises(ValueError, match="two distinct points"):
        polyline_poses(np.zeros((3, 2)), np.array([1.0]))


def test_planners_without_a_counterfactual() -> None:
    assert navigation_planner(PdmClosedPlanner()) is None
    oracle = PathOracle()
    assert navigation_planner(oracle) is oracle


class StandIn(torch.nn.Module):
    """y at 4 s = last valid path point's y + 3 m if the text has 'left' (id 5) and - 3 m if
    'right' (id 6) + 1 m x (command - 1); x = vx t."""

    def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                ego: torch.Tensor) -> torch.Tensor:
        t = torch.arange(1, 9, dtype=torch.float32) * 0.5
        y_path = (path[:, -1, 1] * path_mask[:, -1]).unsqueeze(1)
        words = 3.0 * ((tbt_ids == 5).float().sum(1) - (tbt_ids == 6).float().sum(1))
        y = (y_path + words.unsqueeze(1) + (1.0 - command.float()).unsqueeze(1)) * t[None] / 4
        x = ego[:, 0:1] * t[None] + 0.0 * image.mean() + 0.0 * tbt_mask.float().sum()
        return torch.stack([x, y, torch.zeros_like(x)], dim=-1)


def export_model(path: Path) -> None:
    export_stand_in(path, StandIn(), {"turn": [4], "left": [5], "right": [6]})


def test_model_inputs_are_edited(tmp_path: Path) -> None:
    export_model(tmp_path / "m.pt")
    base = TorchScriptPlanner(tmp_path / "m.pt", smooth=False)   # the raw stand-in output
    planner = navigation_planner(base)
    scene = t_junction_scene(True, 6.0, with_expert=True)
    obs = Observation.from_scene(scene, images={"front": np.full((48, 64, 3), 128, np.uint8)})
    y = {e: planner.plan(obs, e)[-1, 1] for e in (
        FACTUAL, NavigationEdit("mirror_path"), NavigationEdit("mirror_text"),
        NavigationEdit("swap_command"), NavigationEdit("mirror"), NavigationEdit(drop="path"),
        NavigationEdit(drop="text"))}
    path_y = base.plan(obs)[-1, 1] - 3.0 - 1.0              # factual: left text, left command
    assert y[FACTUAL] == pytest.approx(base.plan(obs)[-1, 1])
    assert y[NavigationEdit("mirror_path")] == pytest.approx(-path_y + 4.0, abs=1e-5)
    assert y[NavigationEdit("mirror_text")] == pytest.approx(path_y - 3.0 + 1.0, abs=1e-5)
    assert y[NavigationEdit("swap_command")] == pytest.approx(path_y + 3.0 - 1.0, abs=1e-5)
    assert y[NavigationEdit("mirror")] == pytest.approx(-y[FACTUAL], abs=1e-5)
    assert y[NavigationEdit(drop="path")] == pytest.approx(4.0, abs=1e-5)
    assert y[NavigationEdit(drop="text")] == pytest.approx(path_y + 1.0, abs=1e-5)
    # the planner itself is unchanged afterwards, and the batched plans are the same
    assert base.plan(obs)[-1, 1] == pytest.approx(y[FACTUAL])
    batch = planner.plan_edits(obs, list(y))
    for e, v in y.items():
        assert batch[e][-1, 1] == pytest.approx(v, abs=1e-5), e
    rows = sample_responsiveness(planner, obs, navigation_reference(scene))
    assert rows["mirror"]["follows"] and rows["mirror_path"]["follows"]

"""Staged closed-loop events (sng.world.scenarios): the expert passes a broken-down car and
stops behind a hard-braking lead; constant velocity fails those routes."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sng.eval.closed_loop import (
    SUITES,
    RouteSpec,
    WorldExpert,
    run_route,
    time_budget_s,
)
from sng.eval.closed_loop_metrics import route_families
from sng.eval.planners import ConstantVelocity, PdmClosedPlanner
from sng.world.expert import LaneShift
from sng.world.scenarios import SCENARIOS, make_scenario


@pytest.fixture(scope="module")
def maps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("maps")


@pytest.mark.parametrize("spec", [s for s in SUITES["default"] if s.scenario == "overtaking"][:1]
                         + [s for s in SUITES["default"] if s.scenario == "emergency_brake"][:1],
                         ids=lambda s: s.name)
def test_expert_handles_the_event_and_constant_velocity_fails(spec: RouteSpec,
                                                             maps: Path) -> None:
    expert = run_route(spec, WorldExpert(), maps)
    assert spec.scenario in expert.families
    assert expert.scenario_happened is True, f"{spec.name}: the staged event did not happen"
    assert expert.success, (expert.completion, expert.infractions)
    assert expert.collisions_not_at_fault == 0
    cv = run_route(spec, ConstantVelocity(), maps)
    assert not cv.success and cv.driving_score < 0.5 * expert.driving_score


def test_a_lane_keeping_planner_stays_behind_the_obstruction(maps: Path) -> None:
    # PDM-Closed keeps to the route's lane: it stops behind the broken-down car, never passes it
    spec = next(s for s in SUITES["default"] if s.scenario == "overtaking")
    spec = RouteSpec(**{**spec.__dict__, "max_duration_s": 60.0})
    result = run_route(spec, PdmClosedPlanner(), maps)
    assert result.scenario_happened is False and not result.success
    assert 0.3 < result.completion < 0.6   # it drove up to the car (s ~ 150 m) and stopped
    assert result.infractions["collision_vehicle"] == 0, result.infractions


def test_the_same_seed_stages_the_same_event(maps: Path) -> None:
    spec = next(s for s in SUITES["default"] if s.scenario == "emergency_brake")
    spec = RouteSpec(**{**spec.__dict__, "max_duration_s": 20.0})
    a = run_route(spec, WorldExpert(), maps)
    b = run_route(spec, WorldExpert(), maps)
    assert len(a.trajectory) > 150 and a.trajectory == b.trajectory
    assert a.scenario_happened is b.scenario_happened is True


def test_every_family_has_a_default_route() -> None:
    staged = {s.scenario for s in SUITES["default"] if s.scenario}
    assert staged == set(SCENARIOS)


@pytest.mark.parametrize("name", ["", "overtake", "EMERGENCY_BRAKE", "nan"])
def test_unknown_scenario_is_rejected_naming_it(name: str) -> None:
    with pytest.raises(ValueError, match="scenario"):
        make_scenario(name)


class _Plan:
    def __init__(self, merges=(), lane_changes=(), maneuvers=()):
        import numpy as np

        self.merges, self.lane_changes = list(merges), list(lane_changes)
        self.maneuvers = np.asarray(maneuvers, float).reshape(-1, 4)
        self.stop_lines = []


@pytest.mark.parametrize("plan, scenario, expected", [
    (_Plan(), None, []),                                         # empty plan
    (_Plan(), "overtaking", ["overtaking"]),                     # staged only
    (_Plan(lane_changes=[(10.0, 45.0)]), None, ["merging"]),     # a lane change is merging
    (_Plan(maneuvers=[[50.0, 3, 1, 0], [90.0, 3, 1, 0]]), "emergency_brake",
     ["emergency_brake", "give_way"]),                           # duplicate left turns
    (_Plan(), "unknown", []),
])
def test_route_families(plan, scenario, expected) -> None:
    assert route_families(plan, scenario) == expected


@pytest.mark.parametrize("s, expected", [
    (0.0, 0.0), (10.0, 0.0), (15.0, 1.6), (20.0, 3.2), (25.0, 3.2), (32.0, 1.6), (39.0, 0.0),
    (100.0, 0.0),
])
def test_lane_shift_offsets(s: float, expected: float) -> None:
    shift = LaneShift(10.0, 20.0, 25.0, 39.0, 3.2)
    assert shift.offset(s)[0] == pytest.approx(expected, abs=1e-9)


def test_lane_shift_nan_is_no_offset() -> None:
    off, slope = LaneShift(10.0, 20.0, 25.0, 39.0, 3.2).offset(math.nan)
    assert off == 0.0 and slope == 0.0


@pytest.mark.parametrize("length, expected", [(0.0, 30.0), (100.0, 70.0), (1000.0, 300.0)])
def test_time_budget_scales_with_the_route(length: float, expected: float) -> None:
    assert time_budget_s(RouteSpec("r", "grid", 0, 1), length) == pytest.approx(expected)


@pytest.mark.parametrize("bad", [math.nan, -1.0, math.inf])
def test_time_budget_rejects_bad_lengths(bad: float) -> None:
    with pytest.raises(ValueError, match="route_length_m"):
        time_budget_s(RouteSpec("r", "grid", 0, 1), bad)

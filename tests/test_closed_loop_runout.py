"""Closed-loop evaluation with the world's run-out: route length, completion and time budget are
the route's up to its goal, and the same seed still gives the same scores."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import pytest

from sng.eval.closed_loop import SUITES, RouteSpec, WorldExpert, run_route, time_budget_s


@pytest.fixture(scope="module")
def maps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("maps")


def _reset(spec: RouteSpec, maps: Path, runout_m: float | None = None):
    """The world of a route after reset (closed again: libsumo runs one simulation a process)."""
    from sng.world.closed_loop import ClosedLoopWorld
    from sng.world.maps import build_map
    from sng.world.scene import SceneSpec

    d = maps / f"{spec.map_kind}{spec.map_seed}"
    net = sorted(d.glob("*.net.xml"))
    path = net[0] if net else build_map(spec.map_kind, spec.map_seed, d)
    kw = {} if runout_m is None else {"runout_m": runout_m}
    world = ClosedLoopWorld(SceneSpec(str(path), seed=spec.seed, vehicles=spec.vehicles,
                                      max_duration_s=spec.max_duration_s,
                                      min_route_m=spec.min_route_m,
                                      max_route_m=spec.max_route_m, scenario=spec.scenario),
                            render=False, **kw)
    with world:
        world.reset()
    return world


def test_expert_scores_are_reproducible_and_measured_to_the_goal(maps: Path) -> None:
    spec = SUITES["smoke"][0]
    spec = RouteSpec(**{**asdict(spec), "seed": spec.seed + 1000 * 0})  # as --seed 0
    a = run_route(spec, WorldExpert(), maps)
    b = run_route(spec, WorldExpert(), maps)
    assert a.as_dict() == {**b.as_dict(), "world_wall_s": a.world_wall_s,
                           "planner_wall_s": a.planner_wall_s}
    # the route's length, not the run-out's: the same as the world without a run-out
    world, plain = _reset(spec, maps), _reset(spec, maps, runout_m=0.0)
    assert world.plan.length > world.route_end_s + 50.0, "this route has a run-out"
    assert a.route_length_m == pytest.approx(plain.plan.length, abs=1.0)
    assert a.route_length_m == pytest.approx(world.route_end_s)
    assert time_budget_s(spec, a.route_length_m) == pytest.approx(
        time_budget_s(spec, plain.plan.length), abs=0.5)
    assert a.completion == 1.0 and a.success, (a.completion, a.infractions)


def test_families_come_from_the_route_not_the_runout(maps: Path) -> None:
    from sng.eval.closed_loop_metrics import route_families

    runout_lights = 0
    for spec in SUITES["smoke"]:
        world, plain = _reset(spec, maps), _reset(spec, maps, runout_m=0.0)
        assert route_families(world.route, spec.scenario) == route_families(
            plain.plan, spec.scenario), spec.name
        assert len(world.route.stop_lines) == len(plain.plan.stop_lines)
        runout_lights += len(world.plan.stop_lines) - len(world.route.stop_lines)
    assert runout_lights > 0, "a run-out past a signalised junction (else nothing is tested)"

"""Closed loop in the SUMO world on the smoke suite: same seed, same score; expert on top."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("sng.world.closed_loop", reason="the world's closed loop has not landed")

from sng.eval.closed_loop import SUITES, WorldExpert, run_route
from sng.eval.closed_loop_metrics import aggregate_closed_loop
from sng.eval.planners import ConstantVelocity


@pytest.fixture(scope="module")
def maps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("maps")


def test_same_seed_same_score_and_expert_beats_constant_velocity(maps: Path) -> None:
    spec = SUITES["smoke"][0]
    first = run_route(spec, ConstantVelocity(), maps)
    again = run_route(spec, ConstantVelocity(), maps)
    assert first.driving_score == again.driving_score
    assert first.infractions == again.infractions
    assert first.trajectory == again.trajectory
    expert = run_route(spec, WorldExpert(), maps)
    assert expert.driving_score >= 0.9, expert.infractions
    assert expert.driving_score > first.driving_score
    # issue 5: the ego's motion is continuous across replans (the expert plans from the ego's
    # true arc length, speed and acceleration); before, 0.45 of the driven 2 s segments and
    # 0.17 of the replans passed comfort on this route, from replanning steps in lon. jerk
    assert expert.comfortness is not None and expert.comfortness >= 0.85, expert.comfortness
    agg = aggregate_closed_loop([expert], 1)
    assert agg["realtime_factor"] is None or agg["realtime_factor"] > 0
    # every replan PDM-scored as a NAVSIM log sample (sng.eval.replans)
    assert expert.plans_scored >= 10 and expert.pdm is not None
    assert 0.0 <= expert.pdm["pdms"] <= 1.0 and expert.pdm["nc"] == 1.0, expert.pdm
    assert expert.pdm["dac"] == 1.0 and first.plans_scored > 0
    assert expert.pdm["c"] >= 0.6, expert.pdm
    assert set(first.pdm) == set(expert.pdm) == {"pdms", "nc", "dac", "ttc", "ep", "c"}
    assert agg["plans_scored"] == expert.plans_scored
    assert agg["pdms"] == pytest.approx(100.0 * expert.pdm["pdms"])


def test_suite_replans_are_the_replans_run_route_scores(maps: Path) -> None:
    """The replans `suite_replans` hands to analyses are those `run_route` scores itself."""
    from sng.eval.closed_loop import suite_replans
    from sng.eval.replans import score_replans

    spec = SUITES["smoke"][0]
    kept: list = []
    scored = run_route(spec, ConstantVelocity(), maps, replans_out=kept)
    assert len(kept) == scored.plans_scored > 0
    again = score_replans([sc for sc, _ in kept], [p for _, p in kept])
    assert again["pdm"] == scored.pdm
    routes = suite_replans("smoke", ConstantVelocity(), maps)
    assert list(routes) == [s.name for s in SUITES["smoke"]]
    scenes, plans = routes[spec.name]
    assert [sc.scene_id for sc in scenes] == [sc.scene_id for sc, _ in kept]
    assert all((p == q).all() for p, (_, q) in zip(plans, kept))
    with pytest.raises(ValueError, match="unknown suite"):
        suite_replans("no-such-suite", ConstantVelocity(), maps)

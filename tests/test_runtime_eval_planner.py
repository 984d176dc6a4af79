"""The C++ planner scored by the evaluation like any Python planner (sng.eval planner protocol)."""

from __future__ import annotations

import numpy as np
from runtime_helpers import save_reference_model
from sng.eval.evaluate import evaluate_open_loop
from sng.eval.handmade import handmade_suite
from sng.eval.planners import Observation, Planner
from sng.runtime.eval_planner import CppPlanner


def test_cpp_planner_runs_the_open_loop_suite(tmp_path, lcm_url):
    model = save_reference_model(tmp_path / "path_follower.pt")
    scenes = handmade_suite()
    with CppPlanner(model, url=lcm_url, num_threads=1) as planner:
        assert isinstance(planner, Planner)
        plan = planner.plan(Observation.from_scene(scenes[0]))
        assert plan.shape == (8, 3) and np.all(np.isfinite(plan))
        (report,) = evaluate_open_loop(scenes, [planner])
        assert planner.invalid == 0
    assert report.name == "sng_planner_cpp"
    assert len(report.plans) == len(scenes)
    pdms = [row["pdms"] for row in report.per_scene]
    assert all(0.0 <= p <= 1.0 for p in pdms)
    # the path follower drives along the route: it makes progress in scenes with a moving ego
    moving = [i for i, sc in enumerate(scenes) if sc.speed_mps > 1.0]
    assert moving and all(report.plans[i][-1, 0] > 1.0 for i in moving)


def test_cpp_planner_drives_the_sumo_closed_loop_world(tmp_path, lcm_url):
    """The world renders and publishes over LCM through CppPlanner; the C++ node plans; the
    evaluation's run_route drives the SUMO world with its trajectories and scores the route."""
    from sng.eval.closed_loop import SUITES, run_route

    model = save_reference_model(tmp_path / "path_follower.pt")
    spec = SUITES["smoke"][0]
    with CppPlanner(model, url=lcm_url, num_threads=1) as planner:
        result = run_route(spec, planner, tmp_path / "maps")
        assert planner.invalid == 0
    assert result.planner == "sng_planner_cpp"
    assert result.completion > 0.5, result
    assert result.infractions["collision_vehicle"] == 0, result.infractions
    assert 0.0 < result.driving_score <= 1.0

"""The C++ planner scored by the evaluation like any Python planner (sng.eval planner protocol)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from runtime_helpers import save_reference_model

import sng
from sng.eval.evaluate import evaluate_open_loop
from sng.eval.handmade import handmade_suite
from sng.eval.planners import Observation, Planner
from sng.runtime.eval_planner import CppPlanner
from sng.runtime.input_noise import InputNoise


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
    # the guard off: the path follower keeps its speed (max(vx, 0) * t), so any slow-down by the
    # guard's IDM would stay for the rest of the route; the guard's own scenarios are in
    # test_runtime_guard.py
    with CppPlanner(model, url=lcm_url, num_threads=1, guard=False) as planner:
        result = run_route(spec, planner, tmp_path / "maps")
        assert planner.invalid == 0
    assert result.planner == "sng_planner_cpp"
    # who drove each replan of the route: the model, or braking where its plan would collide
    assert result.planner_stats is not None and result.planner_stats["none"] == 0
    assert result.planner_stats["guard"] == 0 and result.planner_stats["model"] > 0
    assert sum(result.planner_stats.values()) == sum(planner.driver_counts.values()) > 0
    assert result.completion > 0.5, result
    assert result.infractions["collision_vehicle"] == 0, result.infractions
    assert 0.0 < result.driving_score <= 1.0


def _observation(scene, t: float) -> Observation:
    # the simulated time of a closed-loop step
    return Observation.from_scene(scene, t_s=t)


def test_cpp_planner_counts_who_drove_per_route(tmp_path, lcm_url):
    model = save_reference_model(tmp_path / "path_follower.pt")
    scene = handmade_suite()[0]
    with CppPlanner(model, url=lcm_url, guard=False, name="model_alone") as planner:
        planner.bind_world(SimpleNamespace(spec=SimpleNamespace(seed=1)))
        for k in range(3):
            planner.plan(_observation(scene, 0.5 * k))
        first = planner.route_stats()
        planner.bind_world(SimpleNamespace(spec=SimpleNamespace(seed=2)))
        planner.plan(_observation(scene, 0.0))  # a new route starts at t = 0 again
        second = planner.route_stats()
    assert sum(first.values()) == 3 and first["skipped"] == 0
    assert sum(second.values()) == 1
    assert sum(planner.driver_counts.values()) == 4
    assert planner.name == "model_alone" and planner.guard is False


def test_cpp_planner_counts_why_the_model_did_not_drive_per_route(tmp_path, lcm_url):
    """An ego 30 m beside the route: the node marks the plan invalid (off route); the count
    says why, per route and in all; plans the model drove count no reason."""
    import dataclasses

    model = save_reference_model(tmp_path / "path_follower.pt")
    scene = handmade_suite()[0]
    pose = np.asarray(scene.ego_pose, float)
    left = np.array([-np.sin(pose[2]), np.cos(pose[2])])
    off = dataclasses.replace(scene, ego_pose=np.r_[pose[:2] + 30.0 * left, pose[2]])
    with CppPlanner(model, url=lcm_url, guard=True) as planner:
        planner.bind_world(SimpleNamespace(spec=SimpleNamespace(seed=1)))
        planner.plan(_observation(scene, 0.0))
        planner.plan(_observation(off, 0.5))
        planner.plan(_observation(off, 1.0))
        assert planner.route_stats()["none"] == 2
        assert planner.route_reasons() == {"none: ego is off the route": 2}
        planner.bind_world(SimpleNamespace(spec=SimpleNamespace(seed=2)))
        assert planner.route_reasons() == {}
        planner.plan(_observation(off, 0.0))
    assert planner.reason_counts == {"none: ego is off the route": 3}


def test_cpp_planner_input_noise_loses_and_delays_messages(tmp_path, lcm_url):
    from sng.bus import Collector
    from sng.eval.closed_loop import shift_plan

    model = save_reference_model(tmp_path / "path_follower.pt")
    scene = next(s for s in handmade_suite() if s.speed_mps > 1.0)
    late = InputNoise(late_prob=1.0)
    with CppPlanner(model, url=lcm_url, noise=late, noise_seed=0) as planner, \
            Collector(lcm_url, ["OBJECTS", "EGO_STATE"]) as bus:
        planner.bind_world(SimpleNamespace(spec=SimpleNamespace(seed=1)))
        plans = [planner.plan(_observation(scene, 0.5 * k)) for k in range(3)]
        assert bus.wait("OBJECTS", 3, 5.0)
        ego_u = [sng.ego_state_t.decode(d).utime for d in bus.raw("EGO_STATE")]
        obj_u = [sng.object_list_t.decode(d).utime for d in bus.raw("OBJECTS")]
        # every object list after the first is the previous replan's: 0.5 s older
        assert obj_u[0] == ego_u[0] and obj_u[1:] == ego_u[:2]
        assert planner.route_stats()["none"] == 0  # planned on the late lists
        # an ego state lost on the way: no plan from the node, the last one shifted to now
        planner._noisy.noise = InputNoise(drop_prob=1.0)
        lost = planner.plan(_observation(scene, 1.5))
    assert planner.route_stats()["skipped"] == 1
    want = shift_plan(plans[-1], np.asarray(scene.ego_pose, float),
                      np.asarray(scene.ego_pose, float), 0.5, float(scene.ego_state[0]))
    np.testing.assert_allclose(lost, want)
    assert planner.last_trajectory is None
    assert planner.noise == late


def test_cpp_planner_input_noise_delays_the_narrow_camera_too(tmp_path, lcm_url):
    from sng.bus import Collector

    model = save_reference_model(tmp_path / "path_follower.pt")
    scene = next(s for s in handmade_suite() if s.speed_mps > 1.0)
    narrow = np.full((64, 128, 3), 90, np.uint8)
    with CppPlanner(model, url=lcm_url, noise=InputNoise(late_prob=1.0)) as planner, \
            Collector(lcm_url, ["CAMERA_FRONT_NARROW", "EGO_STATE"]) as bus:
        planner.bind_world(SimpleNamespace(spec=SimpleNamespace(seed=1)))
        for k in range(3):
            planner.plan(Observation.from_scene(
                scene, t_s=0.5 * k, images={"front_narrow": narrow}))
        assert bus.wait("CAMERA_FRONT_NARROW", 3, 5.0)
        ego_u = [sng.ego_state_t.decode(d).utime for d in bus.raw("EGO_STATE")]
        cam_u = [sng.image_t.decode(d).utime for d in bus.raw("CAMERA_FRONT_NARROW")]
    # as the front camera: every narrow image after the first is the previous replan's
    assert cam_u[0] == ego_u[0] and cam_u[1:] == ego_u[:2]


def test_node_config_reaches_the_node_and_the_report(tmp_path):
    import pytest

    from sng.eval.cli import node_config_lines, node_planners
    from sng.eval.closed_loop import planner_description

    model = save_reference_model(tmp_path / "path_follower.pt")
    lines = node_config_lines("guard_corridor_m = 0.5; guard_max_speed_mps = 9")
    assert lines == "guard_corridor_m = 0.5\nguard_max_speed_mps = 9\n"
    with pytest.raises(ValueError, match="expected KEY = VALUE, got 'guard_corridor_m'"):
        node_config_lines("guard_corridor_m")
    (planner,) = node_planners(f"node:{model}", config=lines)
    try:
        cfg = (planner._tmp / "planner.cfg").read_text()
        assert cfg.endswith("guard_enabled = true\n" + lines)
        assert planner_description(planner)["node_config"] == lines
    finally:
        planner.close()

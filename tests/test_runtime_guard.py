"""The guard in the real node (``sng_planner --lcm``, real LCM): scenarios as data with explicit
checks (sng.runtime.closed_loop), who drove each trajectory (sng.runtime.messages.driver), and
the closed-loop bookkeeping of the guard's share (sng.eval.closed_loop_metrics.driver_shares)."""

from __future__ import annotations

import numpy as np
import pytest
from runtime_helpers import Planner, save_reference_model, write_config
from test_runtime_planner import no_collision

import sng
from sng import sample as S
from sng.eval import handmade
from sng.eval.closed_loop_metrics import (
    PENALTY,
    RouteResult,
    aggregate_closed_loop,
    driver_shares,
    reason_counts,
)
from sng.runtime import messages
from sng.runtime.closed_loop import ClosedLoop, Run, Scenario, failures
from sng.vehicle import EGO


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> str:
    return str(save_reference_model(tmp_path_factory.mktemp("model") / "path_follower.pt"))


def drivers(run: Run) -> list[str]:
    return [messages.driver(s.trajectory) for s in run.steps]


def driver_seen(who: str):
    def check(run: Run) -> str | None:
        return None if who in drivers(run) else f"{who} never drove: {set(drivers(run))}"
    return check


def drivers_within(*allowed: str):
    def check(run: Run) -> str | None:
        bad = sorted(set(drivers(run)) - set(allowed))
        return f"drivers {bad} outside {allowed}" if bad else None
    return check


def ends_moving(min_speed: float):
    def check(run: Run) -> str | None:
        v = run.ego[-1, 3]
        return f"final speed {v:.2f} m/s, expected >= {min_speed}" if v < min_speed else None
    return check


def slow_car(x: float, speed: float) -> np.ndarray:
    car = handmade.stopped_car(x)
    car[0, S.OBJ_VX] = speed
    return car


def _scenarios() -> list[tuple[bool, Scenario]]:
    xy, man = handmade.straight_road()
    return [
        # The path follower plans at the ego's speed: into the slow car. The guard follows it.
        (True, Scenario("guard on: a car at 3 m/s 30 m ahead, the ego at 10 m/s", xy, man,
                        (0.0, 0.0, 0.0, 10.0), 12.0, objects=slow_car(30.0, 3.0),
                        checks=[driver_seen("guard"), drivers_within("model", "guard"),
                                no_collision, ends_moving(2.0)])),
        (False, Scenario("guard off: the same, braking along the model's path", xy, man,
                         (0.0, 0.0, 0.0, 10.0), 12.0, objects=slow_car(30.0, 3.0),
                         checks=[driver_seen("brake"), drivers_within("model", "brake"),
                                 no_collision])),
        (True, Scenario("guard on: a clear road, the model drives", xy, man,
                        (0.0, 0.0, 0.0, 10.0), 3.0,
                        checks=[drivers_within("model")])),
    ]


STOP_LINE_X = 40.0  # [m] a red light's stop line across the straight road
FRONT_M = EGO.rear_axle_to_center_m + 0.5 * EGO.length_m  # rear axle -> nose


def nose_before(x_line: float):
    def check(run: Run) -> str | None:
        nose = float(run.ego[:, 0].max()) + FRONT_M
        return f"the nose reached x = {nose:.2f} m, past {x_line}" if nose > x_line else None
    return check


def nose_past(x_line: float):
    def check(run: Run) -> str | None:
        nose = float(run.ego[:, 0].max()) + FRONT_M
        return None if nose > x_line else f"the nose stopped at x = {nose:.2f} m"
    return check


def _light_scenarios() -> list[tuple[bool, Scenario]]:
    xy, man = handmade.straight_road()
    lane_in = np.array([[-20.0, 0.0], [STOP_LINE_X, 0.0]])  # the lane that ends at the line
    def light(state: float, name: str, checks) -> Scenario:
        return Scenario(name, xy, man, (0.0, 0.0, 0.0, 8.0), 8.0, checks=checks,
                        traffic_lights=np.array([[STOP_LINE_X, 0.0, state]]), lanes=[lane_in])
    return [
        (True, light(0, "guard on: a red light 40 m ahead, the model would drive on",
                     [driver_seen("guard"), nose_before(STOP_LINE_X)])),
        (False, light(0, "guard off (the model alone): no light rule, it runs the red light",
                      [drivers_within("model"), nose_past(STOP_LINE_X)])),
        (True, light(2, "guard on: the light is green, the model drives",
                     [drivers_within("model"), nose_past(STOP_LINE_X)])),
    ]


@pytest.mark.parametrize("guard,scenario", _light_scenarios(),
                         ids=lambda v: getattr(v, "name", v))
def test_light_scenario(guard, scenario, model_file, lcm_url, tmp_path):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, guard_enabled=str(guard).lower())
    with Planner(model_file, cfg) as planner:
        run = ClosedLoop(lcm_url, handmade.synthetic_camera_image()).run(scenario)
    assert not failures(run), "\n".join(failures(run)) + "\n" + planner.stderr
    guard_reasons = {messages.reason_kind(s.trajectory.reason) for s in run.steps
                     if messages.driver(s.trajectory) == "guard"}
    assert guard_reasons <= {"guard: red light"}, guard_reasons


@pytest.mark.parametrize("guard,scenario", _scenarios(), ids=lambda v: getattr(v, "name", v))
def test_guard_scenario(guard, scenario, model_file, lcm_url, tmp_path):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, guard_enabled=str(guard).lower())
    with Planner(model_file, cfg) as planner:
        run = ClosedLoop(lcm_url, handmade.synthetic_camera_image()).run(scenario)
        assert planner.alive()
    assert planner.returncode == 0, planner.stderr
    assert not failures(run), "\n".join(failures(run)) + "\n" + planner.stderr
    if guard:
        guard_reasons = [s.trajectory.reason for s in run.steps
                         if messages.driver(s.trajectory) == "guard"]
        assert all("lane keeping along the route" in r for r in guard_reasons), guard_reasons


CAR_X = 40.0  # [m] centre of a broken-down car on the straight road


def passes(run: Run) -> str | None:
    """The ego ends past the car, back on the centerline, and the guard passed it."""
    reasons = [s.trajectory.reason for s in run.steps if messages.driver(s.trajectory) == "guard"]
    if not any("passing object 7" in r for r in reasons):
        return f"the guard never passed: {sorted({messages.reason_kind(r) for r in reasons})}"
    x, y = run.ego[-1, 0], run.ego[-1, 1]
    if x < CAR_X + 10.0 or abs(y) > 0.5:
        return f"the ego ends at ({x:.1f}, {y:.2f}), not past the car on the centerline"
    if run.ego[:, 1].max() < 2.5:
        return f"the ego never entered the left lane (max y {run.ego[:, 1].max():.2f} m)"
    return None


def stays_behind(run: Run) -> str | None:
    nose = float(run.ego[:, 0].max()) + FRONT_M
    rear = CAR_X - 0.5 * handmade.vehicle(0, 0)[S.OBJ_LENGTH]
    return None if nose < rear else f"the nose reached x = {nose:.2f} m, the car's rear {rear}"


def _pass_scenarios() -> list[Scenario]:
    xy, man = handmade.straight_road()
    left_lane = np.array([[0.0, 400.0, 3.2, 0.0]])
    def sc(name, lanes, checks):
        return Scenario(name, xy, man, (0.0, 0.0, 0.0, 8.0), 20.0,
                        objects=handmade.stopped_car(CAR_X), checks=checks, route_lanes=lanes)
    return [
        sc("a lane on the left: the guard passes the broken-down car", left_lane,
           [no_collision, passes]),
        sc("no route_lanes_t: the guard stands behind it", None, [no_collision, stays_behind]),
        sc("a lane on the right only: it stands behind it", np.array([[0.0, 400.0, 0.0, -3.2]]),
           [no_collision, stays_behind]),
    ]


@pytest.mark.parametrize("scenario", _pass_scenarios(), ids=lambda v: v.name)
def test_pass_scenario(scenario, model_file, lcm_url, tmp_path):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url)
    with Planner(model_file, cfg) as planner:
        run = ClosedLoop(lcm_url, handmade.synthetic_camera_image()).run(scenario)
    assert not failures(run), "\n".join(failures(run)) + "\n" + planner.stderr


def _trajectory(valid: int, status: int, reason: str = ""):
    m = sng.trajectory_t()
    m.valid, m.status, m.reason = valid, status, reason
    return m


@pytest.mark.parametrize("valid,status,reason,who", [
    (1, sng.trajectory_t.STATUS_OK, "", "model"),
    (1, sng.trajectory_t.STATUS_FALLBACK_BRAKE, "guard: model plan collides with object 3",
     "guard"),
    (1, sng.trajectory_t.STATUS_FALLBACK_BRAKE, "brake: model plan collides ...", "brake"),
    (1, sng.trajectory_t.STATUS_FALLBACK_BRAKE, "model plan collides (an older node)", "brake"),
    (0, sng.trajectory_t.STATUS_STALE_INPUT, "no ego_state received", "none"),
    (0, sng.trajectory_t.STATUS_OK, "", "none"),
    (1, sng.trajectory_t.STATUS_UNKNOWN, "", "none"),
])
def test_driver_of_a_trajectory(valid, status, reason, who):
    assert messages.driver(_trajectory(valid, status, reason)) == who


@pytest.mark.parametrize("reason, kind", [
    ("guard: model plan leaves the route corridor: pose 7 is 2.27 m from the centerline (max "
     "1.00); lane keeping along the route at 5.0 m/s",
     "guard: model plan leaves the route corridor"),
    ("guard: model plan collides with object 10 at t=4.0 s; lane keeping along the route",
     "guard: model plan collides with object"),
    ("brake: model plan collides with object 9 at t=3.5 s; guard plan collides with object 39",
     "brake: model plan collides with object"),
    ("ego is off the route: lateral offset 6.20 m (max 5.00)", "ego is off the route"),
    ("no ego_state received on EGO_STATE", "no ego_state received on EGO_STATE"),
    ("", ""),
])
def test_reason_kind(reason, kind):
    assert messages.reason_kind(reason) == kind


def _result(stats: dict | None) -> RouteResult:
    return RouteResult("r", "p", 100.0, 1.0, 1.0, 1.0, True, {k: 0 for k in PENALTY}, [], None,
                       None, 10.0, 1.0, 1.0, planner_stats=stats)


def test_driver_shares():
    assert driver_shares([_result(None)]) is None
    shares = driver_shares([
        _result({"model": 6, "guard": 3, "brake": 1, "none": 0, "skipped": 2}),
        _result({"model": 10, "guard": 0, "brake": 0, "none": 0, "skipped": 0}),
        _result(None)])
    assert shares["cycles"] == 20
    assert shares["counts"]["skipped"] == 2
    assert shares["guard_share"] == pytest.approx(15.0)
    assert shares["brake_share"] == pytest.approx(5.0)
    assert shares["model_share"] == pytest.approx(80.0)
    summary = aggregate_closed_loop([_result({"model": 0, "guard": 0, "brake": 0, "none": 0})], 1)
    assert summary["guard_share"] is None  # no cycle: no share


def test_reason_counts_sum_over_routes_most_frequent_first():
    def with_reasons(reasons):
        r = _result({"model": 1, "guard": 0, "brake": 0, "none": 0})
        r.planner_reasons = reasons
        return r

    assert reason_counts([_result(None)]) is None
    total = reason_counts([with_reasons({"guard: a": 2, "none: b": 1}),
                           with_reasons({"guard: a": 1, "brake: c": 5}), _result(None)])
    assert total == {"brake: c": 5, "guard: a": 3, "none: b": 1}
    assert list(total) == ["brake: c", "guard: a", "none: b"]
    assert aggregate_closed_loop([with_reasons({"guard: a": 2})], 1)["planner_reasons"] == {
        "guard: a": 2}


@pytest.mark.parametrize("radius_m,chords,expect_guard", [
    (10.0, True, False),   # the path follower along the 10 m chords: within the allowance
    (10.0, False, True),   # the fixed 1 m corridor: its chord cut leaves it, the guard drives
])
def test_path_follower_through_a_tight_turn(radius_m, chords, expect_guard, model_file, lcm_url,
                                            tmp_path):
    """A plan along the navigation path (4 points every 10 m, what the model is shown) cuts a
    tight turn: with the chord allowance the model drives through it; without it the guard."""
    xy, man = handmade.left_turn(turn_x=40.0, radius_m=radius_m)
    cfg = write_config(tmp_path / "planner.cfg", lcm_url,
                       guard_corridor_chords=str(chords).lower())
    sc = Scenario(f"left turn r={radius_m} chords={chords}", xy, man, (0.0, 0.0, 0.0, 6.0), 12.0,
                  checks=[no_collision,
                          driver_seen("guard") if expect_guard else drivers_within("model")])
    with Planner(model_file, cfg) as planner:
        run = ClosedLoop(lcm_url, handmade.synthetic_camera_image()).run(sc)
    assert not failures(run), "\n".join(failures(run)) + "\n" + planner.stderr
    assert run.ego[-1, 1] > radius_m + 5.0, "the ego did not get through the turn"

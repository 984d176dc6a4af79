"""NAVSIM v1.1's PDM-score rules, one hand-built case each (issue 12), with the value derived by
hand from the rule and the NAVSIM function the rule comes from (navsim/planning/simulation/
planner/pdm_planner/scoring/pdm_scorer.py unless named otherwise).

Geometry used in the derivations (sng.vehicle.EGO): ego box 4.6 x 1.85 m, its centre
1.4 m ahead of the rear axle; objects 4.5 x 1.9 m (sng.eval.handmade.vehicle). Two boxes side by
side overlap when their centres are less than (1.85 + 1.9) / 2 = 1.875 m apart laterally and, in
line, (4.6 + 4.5) / 2 = 4.55 m apart. A straight constant-speed plan from the same speed is
tracked exactly (x = x0 + v t), so the ego's boxes below are exact. "Angle" is nuPlan's relative
angle from the rear axle (get_agent_relative_angle): ahead below 30 deg, behind above 150 deg.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import pytest

from sng.enums import ObjectClass
from sng.eval.config import PdmConfig
from sng.eval.handmade import straight_plan, straight_road_scene, vehicle
from sng.eval.pdm import PdmScorer
from sng.eval.reference import ReferencePlanner
from sng.eval.scene import Scene
from sng.sample import FUTURE_DT_S

T = FUTURE_DT_S * np.arange(1, 9)


def junction_road(speed_mps: float, objects: list[np.ndarray]) -> Scene:
    """The straight two-lane road with the ego's lane cut into a normal lane up to x = 40, a
    junction (internal, ':') lane from 40 to 53 and a normal lane from 53 on: the ego's rear axle
    (x = 50) is in the junction, its box projected 2.7 m ahead (centre at 54.1) is not."""
    sc = straight_road_scene("junction_road", speed_mps=speed_mps, objects=objects)
    seg = [np.array([[0.0, 0.0], [40.0, 0.0]]), np.array([[40.0, 0.0], [53.0, 0.0]]),
           np.array([[53.0, 0.0], [300.0, 0.0]])]
    return replace(sc, lanes=seg + [sc.lanes[1]], lane_ids=["a_0", ":j_0", "b_0", "e0_1"])


def road_ending(speed_mps: float, objects: list[np.ndarray]) -> Scene:
    """The straight road, drivable only up to x = 55: the ego's box (front at 53.7) is on it, its
    box projected 2.7 m ahead (front at 56.4) is not."""
    sc = straight_road_scene("road_ending", speed_mps=speed_mps, objects=objects)
    road = np.array([[0.0, -1.75], [55.0, -1.75], [55.0, 5.25], [0.0, 5.25]])
    return replace(sc, drivable_area=[road])


# The car drifting in from the left for the two "current step's flags" cases: alongside, its
# centre 2 m behind the ego's (x = 51.4 - 2.0), same 3 m/s, moving right at 1 m/s from y = 2.725:
# the boxes overlap once its centre is < 1.875 m to the side, from t = 0.85 s. The first
# projection that meets it is the one at t = 0 with h = 0.9 s (at h = 0.6 s it is still 2.125 m
# to the side); there it is at (52.1, 1.825), angle from the rear axle (50, 0) atan(1.825 / 2.1)
# = 41 deg: neither ahead nor behind.
def drifting_car() -> np.ndarray:
    return vehicle(49.4, 2.725, vx=3.0, vy=-1.0)


@dataclass
class Case:
    name: str
    navsim_rule: str                   # the NAVSIM / nuPlan function the rule comes from
    scene: Callable[[], Scene]
    plan: np.ndarray
    expected: dict[str, float]         # by hand, see the comment at each case
    config: PdmConfig = field(default_factory=PdmConfig)
    reference_progress_m: float | None = 0.0


CASES = [
    # TTC ignore list. Ego 3 m/s; a car at 13 m/s brushing its left side (1.7 m to the side)
    # from 25.05 m behind: the boxes overlap from t = 2.05 s. First projection to meet it:
    # t = 1.2 s, h = 0.9 s (t + 0.6 = 1.8 < 2.05); it is then at x = 26.35 + 13 x 2.1 = 53.65,
    # rear axle at 53.6: angle atan2(1.7, 0.05) = 88 deg, not ahead, ego in its lane, on the
    # road, not in a junction: no infraction, the car goes on the plan's ignore list and is never
    # tested again: TTC 1 (the project tested it again and found it ahead of the projected box
    # later: TTC 0). NC: first contact at t = 2.1 s, car centre 2.65 m behind the rear axle,
    # 1.7 m to the side: 147 deg, not behind; not at the front edge: lateral, ego in its lane:
    # not at fault, NC 1.
    Case("overtaking from behind: met beside the rear axle, ignored after",
         "PDMScorer._calculate_ttc (temp_collided_track_ids)",
         lambda: straight_road_scene("overtaker", speed_mps=3.0,
                                     objects=[vehicle(26.35, 1.7, vx=13.0)]),
         straight_plan(3.0), {"nc": 1.0, "ttc": 1.0}),
    # TTC bearing from the current rear axle against the object at the projected time. Ego
    # 5 m/s; a car at 7 m/s in its lane from 8.45 m behind (centre 42.95): contact from t = 1.95
    # s. First projection to meet it: t = 1.1 s, h = 0.9 s; car at 42.95 + 7 x 2.0 = 56.95,
    # 1.45 m ahead of the rear axle (55.5): angle 0, ahead: TTC 0 (the project measured from the
    # projected box's centre, 61.4: behind, and the car, rear-ending the ego, never got ahead of
    # it: TTC 1). NC: rear-ended (3.05 m behind the rear axle): not at fault, NC 1.
    Case("slowly closing car from behind: ahead of the current rear axle",
         "PDMScorer._calculate_ttc (is_agent_ahead(ego_rear_axle, track_state))",
         lambda: straight_road_scene("closing", speed_mps=5.0,
                                     objects=[vehicle(42.95, 0.0, vx=7.0)]),
         straight_plan(5.0), {"nc": 1.0, "ttc": 0.0}),
    # TTC junction flag of the current rear axle. Ego 3 m/s, rear axle in the junction lane,
    # drifting car (above): not ahead, not behind, and the rear axle is in an intersection:
    # TTC 0 (the project took the projected box's flags, not in the junction: TTC 1). NC: first
    # contact at t = 0.9 s, car centre 0.6 m behind the rear axle (52.7), 1.825 m aside: 108 deg,
    # lateral, ego in its lane on the road: not at fault (a junction does not count for NC).
    Case("car drifting in while the rear axle is in a junction",
         "PDMScorer._calculate_ttc (is_in_layer(ego_rear_axle.point, INTERSECTION))",
         lambda: junction_road(3.0, [drifting_car()]), straight_plan(3.0),
         {"nc": 1.0, "ttc": 0.0}),
    # TTC off-road flag of the current box. Same car, road ending at x = 55: at t = 0 the ego's
    # box is on the road and in its lane, the rear axle not in a junction: no infraction, the car
    # is ignored: TTC 1 (the project took the projected box, off the road: TTC 0). NC: at the
    # contact (t = 0.9 s) the box's front is at 56.4, off the road, lateral hit: at fault, NC 0.
    Case("car drifting in while the projected box, not the ego, is off the road",
         "PDMScorer._calculate_ttc (self._ego_areas[proposal_idx, time_idx])",
         lambda: road_ending(3.0, [drifting_car()]), straight_plan(3.0),
         {"nc": 0.0, "ttc": 1.0}),
    # TTC 0 s projection. Ego 5 m/s; a pedestrian (0.5 x 0.5 m) crossing right to left at
    # 10 m/s at x = 53.4, from y = -1.725: it overlaps the ego's box (|y| < 0.925 + 0.25) for
    # t in (0.055, 0.29) s, and no projection from t = 0 (y = -1.725 at h = 0, 1.275 at h = 0.3
    # s). First meeting: t = 0.1 s, h = 0: pedestrian at (53.4, -0.725), rear axle at 50.5:
    # angle atan(0.725 / 2.9) = 14 deg, ahead: TTC 0 (the project did not test h = 0 and skipped
    # objects NC had met: TTC 1). NC: lateral (2.9 m ahead of the rear axle, behind the front
    # edge at 54.2), ego in its lane: not at fault, NC 1.
    Case("pedestrian crossing the ego's side within 0.3 s: met by the 0 s projection",
         "PDMScorer._calculate_ttc (future_time_idcs = arange(0, 10, 3) starts at 0)",
         lambda: straight_road_scene("crossing", speed_mps=5.0, objects=[vehicle(
             53.4, -1.725, yaw=np.pi / 2, vy=10.0, length=0.5, width=0.5,
             object_class=ObjectClass.PEDESTRIAN)]),
         straight_plan(5.0), {"nc": 1.0, "ttc": 0.0}),
    # NC rear / lateral from the rear axle. Ego off the road (rear axle at y = -1.2: its right
    # corners at -2.125, the road edge at -1.75), 10 m/s; a car at the same speed 3.5 m behind
    # the ego's centre, closing from the right at 1.2 m/s from 2.375 m aside: first contact at
    # t = 0.5 s, 1.775 m aside. From the rear axle (2.1 m ahead of the car): 140 deg, not behind;
    # not at the front edge: lateral, ego off the road: at fault, NC 0 (the project measured from
    # the box centre, 3.5 m ahead of the car: 153 deg, a rear hit, not at fault: NC 1).
    Case("lateral hit from behind-right while off the road",
         "get_collision_type (is_agent_behind(ego_rear_axle_pose, ...)), pdm_scorer_utils.py",
         lambda: replace(straight_road_scene("offroad_side", speed_mps=10.0,
                                             objects=[vehicle(47.9, -3.575, vx=10.0, vy=1.2)]),
                         ego_pose=np.array([50.0, -1.2, 0.0])),
         straight_plan(10.0), {"nc": 0.0, "dac": 0.0}),
    # NC lateral at fault only in multiple lanes or off the road, not in a junction. Both lanes
    # internal (a junction); a car 0.5 m behind the ego's centre drifting in from the left at
    # 1.2 m/s: first contact at t = 1.4 s, 1.82 m aside, 0.9 m ahead of the rear axle: 64 deg,
    # lateral; ego in its lane, on the road: not at fault, NC 1 (the project also blamed a
    # lateral hit in a junction: NC 0).
    Case("lateral hit in a junction, ego in its lane",
         "PDMScorer._calculate_no_at_fault_collision (ego_in_multiple_lanes_or_nondrivable_area)",
         lambda: replace(straight_road_scene("junction_side", speed_mps=10.0, objects=[
             vehicle(50.9, 3.5, vx=10.0, vy=-1.2)]), lane_ids=[":j_0", ":j_1"]),
         straight_plan(10.0), {"nc": 1.0}),
    # EP where NC x DAC = 0 and the best progress is <= 5 m: 0. Ego off the road (as above) at
    # 1 m/s, 4 m of progress, reference 3 m: best = max(4 x 0, 3) = 3 <= 5, NC x DAC = 0: EP 0
    # (the project: 1 whenever the best was <= 5 m).
    Case("slow plan off the road, nobody makes 5 m",
         "PDMScorer._aggregate_scores (normalized_progress[multiplicate_metric_scores == 0] = 0)",
         lambda: replace(straight_road_scene("offroad_slow", speed_mps=1.0),
                         ego_pose=np.array([50.0, -1.2, 0.0])),
         straight_plan(1.0), {"dac": 0.0, "ep": 0.0, "progress_m": 4.0},
         reference_progress_m=3.0),
]


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_navsim_rule(case: Case) -> None:
    result = PdmScorer(case.config).score(case.scene(), case.plan, case.reference_progress_m)
    row = result.row(0)
    got = {k: row[k] for k in case.expected}
    assert got == pytest.approx(case.expected, abs=1e-9), case.navsim_rule


def circle_plan(speed_mps: float, radius_m: float) -> np.ndarray:
    """(8, 3) ego-frame plan on a left circle of the radius, at constant speed."""
    th = speed_mps * T / radius_m
    return np.stack([radius_m * np.sin(th), radius_m * (1 - np.cos(th)), th], -1)


def test_progress_is_the_box_centre_from_first_to_last_step() -> None:
    """PDMScorer._calculate_progress: the centerline projection of the ego box centre at the
    last step minus at the first. Straight route along x from the rear axle at x = 50: s = x, so
    progress = x_T + 1.4 cos(yaw_T) - 51.4 from the simulated final rear-axle pose (a plan that
    ends turned by 1 rad: 0.64 m less than the rear axle's progress, which the project used)."""
    scene = straight_road_scene("turned", speed_mps=5.0)
    res = PdmScorer().score(scene, circle_plan(5.0, 20.0))
    x_t, _, yaw_t = res.world_poses[0, -1]
    assert abs(yaw_t) > 0.9
    assert res.progress_m[0] == pytest.approx(x_t + 1.4 * np.cos(yaw_t) - 51.4, abs=1e-6)


def test_ep_compares_each_plan_with_the_reference_only() -> None:
    """navsim/evaluate/pdm_score.py scores each agent plan with the PDM-Closed plan only, so
    EP_i = raw_i / max(raw_i, reference) (> 5 m): a plan's EP does not depend on the other plans
    scored in the same call (the project divided by the best of all plans in the call)."""
    scene = straight_road_scene("ep_pairs", speed_mps=10.0)
    scene.speed_limit_mps = 10.0
    ref = ReferencePlanner()
    plans = np.stack([straight_plan(10.0, a) for a in (-2.0, -1.0, 0.0, 1.0, 2.0)])
    together = ref.score_with_reference(scene, plans)
    reference = ref.plan(scene).weighted_progress_m
    assert reference > 5.0
    raw = together.progress_m * together.nc * together.dac
    assert raw.max() > reference              # a faster plan beats the reference
    np.testing.assert_allclose(together.ep, raw / np.maximum(raw, reference), atol=1e-12)
    alone = np.array([ref.score_with_reference(scene, p).ep[0] for p in plans])
    np.testing.assert_array_equal(together.ep, alone)


def test_comfort_takes_navsims_states_not_speed_times_yaw_rate() -> None:
    """ego_is_comfortable (pdm_comfort_metrics.py) reads the simulated states' accelerations; the
    kinematic bicycle (batch_kinematic_bicycle.py) sets the lateral one to 0 after the first
    state. On a circle of 20 m at 10 m/s (v^2 / R = 5 m/s^2, above the 4.89 bound), starting
    from that lateral acceleration: lat accel = the order-2 fit of [5, 0, ..., 0] over the 41
    states, at most 0.199416 x 5 = 1.0 at t = 0 (the fit's leverage at an end); yaw rate v / R =
    0.5 < 0.95; no longitudinal change: C = 1 (the project used speed x yaw rate = 5: C 0)."""
    scene = replace(straight_road_scene("circle", speed_mps=10.0),
                    ego_state=np.array([10.0, 0.0, 0.0, 5.0]))
    res = PdmScorer().score(scene, circle_plan(10.0, 20.0))
    sig = res.extra["comfort_signals"]
    assert np.abs(sig["lat_accel"][0]).max() == pytest.approx(0.199416 * 5.0, abs=1e-5)
    assert np.abs(sig["yaw_rate"][0] - 0.5).max() < 0.05
    assert res.c[0] == 1.0


def test_all_zero_plan_at_speed_brakes_straight() -> None:
    """A plan of 8 zero poses from 10 m/s (stop at once): NAVSIM's LQR tracker brakes on the spot's
    heading; by symmetry nothing turns: y = yaw = 0 at every step, the speed falls to 0 and
    stays, and the box stays on the straight road (the project's tracker followed the spline
    back and swerved 0.9 rad, 5.5 m off the road)."""
    res = PdmScorer().score(straight_road_scene("stop_now", speed_mps=10.0), np.zeros((8, 3)))
    st = res.states
    assert np.abs(st.y).max() == 0.0 and np.abs(st.yaw).max() == 0.0
    assert np.all(np.diff(st.speed[0]) <= 0.0) and st.speed[0, -1] == 0.0
    assert res.dac[0] == 1.0 and res.nc[0] == 1.0


def test_zero_plans_give_an_empty_result_and_a_clear_row_error() -> None:
    scene = straight_road_scene("none", objects=[vehicle(80.0, 0.0)])
    for res in (PdmScorer().score(scene, np.zeros((0, 8, 3))),
                ReferencePlanner().score_with_reference(scene, np.zeros((0, 8, 3)))):
        assert res.pdms.shape == (0,) and res.ep.shape == (0,) and res.c.shape == (0,)
        with pytest.raises(IndexError, match=r"row\(0\): the result has 0 plans"):
            res.row(0)
        assert len(res) == 0


# ---- comfort signals (pdm_comfort_metrics.py), on 41 hand-made states at 10 Hz -----------------

N_STATES = 41
T_STATES = 0.1 * np.arange(N_STATES)
K = np.arange(N_STATES) - 20.0            # sample index from the middle
# Order-2 least squares over 41 samples, in orthogonal polynomials of K: 1, K, K^2 - 140
# (sum K^2 = 5740, sum (K^2 - 140)^2 = 641,732).
JERK_RAMP_SLOPE = -1628.0 / 641732.0      # the window-8 smoothing's half-sample shift, see below
END_LEVERAGE = 1 / 41 + 400 / 5740 + (400 - 140) ** 2 / 641732   # = 0.199416


def comfort_of(ax: np.ndarray, ay: np.ndarray, heading: np.ndarray) -> tuple[dict, float]:
    from sng import comfort

    sig = comfort.navsim_signals(ax[None], ay[None], heading[None], 0.1)
    return sig, float(comfort.within_bounds(sig, PdmConfig().comfort)[0])


def test_lon_accel_is_an_order_2_fit_over_all_states_and_bounds_are_strict() -> None:
    """_compute_lon_acceleration: savgol order 2, window = all 41 states: a constant stays
    itself; _within_bound is strict, so a_x = 2.4 (the bound) fails and 2.39 passes."""
    zero = np.zeros(N_STATES)
    sig, c = comfort_of(np.full(N_STATES, 2.39), zero, zero)
    np.testing.assert_allclose(sig["lon_accel"][0], 2.39, atol=1e-8)
    assert c == 1.0
    assert comfort_of(np.full(N_STATES, 2.4), zero, zero)[1] == 0.0


def test_jerk_is_the_window_41_derivative_of_the_window_8_smoothed_acceleration() -> None:
    """_extract_ego_jerk: a_x smoothed with savgol order 2, window 8 (even: scipy evaluates the
    interior samples k = 4..36 half a sample late, the 4 at each end exactly), then the order-2,
    window-41 first derivative. For a ramp a_x = j t the smoothed signal is the ramp plus
    j dt / 2 on the interior samples; the derivative of the ramp is j, that of the interior
    indicator's order-2 fit is 2 c K / dt with c = -1628 / 641732 its K^2 coefficient: lon jerk
    = j (1 + c K), from 1.05 j at the start to 0.95 j at the end. |a| = a_x here: jerk equal."""
    j = 0.5
    sig, c = comfort_of(j * T_STATES, np.zeros(N_STATES), np.zeros(N_STATES))
    want = j * (1 + JERK_RAMP_SLOPE * K)
    np.testing.assert_allclose(sig["lon_jerk"][0], want, atol=1e-7)
    np.testing.assert_allclose(sig["jerk"][0], want, atol=1e-7)
    np.testing.assert_allclose(sig["lon_accel"][0], j * T_STATES, atol=1e-8)
    assert c == 1.0


def test_lat_accel_fits_the_first_states_value_only() -> None:
    """_compute_lat_acceleration on NAVSIM's states: a_y = (ay0, 0, ..., 0) (the kinematic
    bicycle's propagated states have 0); its order-2 fit over 41 states is ay0 times the
    fit's leverage at the end, 0.199416, at t = 0."""
    ay = np.zeros(N_STATES)
    ay[0] = 10.0
    sig, c = comfort_of(np.zeros(N_STATES), ay, np.zeros(N_STATES))
    assert sig["lat_accel"][0, 0] == pytest.approx(10.0 * END_LEVERAGE, abs=1e-7)
    assert np.abs(sig["lat_accel"][0]).max() == pytest.approx(10.0 * END_LEVERAGE, abs=1e-7)
    assert c == 1.0


def test_yaw_rate_and_accel_are_window_5_derivatives_of_the_unwrapped_heading() -> None:
    """_compute_yaw_rate / _compute_yaw_accel: savgol window 5 (the default of
    _approximate_derivatives), order 2 first / order 3 second derivative of the heading
    unwrapped by _phase_unwrap. heading = w t + a t^2 / 2, wrapped to (-pi, pi]: yaw rate = w +
    a t and yaw accel = a exactly (both fits reproduce a quadratic). w + a t stays below 0.95 for
    w = 0.3, a = 0.16 (0.94 at 4 s): C 1; w = 0.31 reaches 0.95 at 4 s: C 0 (strict)."""
    zero = np.zeros(N_STATES)
    for w, a, want_c in ((0.3, 0.16, 1.0), (0.31, 0.16, 0.0)):
        heading = 2.5 + w * T_STATES + 0.5 * a * T_STATES**2
        wrapped = np.angle(np.exp(1j * heading))          # crosses pi: unwrap needed
        assert np.abs(np.diff(wrapped)).max() > 6.0
        sig, c = comfort_of(zero, zero, wrapped)
        np.testing.assert_allclose(sig["yaw_rate"][0], w + a * T_STATES, atol=1e-7)
        np.testing.assert_allclose(sig["yaw_accel"][0], a, atol=1e-7)
        assert c == want_c

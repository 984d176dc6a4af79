"""The SNG core through its Python binding (sng.core): input handling, the LCM enum contract,
the batch form, and hypothesis properties of localisation, path, TBT and command."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sng
from sng import core
from sng.sample import MAN_ACTION, MAN_EXIT, MAN_HINT, MAN_S

NAN = float("nan")
INF = float("inf")
PROPERTY = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def straight(length: float = 100.0, step: float = 1.0) -> np.ndarray:
    xs = np.arange(0.0, length + step / 2, step)
    return np.stack([xs, np.zeros_like(xs)], axis=1)


# ---- input handling -------------------------------------------------------------------------

def test_route_accepts_arrays_lists_and_none():
    pts = straight(50)
    as_array = core.Route(pts, np.array([[30.0, 3, 1, 0], [10.0, 8, 7, 2]]))
    as_list = core.Route(pts, [core.Maneuver(30.0, core.Action.kTurnLeft),
                               core.Maneuver(10.0, 8, 7, 2)])
    as_lists = core.Route(pts.tolist(), [[30.0, 3, 1, 0], [10.0, 8, 7, 2]])
    for route in (as_array, as_list, as_lists):
        np.testing.assert_array_equal(route.maneuvers_array,
                                      [[10.0, 8, 7, 2], [30.0, 3, 1, 0]])  # sorted by s
        assert route.length == 50.0
    for empty in (None, [], np.zeros((0, 4))):
        assert core.Route(pts, empty).maneuvers == []
    assert as_list.maneuvers[0].action == core.Action.kEnterRoundabout
    np.testing.assert_allclose(as_list.PointAt(12.5), [12.5, 0.0])
    np.testing.assert_allclose(as_list.PointsAt(np.array([0.0, 60.0])), [[0, 0], [50, 0]])
    np.testing.assert_allclose(as_list.TangentAt(3.0), [1.0, 0.0])
    np.testing.assert_allclose(as_list.cumulative_s, np.arange(51.0))


@pytest.mark.parametrize(("points", "maneuvers", "message"), [
    (np.zeros((0, 2)), None, "points: a route needs at least 2 distinct points, got 0"),
    (np.array([[1.0, 2.0]]), None, "points: a route needs at least 2 distinct points, got 1"),
    (np.array([[1.0, 2.0]] * 3), None, "points: a route needs at least 2 distinct points, got 3"),
    (np.array([[0.0, 0.0], [NAN, 1.0]]), None, "points[1].x: nan is not finite"),
    (np.array([[0.0, INF], [1.0, 1.0]]), None, "points[0].y: inf is not finite"),
    (np.zeros(4), None, "points: expected shape (P, 2), got (4,)"),
    (np.zeros((3, 3)), None, "points: expected shape (P, 2), got (3, 3)"),
    ("abc", None, "points: expected"),
    (straight(10), [[NAN, 3, 1, 0]], "maneuvers[0].s: nan is not finite"),
    (straight(10), [[20.0, 3, 1, 0]], "maneuvers[0].s: 20 is outside the route [0, 10] m"),
    (straight(10), [[1.0, 0, 1, 0]], "maneuvers[0].action: 0 is not a known action"),
    (straight(10), [[1.0, 9, 1, 0]], "maneuvers[0].action: 9 is not in [0, 8]"),
    (straight(10), [[1.0, 1.5, 1, 0]], "maneuvers[0].action: 1.5 is not an integer"),
    (straight(10), [[1.0, 3, NAN, 0]], "maneuvers[0].hint: nan is not an integer"),
    (straight(10), [[1.0, 3, 0, 0]], "maneuvers[0].hint: 0 is not a known hint"),
    (straight(10), [[1.0, 3, 1, 2]], "maneuvers[0].exit_number: 2 given for action turn_left"),
    (straight(10), [[1.0, 8, 7, 0]], "maneuvers[0].exit_number: 0 with hint take_roundabout"),
    (straight(10), np.zeros((2, 3)), "maneuvers: expected shape (K, 4)"),
])
def test_route_rejects_bad_input(points, maneuvers, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        core.Route(points, maneuvers)


def test_duplicate_points_are_merged():
    pts = np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 4.0], [3.0, 4.0], [6.0, 8.0]])
    route = core.Route(pts, None)
    assert route.points.shape == (3, 2)
    assert route.length == 10.0


@pytest.mark.parametrize(("call", "message"), [
    (lambda r: core.Localize(r, [NAN, 0, 0]), "ego.x: nan is not finite"),
    (lambda r: core.Localize(r, [0, 0, INF]), "ego.yaw: inf is not finite"),
    (lambda r: core.Localize(r, [0, 0]), "ego: expected shape (3,) [x, y, yaw], got (2,)"),
    (lambda r: core.Localize(r, [0, 0, 0], NAN), "s_hint: nan is not finite"),
    (lambda r: core.ComputeNavigationPath(r, [0, 0, 0], 0.0, 0, 10.0),
     "num_points: 0 is not in [1, 1000]"),
    (lambda r: core.ComputeNavigationPath(r, [0, 0, 0], 0.0, 4, NAN),
     "spacing_m: nan must be finite and > 0"),
    (lambda r: core.ComputeTbt(r, 0.0, NAN), "speed_mps: nan is not finite"),
    (lambda r: core.DrivingCommand(r, [0, 0, 0], NAN), "s: nan is not finite"),
    (lambda r: core.ComputeSng(r, [0, 0, 0], 1.0, params=core.SngParams(spacing_m=-1.0)),
     "params.spacing_m: -1 must be finite and > 0"),
    (lambda r: core.SngParams(spacing=1.0), "SngParams: unknown field 'spacing'"),
    (lambda r: core.ComputeSngBatch(r, np.zeros((3, 2)), np.zeros(3)),
     "poses: expected shape (N, 3) [x, y, yaw], got (3, 2)"),
    (lambda r: core.ComputeSngBatch(r, np.zeros((3, 3)), np.zeros(2)),
     "speeds: expected shape (3,), got (2,)"),
    (lambda r: core.ComputeSngBatch(r, np.zeros((3, 3)), np.zeros(3), s_hints=np.zeros(4)),
     "s_hints: expected shape (3,), got (4,)"),
    (lambda r: core.ComputeSngBatch(r, np.array([[0, 0, 0], [0, NAN, 0]]), np.zeros(2)),
     "ComputeSngBatch row 1: ego.y: nan is not finite"),
    (lambda r: core.TbtText(core.Tbt(current_action=core.Action.kUnknown)),
     "tbt.current_action: 0"),
])
def test_functions_reject_bad_input(call, message):
    route = core.Route(straight(50), None)
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        call(route)


def test_batch_of_zero_poses():
    out = core.ComputeSngBatch(core.Route(straight(50), None), np.zeros((0, 3)), np.zeros(0))
    assert out["path"].shape == (0, 4, 2)
    assert out["mask"].shape == (0, 4)
    assert out["text"] == []


def test_driving_command_without_route_is_unknown():
    assert core.DrivingCommand(None, [0.0, 0.0, 0.0], 0.0) == core.Command.kUnknown


# ---- the LCM contract -----------------------------------------------------------------------

def _camel(name: str) -> str:
    return "k" + "".join(part.capitalize() for part in name.lower().split("_"))


@pytest.mark.parametrize(("lcm_type", "prefix", "enum"), [
    ("maneuver_t", "ACTION_", core.Action),
    ("maneuver_t", "HINT_", core.Hint),
    ("sng_t", "COMMAND_", core.Command),
])
def test_enums_match_lcm_constants(lcm_type, prefix, enum):
    if not hasattr(sng, lcm_type):
        pytest.fail(f"LCM type sng.{lcm_type} is not generated: build first")
    cls = getattr(sng, lcm_type)
    constants = {k[len(prefix):]: v for k, v in vars(cls).items() if k.startswith(prefix)}
    members = {name: int(value) for name, value in enum.__members__.items()}
    expected = {_camel(k): v for k, v in constants.items()}  # U_TURN -> kUTurn
    assert members == expected


def test_maneuver_columns_match_sample_contract():
    m = np.zeros((1, 4))
    m[0, [MAN_S, MAN_ACTION, MAN_HINT, MAN_EXIT]] = [5.0, 8, 7, 4]
    route = core.Route(straight(10), m)
    assert route.maneuvers[0].exit_number == 4
    np.testing.assert_array_equal(route.maneuvers_array, m)


# ---- batch == single ------------------------------------------------------------------------

@pytest.mark.parametrize("noise", [False, True])
@pytest.mark.parametrize("hinted", [False, True])
def test_batch_equals_single_calls(noise, hinted):
    t = np.linspace(0, 3 * math.pi, 400)
    pts = np.stack([30 * np.cos(t), 30 * np.sin(t) + 0.5 * t], axis=1)
    route = core.Route(pts, [[40.0, 3, 5, 0], [120.0, 8, 7, 2], [200.0, 6, 2, 0]])
    rng = np.random.default_rng(0)
    s0 = rng.uniform(0, route.length, 60)
    xy = route.PointsAt(s0) + rng.normal(0, 1.0, (60, 2))
    poses = np.column_stack([xy, [route.YawAt(s) for s in s0] + rng.normal(0, 0.2, 60)])
    speeds = rng.uniform(-1, 20, 60)
    params = core.SngParams(num_points=8, spacing_m=5.0)
    params.noise.enabled = noise
    hints = s0 if hinted else None
    out = core.ComputeSngBatch(route, poses, speeds, params, s_hints=hints, noise_seed=100)
    for i in range(60):
        one = core.ComputeSng(route, poses[i], speeds[i], None if hints is None else hints[i],
                              params, 100 + i)
        np.testing.assert_array_equal(out["path"][i], one.path.points)
        np.testing.assert_array_equal(out["mask"][i], one.path.mask)
        assert out["s"][i] == one.localization.s
        assert out["lateral_offset"][i] == one.localization.lateral_offset
        assert out["heading_error"][i] == one.localization.heading_error
        assert out["off_route"][i] == one.localization.off_route
        assert out["current_action"][i] == int(one.tbt.current_action)
        assert out["distance_m"][i] == one.tbt.distance_m
        assert out["time_s"][i] == one.tbt.time_s
        assert out["next_action"][i] == int(one.tbt.next_action)
        assert out["hint"][i] == int(one.tbt.hint)
        assert out["exit_number"][i] == one.tbt.exit_number
        assert out["next_hint"][i] == int(one.tbt.next_hint)
        assert out["next_exit_number"][i] == one.tbt.next_exit_number
        assert out["command"][i] == int(one.command)
        assert out["text"][i] == one.text


# ---- hypothesis properties ------------------------------------------------------------------

@st.composite
def routes(draw, max_segments: int = 25):
    """A random polyline: segments 0.5-20 m, turning up to 0.4 rad at each vertex."""
    n = draw(st.integers(1, max_segments))
    x0 = draw(st.floats(-1e3, 1e3))
    y0 = draw(st.floats(-1e3, 1e3))
    yaw = draw(st.floats(-math.pi, math.pi))
    pts = [(x0, y0)]
    for _ in range(n):
        yaw += draw(st.floats(-0.4, 0.4))
        step = draw(st.floats(0.5, 20.0))
        pts.append((pts[-1][0] + step * math.cos(yaw), pts[-1][1] + step * math.sin(yaw)))
    return np.array(pts)


def arc_length(points: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def interpolate(points: np.ndarray, s: float) -> np.ndarray:
    """Independent reference: the point at arc length s along the polyline."""
    cum = arc_length(points)
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(points) - 2))
    t = (s - cum[i]) / (cum[i + 1] - cum[i])
    return points[i] + t * (points[i + 1] - points[i])


def distance_to_polyline(points: np.ndarray, p: np.ndarray) -> float:
    a, b = points[:-1], points[1:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * d - p, axis=1)))


def to_world(ego: np.ndarray, local: np.ndarray) -> np.ndarray:
    c, s = math.cos(ego[2]), math.sin(ego[2])
    return local @ np.array([[c, s], [-s, c]]) + ego[:2]


def ego_near(points: np.ndarray, s: float, lateral: float, dyaw: float) -> np.ndarray:
    route = core.Route(points, None)
    p = route.PointAt(s)
    yaw = route.YawAt(s)
    return np.array([p[0] - lateral * math.sin(yaw), p[1] + lateral * math.cos(yaw), yaw + dyaw])


@PROPERTY
@given(points=routes(), u=st.floats(0, 1), lateral=st.floats(-3, 3), dyaw=st.floats(-1, 1),
       n=st.integers(1, 16), spacing=st.floats(0.5, 20))
def test_path_points_lie_on_route_at_exact_spacing(points, u, lateral, dyaw, n, spacing):
    route = core.Route(points, None)
    s = u * route.length
    ego = ego_near(points, s, lateral, dyaw)
    path = core.ComputeNavigationPath(route, ego, s, n, spacing)
    world = to_world(ego, path.points)
    assert path.points.shape == (n, 2) and path.mask.shape == (n,)
    for i in range(n):
        si = s + (i + 1) * spacing
        if si <= route.length + 1e-9:
            assert path.mask[i] == 1
            assert distance_to_polyline(points, world[i]) <= 1e-9
            np.testing.assert_allclose(world[i], interpolate(points, si), rtol=0, atol=1e-9)
        else:
            assert path.mask[i] == 0
            np.testing.assert_allclose(world[i], points[-1], rtol=0, atol=1e-9)


@PROPERTY
@given(points=routes(), u=st.floats(0, 1), lateral=st.floats(-2, 2), dyaw=st.floats(-0.5, 0.5),
       theta=st.floats(-math.pi, math.pi), tx=st.floats(-500, 500), ty=st.floats(-500, 500),
       speed=st.floats(0, 30), hinted=st.booleans())
def test_rigid_motion_leaves_sng_unchanged(points, u, lateral, dyaw, theta, tx, ty, speed, hinted):
    length = float(arc_length(points)[-1])
    maneuvers = [[0.3 * length, 3, 1, 0], [0.6 * length, 8, 7, 2], [0.9 * length, 5, 1, 0]]
    s = u * length
    ego = ego_near(points, s, lateral, dyaw)
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    moved_points = points @ rot.T + [tx, ty]
    moved_ego = np.array([*(rot @ ego[:2] + [tx, ty]), ego[2] + theta])
    hint = s if hinted else None
    a = core.ComputeSng(core.Route(points, maneuvers), ego, speed, hint)
    b = core.ComputeSng(core.Route(moved_points, maneuvers), moved_ego, speed, hint)
    if abs(a.localization.s - b.localization.s) > 1e-6:
        # Only a pose within rounding of a tie between two segments may pick either.
        _, cost, second = reference_localize(points, ego)
        assert second - cost <= 1e-6
        return
    assert a.localization.s == pytest.approx(b.localization.s, abs=1e-6)
    assert a.localization.lateral_offset == pytest.approx(b.localization.lateral_offset, abs=1e-6)
    assert core.WrapAngle(a.localization.heading_error - b.localization.heading_error) == \
        pytest.approx(0.0, abs=1e-9)
    assert a.localization.off_route == b.localization.off_route
    np.testing.assert_allclose(a.path.points, b.path.points, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(a.path.mask, b.path.mask)
    # The current maneuver is the first at or after s: a pose within rounding of a maneuver's s
    # may pick either side of it (found by hypothesis: s = 0.9 L moved 32 m).
    if min(abs(a.localization.s - m[0]) for m in maneuvers) > 1e-6:
        assert a.tbt.current_action == b.tbt.current_action
        assert a.tbt.distance_m == pytest.approx(b.tbt.distance_m, abs=1e-6)
    # Text and command are discrete functions of the above: equal unless on a rounding boundary.
    lookahead = core.ComputeNavigationPath(core.Route(points, None), ego, a.localization.s, 1,
                                           20.0).points[0, 1]
    if abs(abs(lookahead) - 2.0) > 1e-6 and abs(a.localization.s - (length - 1e-6)) > 1e-6:
        assert a.command == b.command


@PROPERTY
@given(points=routes(), k=st.integers(0, 4), steps=st.integers(2, 40),
       lateral=st.floats(-1.5, 1.5))
def test_distance_to_current_maneuver_decreases_as_ego_advances(points, k, steps, lateral):
    length = float(arc_length(points)[-1])
    maneuvers = [[length * (j + 1) / (k + 1), 3 + j % 4, 1, 0] for j in range(k)]
    route = core.Route(points, maneuvers)
    hint = 0.0
    previous = None
    for j in range(steps + 1):
        s = length * j / steps
        ego = ego_near(points, s, lateral, 0.0)
        out = core.ComputeSng(route, ego, 10.0, hint)
        index = route.FirstManeuverAtOrAfter(out.localization.s)
        if previous is not None and index == previous[0] and out.localization.s > previous[2]:
            assert out.tbt.distance_m < previous[1]
        if previous is not None:
            assert index >= previous[0]  # progress never goes back to a passed maneuver
        previous = (index, out.tbt.distance_m, out.localization.s)
        hint = out.localization.s


@PROPERTY
@given(points=routes(), u=st.floats(0, 1), seed=st.integers(0, 2**63))
def test_noise_is_off_by_default_and_seeded(points, u, seed):
    route = core.Route(points, None)
    s = u * route.length
    ego = ego_near(points, s, 0.5, 0.1)
    clean = core.ComputeNavigationPath(route, ego, s)
    default = core.ComputeSng(route, ego, 5.0, s, core.SngParams(), seed)
    assert core.SngParams().noise.enabled is False
    params = core.SngParams()
    params.noise.enabled = True
    noisy = core.ComputeSng(route, ego, 5.0, s, params, seed)
    again = core.ComputeSng(route, ego, 5.0, s, params, seed)
    np.testing.assert_array_equal(noisy.path.points, again.path.points)
    assert not np.allclose(noisy.path.points, default.path.points, rtol=0, atol=1e-6)
    np.testing.assert_allclose(default.path.points,
                               core.ComputeNavigationPath(route, ego,
                                                          default.localization.s).points)
    assert clean.points.shape == noisy.path.points.shape


tbts = st.builds(
    lambda a, d, t, n, h, e, nh, ne: core.Tbt(
        current_action=core.Action(a), distance_m=d, time_s=t, next_action=core.Action(n),
        hint=core.Hint(h), exit_number=e if h == 7 else 0, next_hint=core.Hint(nh),
        next_exit_number=ne if nh == 7 else 0),
    st.integers(1, 8), st.floats(0, 1e6), st.one_of(st.floats(0, 1e6), st.floats(0, 1)),
    st.integers(1, 8), st.integers(1, 9), st.integers(1, 12), st.integers(1, 9),
    st.integers(1, 12))


@settings(max_examples=300, deadline=None)
@given(tbt=tbts)
def test_tbt_text_stays_in_vocabulary(tbt):
    vocab = set(core.TbtVocabulary())
    tokens = core.TbtTokens(core.TbtText(tbt))
    assert set(tokens) <= vocab
    assert tokens[-1] == "."


def test_paper_style_text():
    """The paper's example: current enter the roundabout, future turn left, supplementary take
    the third exit (joined to the maneuver it belongs to); on the ring the exit stays the
    current instruction with its distance until it is taken."""
    route = core.Route(straight(200), [[85.0, 8, 7, 3], [120.0, 1, 7, 3], [150.0, 3, 1, 0]])
    assert core.IsRoundaboutExit(route.maneuvers[1])
    out = core.ComputeSng(route, [50.0, 0.0, 0.0], 8.5)
    assert out.text == ("In 35 m (4 s), enter the roundabout and take the third exit. "
                        "Then turn left.")
    assert out.command == core.Command.kForward
    assert out.tbt.next_action == core.Action.kTurnLeft
    inside = core.ComputeSng(route, [100.0, 0.0, 0.0], 5.0)
    assert inside.text == "In 20 m (4 s), take the third exit. Then turn left."
    assert (inside.tbt.current_action, inside.tbt.hint, inside.tbt.exit_number) == (
        core.Action.kNone, core.Hint.kTakeRoundaboutExit, 3)
    assert core.ComputeSng(route, [119.5, 0.0, 0.0], 5.0).text.startswith("Now, take the third")
    after = core.ComputeSng(route, [121.0, 0.0, 0.0], 5.0)
    assert after.text == "In 30 m (6 s), turn left."
    batch = core.ComputeSngBatch(route, np.array([[50.0, 0, 0], [100.0, 0, 0]]),
                                 np.array([8.5, 5.0]))
    assert batch["text"] == [out.text, inside.text]
    assert batch["next_hint"].tolist() == [1, 1] and batch["next_exit_number"].tolist() == [0, 0]


def reference_localize(points: np.ndarray, ego: np.ndarray, weight: float = 1.0
                       ) -> tuple[float, float, float]:
    """Independent numpy version of the documented global localisation cost: (s, cost, 2nd)."""
    a, b = points[:-1], points[1:]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    t = np.clip(np.einsum("ij,ij->i", ego[:2] - a, u), 0.0, length)
    dist = np.linalg.norm(a + t[:, None] * u - ego[:2], axis=1)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    dh = np.abs((ego[2] - yaw + np.pi) % (2 * np.pi) - np.pi)
    cost = dist + weight * dh
    order = np.argsort(cost, kind="stable")
    cum = arc_length(points)
    second = cost[order[1]] if len(order) > 1 else np.inf
    return float(cum[order[0]] + t[order[0]]), float(cost[order[0]]), float(second)


@PROPERTY
@given(points=routes(max_segments=60), x=st.floats(-60, 60), y=st.floats(-60, 60),
       yaw=st.floats(-math.pi, math.pi), u=st.floats(0, 1))
def test_global_localisation_is_the_documented_best(points, x, y, yaw, u):
    route = core.Route(points, None)
    base = route.PointAt(u * route.length)
    ego = np.array([base[0] + x, base[1] + y, yaw])
    s_ref, cost, second = reference_localize(points, ego)
    loc = core.Localize(route, ego)
    # Where two different segments are within rounding of the same cost either may win.
    if second - cost > 1e-6:
        assert loc.s == pytest.approx(s_ref, abs=1e-9)
    assert abs(loc.lateral_offset) <= cost + 1e-9

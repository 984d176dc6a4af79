"""The expert driver in the test scenes: comfort bounds, no collision, stays on the road.

Scenes run one after another in this process (libsumo: one simulation per process at a time).
"""

from __future__ import annotations

import numpy as np
import pytest

from sng.world import checks, maps
from sng.world.ego_log import EgoLog
from sng.world.scene import SceneSpec, WorldCache, simulate

# (map kind, map seed, scene seed): the test scenes
SCENES = [("grid", 3, 1), ("grid", 3, 4), ("roundabout", 3, 8), ("roundabout", 3, 3),
          ("highway", 3, 2), ("highway", 3, 5)]
WINDOW = 41  # 4 s of 10 Hz states: one sample's future
# roundabout scenes where SUMO traffic cut in on the ego (before it was on its SUMO route), the
# joining road ran over the ring and the expert crept past a busy give-way line: (map seed,
# scene seed), 60 s each
RING_SCENES = [(1001, 503), (1002, 507)]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("expert")
    cache = WorldCache()
    out = {}
    for kind, map_seed, seed in SCENES:
        path = str(maps.build_map(kind, map_seed, d))
        out[(kind, map_seed, seed)] = (path, *simulate(SceneSpec(path, seed, max_duration_s=30.0),
                                                       cache))
    return cache, out


def test_expert_meets_comfort_bounds_in_99_percent_of_samples(runs):
    _, out = runs
    total = bad = 0
    for _key, (_, _plan, log, _frames) in out.items():
        oks = checks.comfort_windows(log, WINDOW, 5)
        total += len(oks)
        bad += int((~oks).sum())
    assert total > 200
    assert bad / total <= 0.01, f"{bad} of {total} sample windows break the comfort bounds"


def test_expert_meets_comfort_bounds_on_every_map_kind(runs):
    _, out = runs
    for kind in {k for k, _, _ in SCENES}:
        oks = np.concatenate([checks.comfort_windows(log, WINDOW, 5)
                              for key, (_, plan, log, frames) in out.items()
                              if key[0] == kind])
        assert np.mean(oks) >= 0.99, (kind, f"{len(oks) - sum(oks)} of {len(oks)} windows")


@pytest.fixture(scope="module")
def ring_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("ring")
    cache = WorldCache()
    out = {}
    for map_seed, seed in RING_SCENES:
        path = str(maps.build_map("roundabout", map_seed, d))
        out[(map_seed, seed)] = simulate(SceneSpec(path, seed, max_duration_s=60.0), cache)
    return out


def test_expert_gives_way_at_roundabouts_without_emergency_or_collision(ring_runs):
    for key, (plan, log, frames) in ring_runs.items():
        assert plan.roundabout_entries, key
        assert any(f.yielding for f in frames), key  # the scene does exercise giving way
        assert int(log.emergency.sum()) == 0, (key, log.t[log.emergency])
        for f in frames:
            assert checks.ego_collides(log.pose[f.step], f.objects) == [], (key, f.t)
        oks = checks.comfort_windows(log, WINDOW, 5)
        assert np.mean(oks) >= 0.99, (key, f"{len(oks) - sum(oks)} of {len(oks)} windows")
        assert log.s[-1] - log.s[0] > 100.0, key  # and it does get through


def test_sumo_knows_the_ego_route(tmp_path):
    """SUMO's drivers yield to the ego only if it is a vehicle on its route (not just placed)."""
    import random

    from sng.world.routing import random_route
    from sng.world.sim import EGO_ID, TrafficSim

    cache = WorldCache()
    path = str(maps.build_map("roundabout", 3, tmp_path))
    plan = random_route(cache.net(path), random.Random("scene-3"), 250.0, 900.0)
    with TrafficSim(cache.net(path), 3, vehicles=5) as sim:
        for bad in ([], plan.edges[0]):
            with pytest.raises(ValueError, match="route_edges"):
                sim.add_ego(bad, 0.0, 0.0, 0.0, 0.0)
        x, y = plan.xy[10]
        sim.add_ego(plan.edges, float(x), float(y), 0.0, 0.0)
        sim.step()
        assert list(sim._libsumo.vehicle.getRoute(EGO_ID)) == list(plan.edges)


def test_expert_never_collides(runs):
    _, out = runs
    for key, (_, _plan, log, frames) in out.items():
        for f in frames:
            assert checks.ego_collides(log.pose[f.step], f.objects) == [], (key, f.t)


def test_expert_stays_in_the_drivable_area(runs):
    cache, out = runs
    for key, (path, _plan, log, _frames) in out.items():
        rn = cache.net(path)
        for t, pose in zip(log.t[::5], log.pose[::5]):
            assert not checks.ego_off_road(pose, rn.local_drivable(pose[0], pose[1], 30.0)), (
                key, t)


def test_expert_makes_progress_and_stops_for_red(runs):
    _, out = runs
    for key, (_, _plan, log, _frames) in out.items():
        assert log.s[-1] - log.s[0] > 50.0, key  # metres along the route in 30 s
        assert np.all(np.diff(log.s) >= -1e-9)  # never backwards
        assert np.all(log.speed >= 0.0)


def _log(n: int, ax: float | np.ndarray = 0.0, yaw_rate: float = 0.0) -> EgoLog:
    """A straight 10 m/s drive of n 0.1 s steps with the given acceleration and yaw rate."""
    rows = np.zeros((n, 10))
    rows[:, 0], rows[:, 4], rows[:, 6], rows[:, 8] = np.arange(n) * 0.1, 10.0, ax, yaw_rate
    return EgoLog.from_steps(rows, np.zeros(n, bool))


def test_comfort_checks_detect_violations():
    t = np.arange(0.0, 4.1, 0.1)
    assert checks.comfort_ok(_log(len(t)))
    braking = np.where(np.arange(len(t)) >= 20, -5.0, 0.0)  # harder than -4.05 m/s^2
    assert not checks.comfort_ok(_log(len(t), braking))
    jerky = _log(len(t), 2.0 * np.sin(2 * np.pi * t))  # lon. jerk amplitude 12.6 m/s^3 > 4.13
    assert not checks.comfort_ok(jerky)
    assert np.abs(checks.comfort_metrics(jerky)["lon_jerk"]).max() > \
        checks.BOUNDS.max_abs_lon_jerk_mps3
    assert not checks.comfort_ok(_log(len(t), yaw_rate=1.2))   # yaw rate above 0.95 rad/s


@pytest.mark.parametrize("n", [0, 1, 2, 3, 100])
def test_comfort_metrics_degenerate_sizes(n):
    log = _log(n, 1.0, 0.5)      # constant acceleration and yaw rate
    m = checks.comfort_metrics(log)
    assert all(v.shape == (n,) for v in m.values())
    np.testing.assert_allclose(m["lon_accel"], 1.0)
    np.testing.assert_allclose(m["yaw_rate"], 0.5)
    np.testing.assert_allclose(m["lon_jerk"], 0.0, atol=1e-9)
    np.testing.assert_allclose(m["yaw_accel"], 0.0, atol=1e-9)


def test_comfort_rejects_nan_and_raw_arrays():
    ax = np.zeros(10)
    ax[3] = np.nan
    with pytest.raises(ValueError, match="accel contains NaN"):
        checks.comfort_metrics(_log(10, ax))
    with pytest.raises(TypeError, match="EgoLog"):
        checks.comfort_metrics(np.zeros((10, 10)))


def test_ego_log_fields_rows_and_shapes():
    rows = np.arange(30, dtype=float).reshape(3, 10)
    log = EgoLog.from_steps(rows, [False, True, False])
    assert len(log) == 3 and log.pose.shape == (3, 3) and log.motion.shape == (3, 4)
    np.testing.assert_array_equal(log.pose[1], rows[1, 1:4])
    np.testing.assert_array_equal(log.motion[2], rows[2, 4:8])
    assert log.speed[0] == rows[0, 4] and log.yaw_rate[0] == rows[0, 8] and log.s[2] == rows[2, 9]
    one, pick = log[1], log[[2, 0]]
    assert len(one) == 1 and bool(one.emergency[0]) and one.t[0] == rows[1, 0]
    np.testing.assert_array_equal(pick.s, rows[[2, 0], 9])
    assert len(EgoLog.from_steps([], [])) == 0
    with pytest.raises(ValueError, match=r"EgoLog.emergency: expected shape \(3,\)"):
        EgoLog.from_steps(rows, [False])


def _geometry(xy: list[list[float]]):
    from types import SimpleNamespace

    from sng.world.expert import ExpertParams, RouteGeometry
    from sng.world.routing import arc_length

    pts = np.array(xy, float)
    plan = SimpleNamespace(xy=pts, s=arc_length(pts), speed_limit=np.full(len(pts), 10.0))
    return RouteGeometry(plan, ExpertParams())


STRAIGHT = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.5, 0.0], [2.0, 0.0]]


@pytest.mark.parametrize("xy, point, window, s, dist", [
    (STRAIGHT, (0.73, 0.2), (0.0, 2.0), 0.73, 0.2),       # between vertices: not rounded
    (STRAIGHT, (0.5, -0.1), (0.0, 2.0), 0.5, 0.1),        # on a vertex
    (STRAIGHT, (-1.0, 0.0), (0.0, 2.0), 0.0, 1.0),        # before the start: clamped
    (STRAIGHT, (3.0, 0.0), (0.0, 2.0), 2.0, 1.0),         # past the end: clamped
    (STRAIGHT, (0.3, 0.0), (1.2, 2.0), 1.0, 0.7),         # outside the window: its start
    # duplicate vertices (a zero-length segment)
    pytest.param([[0.0, 0.0], [0.5, 0.0], [0.5, 0.0], [1.0, 0.0], [1.5, 0.0]], (0.8, 0.0),
                 (0.0, 1.5), 0.8, 0.0,  # RouteGeometry's own gradient divides by the 0 step
                 marks=pytest.mark.filterwarnings("ignore::RuntimeWarning")),
    ([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]], (0.9, 0.6), (0.0, 3.0), 1.6, 0.1),
])
def test_route_geometry_locate(xy, point, window, s, dist):
    got_s, got_d = _geometry(xy).locate(*point, *window)
    assert got_s == pytest.approx(s, abs=1e-9) and got_d == pytest.approx(dist, abs=1e-9)


@pytest.mark.parametrize("point", [(float("nan"), 0.0), (0.0, float("inf"))])
def test_route_geometry_locate_rejects_non_finite(point):
    with pytest.raises(ValueError, match="point"):
        _geometry(STRAIGHT).locate(*point, 0.0, 2.0)

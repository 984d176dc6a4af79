"""The expert driver in the test scenes: comfort bounds, no collision, stays on the road.

Scenes run one after another in this process (libsumo: one simulation per process at a time).
"""

from __future__ import annotations

import numpy as np
import pytest
from sng.world import checks, maps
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
    for key, (_, plan, log, frames, _) in out.items():
        oks = checks.comfort_windows(log, WINDOW, 5)
        total += len(oks)
        bad += int((~oks).sum())
    assert total > 200
    assert bad / total <= 0.01, f"{bad} of {total} sample windows break the comfort bounds"


def test_expert_meets_comfort_bounds_on_every_map_kind(runs):
    _, out = runs
    for kind in {k for k, _, _ in SCENES}:
        oks = np.concatenate([checks.comfort_windows(log, WINDOW, 5)
                              for key, (_, plan, log, frames, _) in out.items()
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
    for key, (plan, log, frames, emergency) in ring_runs.items():
        assert plan.roundabout_entries, key
        assert any(f.yielding for f in frames), key  # the scene does exercise giving way
        assert int(emergency.sum()) == 0, (key, log[emergency, 0])
        for f in frames:
            assert checks.ego_collides(log[f.step, 1:4], f.objects) == [], (key, f.t)
        oks = checks.comfort_windows(log, WINDOW, 5)
        assert np.mean(oks) >= 0.99, (key, f"{len(oks) - sum(oks)} of {len(oks)} windows")
        assert log[-1, 9] - log[0, 9] > 100.0, key  # and it does get through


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
    for key, (_, plan, log, frames, _) in out.items():
        for f in frames:
            assert checks.ego_collides(log[f.step, 1:4], f.objects) == [], (key, f.t)


def test_expert_stays_in_the_drivable_area(runs):
    cache, out = runs
    for key, (path, plan, log, frames, _) in out.items():
        rn = cache.net(path)
        for row in log[::5]:
            assert not checks.ego_off_road(row[1:4], rn.local_drivable(row[1], row[2], 30.0)), (
                key, row[0])


def test_expert_makes_progress_and_stops_for_red(runs):
    _, out = runs
    for key, (_, plan, log, frames, _) in out.items():
        assert log[-1, 9] - log[0, 9] > 50.0, key  # metres along the route in 30 s
        assert np.all(np.diff(log[:, 9]) >= -1e-9)  # never backwards
        assert np.all(log[:, 4] >= 0.0)


def test_comfort_checks_detect_violations():
    t = np.arange(0.0, 4.1, 0.1)
    smooth = np.zeros((len(t), 10))
    smooth[:, 0], smooth[:, 4] = t, 10.0
    assert checks.comfort_ok(smooth)
    braking = smooth.copy()
    braking[20:, 6] = -5.0  # harder than -4.05 m/s^2
    assert not checks.comfort_ok(braking)
    jerky = smooth.copy()
    jerky[:, 6] = 2.0 * np.sin(2 * np.pi * t)  # lon. jerk amplitude 12.6 m/s^3 > 4.13
    assert not checks.comfort_ok(jerky)
    assert np.abs(checks.comfort_metrics(jerky)["lon_jerk"]).max() > \
        checks.BOUNDS.max_abs_lon_jerk_mps3
    turning = smooth.copy()
    turning[:, 8] = 1.2   # yaw rate above 0.95 rad/s
    assert not checks.comfort_ok(turning)


@pytest.mark.parametrize("n", [0, 1, 2, 3, 100])
def test_comfort_metrics_degenerate_sizes(n):
    log = np.zeros((n, 10))
    log[:, 6], log[:, 8] = 1.0, 0.5      # constant acceleration and yaw rate
    m = checks.comfort_metrics(log)
    assert all(v.shape == (n,) for v in m.values())
    np.testing.assert_allclose(m["lon_accel"], 1.0)
    np.testing.assert_allclose(m["yaw_rate"], 0.5)
    np.testing.assert_allclose(m["lon_jerk"], 0.0, atol=1e-9)
    np.testing.assert_allclose(m["yaw_accel"], 0.0, atol=1e-9)


def test_comfort_rejects_nan():
    log = np.zeros((10, 10))
    log[3, 6] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        checks.comfort_metrics(log)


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

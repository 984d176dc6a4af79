"""The C++ plan tracker (sng._pdm, behind sng.eval.simulation) against the former numpy
implementation, kept here only as the reference (with nuPlan's actuator lag added; at time
constants 0 it is the former code step for step): random plans, speeds, initial actuator states
and tracker settings must give the same states within 1e-9."""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

from sng import _pdm
from sng.eval.config import TrackerConfig
from sng.eval.simulation import (
    Reference,
    initial_actuators,
    reference_from_plans,
    simulate,
    simulate_plans,
    tracker,
)
from sng.sample import FUTURE_POSES
from sng.vehicle import EGO, Vehicle

_GAIN_SPEEDS = np.linspace(0.0, 40.0, 81)  # [m/s] speeds of the LQR gain table


@lru_cache(maxsize=8)
def numpy_lqr_gains(cfg: TrackerConfig, wheel_base_m: float) -> np.ndarray:
    """The former sng.eval.simulation.lqr_gains (cached per configuration, as it was)."""
    q = np.diag([cfg.lat_q_offset, cfg.lat_q_heading])
    r = np.array([[cfg.lat_r_steer]])
    gains = np.zeros((len(_GAIN_SPEEDS), 2))
    dt = cfg.dt_s
    for i, v in enumerate(np.maximum(_GAIN_SPEEDS, 1.0)):
        a = np.array([[1.0, v * dt], [0.0, 1.0]])
        bm = np.array([[0.0], [v * dt / wheel_base_m]])
        p = q.copy()
        for _ in range(500):
            k = np.linalg.solve(r + bm.T @ p @ bm, bm.T @ p @ a)
            p_next = q + a.T @ p @ (a - bm @ k)
            if np.max(np.abs(p_next - p)) < 1e-10:
                p = p_next
                break
            p = p_next
        gains[i] = np.linalg.solve(r + bm.T @ p @ bm, bm.T @ p @ a)[0]
    return gains


def numpy_simulate(reference: Reference, speed_mps: np.ndarray | float, cfg: TrackerConfig,
                   ego: Vehicle, accel_mps2: np.ndarray | float = 0.0,
                   steer_rad: np.ndarray | float = 0.0) -> np.ndarray:
    """The former sng.eval.simulation.simulate plus the first-order actuator lag (nuPlan's
    KinematicBicycleModel: applied += dt / (dt + tau) (commanded - applied), from the initial
    accel_mps2 / steer_rad) and the feed-forward taken cfg.feedforward_preview_steps ahead;
    returns (6, B, N): x, y, yaw, v, accel, steer."""
    b, n = reference.x.shape
    dt = cfg.dt_s
    gains = numpy_lqr_gains(cfg, ego.wheel_base_m)
    v_step = float(_GAIN_SPEEDS[1] - _GAIN_SPEEDS[0])
    last = len(_GAIN_SPEEDS) - 1
    wb = ego.wheel_base_m
    lon_gain = cfg.lon_gain_per_s
    lon_pos_gain = lon_gain**2 / 4.0
    rx, ry, ryaw = reference.x.T.copy(), reference.y.T.copy(), reference.yaw.T.copy()
    rv, ra = reference.speed.T.copy(), reference.accel.T.copy()
    steer_ff = np.arctan(wb * reference.curvature.T)
    ahead = np.minimum(np.arange(n) + cfg.feedforward_preview_steps, n - 1)
    ra, steer_ff = ra[ahead], steer_ff[ahead]
    cos_r, sin_r = np.cos(ryaw), np.sin(ryaw)
    out = np.zeros((6, n, b))
    x, y, yaw, v, acc, steer = out
    v[0] = speed_mps
    applied_a = np.broadcast_to(np.asarray(accel_mps2, float), (b,)).copy()
    applied_d = np.broadcast_to(np.asarray(steer_rad, float), (b,)).copy()
    gain_a = dt / (dt + cfg.accel_time_constant_s)
    gain_d = dt / (dt + cfg.steering_time_constant_s)
    for k in range(n - 1):
        ex, ey = x[k] - rx[k], y[k] - ry[k]
        e_lon = cos_r[k] * ex + sin_r[k] * ey
        e_lat = cos_r[k] * ey - sin_r[k] * ex
        e_yaw = (yaw[k] - ryaw[k] + np.pi) % (2 * np.pi) - np.pi
        f = np.minimum(v[k] / v_step, last - 1e-9)
        j = f.astype(int)
        w = f - j
        g = gains[j] * (1 - w)[:, None] + gains[j + 1] * w[:, None]
        delta = steer_ff[k] - (g[:, 0] * e_lat + g[:, 1] * e_yaw)
        delta = np.minimum(np.maximum(delta, -ego.max_steer_rad), ego.max_steer_rad)
        a = ra[k] + lon_gain * (rv[k] - v[k]) - lon_pos_gain * e_lon
        if gain_a == 1.0 and gain_d == 1.0:  # no lag: the former code, operation for operation
            a = np.maximum(np.minimum(a, ego.max_accel_mps2),
                           np.maximum(ego.min_accel_mps2, -v[k] / dt))
        else:
            a = np.clip(a, ego.min_accel_mps2, ego.max_accel_mps2)
            applied_d = np.clip(applied_d + gain_d * (delta - applied_d), -ego.max_steer_rad,
                                ego.max_steer_rad)
            applied_a = applied_a + gain_a * (a - applied_a)
            a = np.maximum(np.minimum(applied_a, ego.max_accel_mps2),
                           np.maximum(ego.min_accel_mps2, -v[k] / dt))
            applied_a, delta = a, applied_d
        acc[k], steer[k] = a, delta
        x[k + 1] = x[k] + v[k] * np.cos(yaw[k]) * dt
        y[k + 1] = y[k] + v[k] * np.sin(yaw[k]) * dt
        yaw[k + 1] = yaw[k] + v[k] / wb * np.tan(delta) * dt
        v[k + 1] = v[k] + a * dt
    if n > 1:
        acc[-1], steer[-1] = acc[-2], steer[-2]
    return np.stack([np.ascontiguousarray(a.T) for a in out])


def random_plans(rng: np.random.Generator, b: int) -> tuple[np.ndarray, np.ndarray]:
    """Plans from standing to 20 m/s, curving both ways, some braking to a stop, some wiggling."""
    t = 0.5 * np.arange(1, FUTURE_POSES + 1)
    v = rng.uniform(0.0, 20.0, b)
    accel = rng.uniform(-5.0, 3.0, b)
    s = np.maximum(v[:, None] * t + 0.5 * accel[:, None] * t**2, 0.0)
    s = np.maximum.accumulate(s, axis=1)
    kappa = rng.uniform(-0.08, 0.08, b)[:, None]
    yaw = kappa * s + rng.normal(0.0, 0.05, (b, FUTURE_POSES))
    plans = np.stack([s * np.cos(0.5 * kappa * s), s * np.sin(0.5 * kappa * s), yaw], axis=-1)
    plans[..., :2] += rng.normal(0.0, 0.3, (b, FUTURE_POSES, 2))
    speed = np.where(rng.uniform(size=b) < 0.1, 0.0, v + rng.normal(0.0, 1.0, b).clip(-v, None))
    return plans, speed


STATE_NAMES = ("x", "y", "yaw", "speed", "accel", "steer")


NO_LAG = {"accel_time_constant_s": 0.0, "steering_time_constant_s": 0.0}


@pytest.mark.parametrize("seed", range(9))
def test_cpp_simulation_equals_numpy_reference(seed: int) -> None:
    """Seeds 0-2: default tracker (lag on); 3-5: random tuning and lag; 6-8: no lag (the former
    tracker: its initial actuator state must not matter)."""
    rng = np.random.default_rng(seed)
    lag = ({"accel_time_constant_s": float(rng.uniform(0.0, 0.5)),
            "steering_time_constant_s": float(rng.uniform(0.0, 0.2))} if seed < 6 else NO_LAG)
    cfg = TrackerConfig() if seed < 3 else TrackerConfig(
        dt_s=float(rng.uniform(0.05, 0.2)), lat_q_offset=float(rng.uniform(0.1, 5)),
        lat_q_heading=float(rng.uniform(0.1, 10)), lat_r_steer=float(rng.uniform(0.5, 5)),
        lon_gain_per_s=float(rng.uniform(0.5, 4)), **lag)
    ego = EGO if seed % 2 == 0 else replace(EGO, wheel_base_m=float(rng.uniform(2, 4)))
    if seed >= 3:
        ego = replace(ego, max_steer_rad=float(rng.uniform(0.3, 1.0)))
    plans, speed = random_plans(rng, 64)
    accel0 = rng.uniform(-6.0, 3.0, 64)
    steer0 = rng.uniform(-0.5, 0.5, 64)
    ref = reference_from_plans(plans, speed, cfg.dt_s, 40)
    expected = numpy_simulate(ref, speed, cfg, ego, accel0, steer0)
    got = simulate(ref, speed, cfg, ego, accel0, steer0)
    for name, exp in zip(STATE_NAMES, expected):
        np.testing.assert_allclose(getattr(got, name), exp, rtol=0, atol=1e-9, err_msg=name)
    if seed >= 6:  # no lag: exactly the former tracker, whatever the initial state
        former = numpy_simulate(ref, speed, cfg, ego)
        for name, exp in zip(STATE_NAMES, former):
            np.testing.assert_allclose(getattr(got, name), exp, rtol=0, atol=1e-9, err_msg=name)


def test_lag_smooths_a_pull_away_from_standing() -> None:
    """Issue 5's example: a standing ego whose plan pulls away with a 3 m/s^3 ramp. Without the
    lag (and from zero acceleration) the first step jumps to the plan's acceleration; with it the
    applied acceleration rises by dt / (dt + 0.2) of the command per step."""
    fine = np.arange(0.0, 4.0 + 1e-9, 1e-3)
    accel = np.minimum(3.0 * fine, 1.5)                      # 3 m/s^3 up to 1.5 m/s^2
    speed = np.concatenate([[0.0], np.cumsum(0.5 * (accel[1:] + accel[:-1]) * 1e-3)])
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * 1e-3)])
    s = dist[500::500]                                       # at t = 0.5, ..., 4 s
    plans = np.stack([s, np.zeros_like(s), np.zeros_like(s)], -1)[None]
    ego = EGO
    lagged = simulate_plans(plans, 0.0, TrackerConfig(), ego, 40)
    instant = simulate_plans(plans, 0.0, TrackerConfig(**NO_LAG), ego, 40)
    steps_a = np.diff(np.concatenate([[0.0], lagged.accel[0, :10]]))
    steps_i = np.diff(np.concatenate([[0.0], instant.accel[0, :10]]))
    assert np.abs(steps_a).max() < 0.7 * np.abs(steps_i).max()
    np.testing.assert_allclose(lagged.accel[0, 0], instant.accel[0, 0] / 3.0, rtol=0, atol=1e-12)


def test_initial_actuators_from_ego_state() -> None:
    ego = EGO
    states = np.array([
        [10.0, 0.0, 1.5, 2.0],     # turning left at 10 m/s: atan(2.7 * 2 / 100)
        [0.5, 0.0, -2.0, 3.0],     # below 1 m/s: no steering from ay
        [2.0, 0.0, 0.0, -40.0],    # would be atan(-27): clipped to the limit
        [10.0, 0.0, 1.5, 2.0],     # duplicate row
    ])
    accel, steer = initial_actuators(states, ego)
    np.testing.assert_array_equal(accel, [1.5, -2.0, 0.0, 1.5])
    np.testing.assert_allclose(steer, [np.arctan(0.054), 0.0, -ego.max_steer_rad,
                                       np.arctan(0.054)], rtol=0, atol=1e-15)
    a1, s1 = initial_actuators(states[0], ego)     # one (4,) state
    assert a1.shape == s1.shape == (1,)
    a0, s0 = initial_actuators(np.zeros((0, 4)), ego)
    assert a0.shape == s0.shape == (0,)
    bad = states.copy()
    bad[2, 3] = np.nan
    with pytest.raises(ValueError, match=r"ego_state\[2, 3\]"):
        initial_actuators(bad, ego)


@pytest.mark.parametrize("field", ["accel_time_constant_s", "steering_time_constant_s"])
@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf")])
def test_time_constants_are_validated(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=f"TrackerConfig.{field}"):
        TrackerConfig(**{field: value})
    params = _pdm.TrackerParams()
    setattr(params, field, value)
    with pytest.raises(ValueError, match=f"TrackerParams.{field}"):
        _pdm.Tracker(params)


def test_gain_table_equals_numpy_reference() -> None:
    for cfg, wb in [(TrackerConfig(), 2.7),
                    (TrackerConfig(lat_q_heading=0.5, lat_r_steer=4.0), 3.1)]:
        gains = tracker(cfg, replace(EGO, wheel_base_m=wb)).gains
        np.testing.assert_allclose(gains, numpy_lqr_gains(cfg, wb), rtol=0, atol=1e-12)


@pytest.mark.parametrize("b", [0, 1, 2, 3, 100])
def test_batch_sizes(b: int) -> None:
    plans, speed = random_plans(np.random.default_rng(b), b)
    cfg, ego = TrackerConfig(), EGO
    if b == 0:
        plans = np.zeros((0, FUTURE_POSES, 3))
    states = simulate_plans(plans, speed, cfg, ego, 40)
    assert states.x.shape == (b, 41)
    if b:
        ref = reference_from_plans(plans, speed, cfg.dt_s, 40)
        np.testing.assert_allclose(states.speed, numpy_simulate(ref, speed, cfg, ego)[3],
                                   rtol=0, atol=1e-9)


def test_duplicate_plans_give_identical_states() -> None:
    plans, speed = random_plans(np.random.default_rng(7), 1)
    states = simulate_plans(np.repeat(plans, 3, 0), np.repeat(speed, 3), TrackerConfig(),
                            EGO, 40)
    assert np.array_equal(states.poses()[0], states.poses()[2])


def test_nan_and_bad_input_raise_value_error() -> None:
    plans, speed = random_plans(np.random.default_rng(8), 2)
    cfg, ego = TrackerConfig(), EGO
    bad = plans.copy()
    bad[1, 3, 0] = np.nan
    with pytest.raises(ValueError, match=r"plans\[1, 3, 0\]"):
        simulate_plans(bad, speed, cfg, ego, 40)
    ref = reference_from_plans(plans, speed, cfg.dt_s, 40)
    with pytest.raises(ValueError, match=r"speed_mps\[0\]"):
        simulate(ref, np.array([np.nan, 1.0]), cfg, ego)
    with pytest.raises(ValueError, match=r"speed_mps\[1\]"):
        simulate(ref, np.array([1.0, -2.0]), cfg, ego)
    with pytest.raises(ValueError, match=r"steer_rad\[1\]"):
        simulate(ref, speed, cfg, ego, 0.0, np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match=r"accel_mps2 must be a scalar or have shape \(2,\)"):
        simulate(ref, speed, cfg, ego, np.zeros(3))
    ref.yaw[0, 5] = np.inf
    with pytest.raises(ValueError, match=r"reference.yaw\[0, 5\]"):
        simulate(ref, speed, cfg, ego)
    with pytest.raises(ValueError, match="wheel_base_m"):
        _pdm.Tracker(_pdm.TrackerParams(0.1, 1, 4, 2, 2, 0.7, 6, -10, -1.0))

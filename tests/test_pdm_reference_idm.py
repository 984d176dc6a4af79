"""The reference planner's IDM rollout in C++ (sng._pdm.IdmRollout, behind
ReferencePlanner.proposals) against the former numpy loop, kept here only as the reference:
random traffic, stop lines and settings must give the same arc lengths within 1e-9."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sng import _pdm
from sng.eval.config import ReferencePlannerConfig
from sng.eval.handmade import LANE_WIDTH_M, straight_road_scene, t_junction_scene, vehicle
from sng.eval.reference import ReferencePlanner, idm_params

INF = np.inf
DATA = Path(__file__).parent / "data" / "pdm_reference_proposals.npz"


def numpy_idm_accel(v, v0, gap, dv, cfg: ReferencePlannerConfig):
    """The former sng.eval.reference.idm_accel."""
    s_star = cfg.idm_min_gap_m + np.maximum(
        0.0, v * cfg.idm_time_headway_s
        + v * dv / (2.0 * np.sqrt(cfg.idm_max_accel_mps2 * cfg.idm_comfort_decel_mps2)))
    free = 1.0 - (v / np.maximum(v0, 0.1)) ** cfg.idm_exponent
    interact = (s_star / np.maximum(gap, 0.1)) ** 2
    return cfg.idm_max_accel_mps2 * (free - np.where(np.isfinite(gap), interact, 0.0))


def numpy_idm_rollout(speed, v0, offsets, rear, front, obj_speed, lat, half, stop_gap, front_m,
                      dt, cfg: ReferencePlannerConfig) -> np.ndarray:
    """The former loop of ReferencePlanner.proposals; (P, T+1) arc lengths."""
    num = len(v0)
    num_obj, n1 = rear.shape
    on_path = np.abs(lat[None] - offsets[:, None, None]) < half[None]
    s_ego = np.zeros(num)
    v = np.full(num, speed)
    s_hist = [s_ego]
    rows = np.arange(num)
    for t in range(n1 - 1):
        gap = np.full(num, np.inf)
        dv = np.zeros(num)
        if num_obj:
            nose = (s_ego + front_m)[:, None]
            ahead = on_path[:, :, t] & (front[None, :, t] > nose)
            g = np.where(ahead, np.maximum(rear[None, :, t] - nose, 0.0), np.inf)
            j = np.argmin(g, axis=1)
            gap = g[rows, j]
            dv = np.where(np.isfinite(gap), v - obj_speed[j, t], 0.0)
        line_gap = stop_gap - (s_ego + front_m)
        at_line = line_gap < gap
        gap = np.where(at_line, line_gap, gap)
        dv = np.where(at_line, v, dv)
        a = np.maximum(numpy_idm_accel(v, v0, gap, dv, cfg), -v / dt)
        s_ego = s_ego + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
        s_hist.append(s_ego)
    return np.stack(s_hist, 1)


def random_traffic(rng: np.random.Generator, num_obj: int, n1: int = 41):
    rear0 = rng.uniform(-20, 80, num_obj)
    vel = rng.uniform(0, 15, num_obj)
    t = 0.1 * np.arange(n1)
    rear = rear0[:, None] + vel[:, None] * t
    length = rng.uniform(3.5, 12.0, num_obj)[:, None]
    front = rear + length
    lat = rng.choice([-3.5, -1.0, 0.0, 0.4, 1.0, 3.5], num_obj)[:, None] + 0 * t
    half = np.full((num_obj, n1), 0.5 * (1.85 + 1.9) + 0.3)
    speed = np.broadcast_to(vel[:, None], (num_obj, n1)).copy()
    absent = rng.uniform(size=(num_obj, n1)) < 0.1        # objects missing at some steps
    rear[absent], front[absent], lat[absent], half[absent] = -INF, -INF, INF, np.nan
    speed[absent] = np.nan
    if num_obj > 1:  # duplicates: two objects in the same place
        rear[1], front[1], lat[1], half[1], speed[1] = rear[0], front[0], lat[0], half[0], speed[0]
    return rear, front, speed, lat, half


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("num_obj", [0, 1, 2, 12])
def test_cpp_rollout_equals_numpy_reference(seed: int, num_obj: int) -> None:
    rng = np.random.default_rng(100 * seed + num_obj)
    cfg = ReferencePlannerConfig() if seed < 4 else ReferencePlannerConfig(
        idm_min_gap_m=float(rng.uniform(0.5, 3)), idm_time_headway_s=float(rng.uniform(0.5, 2)),
        idm_max_accel_mps2=float(rng.uniform(0.5, 3)),
        idm_comfort_decel_mps2=float(rng.uniform(1, 4)), idm_exponent=float(rng.uniform(2, 5)))
    offsets = np.repeat(np.array(cfg.lateral_offsets_m), len(cfg.speed_fractions))
    v0 = np.tile(np.array(cfg.speed_fractions), len(cfg.lateral_offsets_m)) * 13.89
    speed = float(rng.uniform(0, 15))
    stop = float(rng.choice([INF, rng.uniform(5, 60)]))
    rear, front, obj_speed, lat, half = random_traffic(rng, num_obj)
    expected = numpy_idm_rollout(speed, v0, offsets, rear, front, obj_speed, lat, half, stop,
                                 3.7, 0.1, cfg)
    got = _pdm.IdmRollout(speed_mps=speed, desired_speed_mps=v0, lateral_offsets_m=offsets,
                          rear_s=rear, front_s=front, speed=obj_speed, lateral_m=lat,
                          half_width_m=half, stop_s=stop, front_m=3.7, dt_s=0.1, num_steps=40,
                          params=idm_params(cfg))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


def test_reference_proposals_equal_stored_numpy_values() -> None:
    """Whole reference planner: proposals equal those the numpy implementation computed before
    the rollout moved to C++ (tests/data/pdm_reference_proposals.npz, made by the same scenes)."""
    stored = np.load(DATA)
    rng = np.random.default_rng(3)
    scenes = {}
    for i in range(5):
        objs = [vehicle(50.0 + rng.uniform(-40, 80), rng.integers(0, 2) * LANE_WIDTH_M,
                        vx=rng.uniform(0, 14), object_id=k) for k in range(12)]
        scenes[f"idm{i}"] = straight_road_scene(f"idm{i}", speed_mps=float(rng.uniform(5, 14)),
                                                objects=objs)
    for left in (True, False):
        scenes[f"tj{int(left)}"] = t_junction_scene(left)
    assert sorted(scenes) == sorted(stored.files)
    for name, scene in scenes.items():
        np.testing.assert_allclose(ReferencePlanner().proposals(scene), stored[name], rtol=0,
                                   atol=1e-9, err_msg=name)


def test_bad_input_raises_value_error() -> None:
    cfg = ReferencePlannerConfig()
    none = np.zeros((0, 41))
    args = {"speed_mps": 5.0, "desired_speed_mps": np.ones(2), "lateral_offsets_m": np.zeros(2),
            "rear_s": none, "front_s": none, "speed": none, "lateral_m": none,
            "half_width_m": none, "stop_s": INF, "front_m": 3.7, "dt_s": 0.1, "num_steps": 40,
            "params": idm_params(cfg)}
    with pytest.raises(ValueError, match="speed_mps"):
        _pdm.IdmRollout(**{**args, "speed_mps": np.nan})
    with pytest.raises(ValueError, match=r"desired_speed_mps\[1\]"):
        _pdm.IdmRollout(**{**args, "desired_speed_mps": np.array([1.0, np.nan])})
    with pytest.raises(ValueError, match="lateral_offsets_m"):
        _pdm.IdmRollout(**{**args, "lateral_offsets_m": np.zeros(3)})
    with pytest.raises(ValueError, match="objects.front_s"):
        _pdm.IdmRollout(**{**args, "rear_s": np.zeros((1, 41)), "front_s": np.zeros((1, 40))})
    with pytest.raises(ValueError, match="idm_exponent|exponent"):
        idm_params(dataclasses.replace(cfg, idm_exponent=-1.0))

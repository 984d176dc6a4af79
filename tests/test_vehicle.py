"""One vehicle (cpp/vehicle/vehicle.h, sng.vehicle.EGO): every part that sizes or limits the ego
car reads it, and this test asks each of them."""

from __future__ import annotations

import inspect
import subprocess
from dataclasses import replace

import numpy as np
import pytest
from conftest import BIN

from sng import _pdm
from sng.eval.config import PdmConfig
from sng.eval.simulation import center_boxes, tracker
from sng.vehicle import EGO, Vehicle
from sng.world import checks
from sng.world.expert import ExpertParams
from sng.world.sim import TrafficSim


def test_the_vehicle_is_a_compact_car() -> None:
    assert (EGO.length_m, EGO.width_m, EGO.rear_overhang_m) == (4.6, 1.85, 0.9)
    assert EGO.rear_axle_to_center_m == pytest.approx(1.4)
    assert EGO.rear_axle_to_front_m == pytest.approx(3.7)
    meta = EGO.metadata()
    assert meta["length_m"] == EGO.length_m
    assert meta["rear_axle_to_center_m"] == EGO.rear_axle_to_center_m


@pytest.mark.parametrize("field, value", [("length_m", 0.0), ("width_m", float("nan")),
                                          ("rear_overhang_m", 5.0), ("min_accel_mps2", 1.0)])
def test_bad_values_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=f"Vehicle.{field}"):
        replace(EGO, **{field: value})


def test_the_world_drives_the_vehicle() -> None:
    p = ExpertParams()
    assert (p.ego_length, p.ego_width, p.rear_overhang) == (
        EGO.length_m, EGO.width_m, EGO.rear_overhang_m)
    sim_defaults = inspect.signature(TrafficSim).parameters
    assert (sim_defaults["ego_length"].default, sim_defaults["ego_width"].default,
            sim_defaults["rear_overhang"].default) == (
        EGO.length_m, EGO.width_m, EGO.rear_overhang_m)
    x, y, yaw, length, width = checks.ego_box(np.array([1.0, 2.0, 0.0]))
    assert (x, y, yaw, length, width) == pytest.approx(
        (1.0 + EGO.rear_axle_to_center_m, 2.0, 0.0, EGO.length_m, EGO.width_m))


def test_the_scorer_scores_the_vehicle() -> None:
    cfg = PdmConfig()
    assert cfg.ego is EGO
    box = center_boxes(np.array([0.0, 0.0, 0.0]), cfg.ego)
    np.testing.assert_allclose(box, [EGO.rear_axle_to_center_m, 0, 0, EGO.length_m, EGO.width_m])
    cpp = _pdm.TrackerParams()   # the C++ defaults read vehicle.h too
    assert (cpp.wheel_base_m, cpp.max_steer_rad, cpp.max_accel_mps2, cpp.min_accel_mps2) == (
        EGO.wheel_base_m, EGO.max_steer_rad, EGO.max_accel_mps2, EGO.min_accel_mps2)
    used = tracker(cfg.tracker, cfg.ego)
    assert used is tracker(cfg.tracker, EGO)
    assert isinstance(cfg.ego, Vehicle)


def test_the_runtime_checks_collisions_with_the_vehicle() -> None:
    out = subprocess.run([str(BIN / "sng_planner"), "--print-config"], capture_output=True,
                         text=True, check=True).stdout
    values = dict(line.split(" = ", 1) for line in out.splitlines()
                  if " = " in line and not line.startswith("#"))
    assert float(values["ego_length_m"]) == EGO.length_m
    assert float(values["ego_width_m"]) == EGO.width_m
    assert float(values["ego_rear_axle_to_center_m"]) == pytest.approx(
        EGO.rear_axle_to_center_m, abs=1e-12)

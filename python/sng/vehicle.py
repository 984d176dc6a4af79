"""The ego vehicle: its size and limits, one definition for the whole project.

The values live in C++ (``cpp/vehicle/vehicle.h``, ``sng::vehicle::kEgoVehicle``), bound as
``sng._vehicle``; the runtime's default parameters and the PDM tracker read the same header. The
world's SUMO ego car, the expert, the scorer's ego box and bicycle model, and the metadata of
every exported model read ``EGO`` here. Frame: the ego pose is the rear-axle centre, x forward.

    from sng.vehicle import EGO
    EGO.length_m, EGO.width_m, EGO.rear_axle_to_center_m
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from sng import _vehicle


@dataclass(frozen=True)
class Vehicle:
    """A car's size [m] and actuator limits (fields as ``sng::vehicle::VehicleParams``)."""

    length_m: float          # bumper to bumper
    width_m: float           # without mirrors
    height_m: float
    rear_overhang_m: float   # rear bumper -> rear axle
    wheel_base_m: float      # rear axle -> front axle (kinematic bicycle)
    max_steer_rad: float     # front-wheel steering limit
    max_accel_mps2: float    # actuator limit
    min_accel_mps2: float    # actuator limit, hardest braking (< 0)

    def __post_init__(self) -> None:
        for name in ("length_m", "width_m", "height_m", "wheel_base_m", "max_steer_rad",
                     "max_accel_mps2"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"Vehicle.{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.rear_overhang_m < self.length_m:
            raise ValueError(f"Vehicle.rear_overhang_m must be in [0, length_m = "
                             f"{self.length_m}), got {self.rear_overhang_m!r}")
        if not self.min_accel_mps2 < 0.0:
            raise ValueError(f"Vehicle.min_accel_mps2 must be < 0, got {self.min_accel_mps2!r}")

    @property
    def rear_axle_to_center_m(self) -> float:
        """[m] rear axle -> box centre along x."""
        return self.length_m / 2.0 - self.rear_overhang_m

    @property
    def rear_axle_to_front_m(self) -> float:
        """[m] rear axle -> front bumper along x."""
        return self.length_m - self.rear_overhang_m

    def metadata(self) -> dict[str, float]:
        """The block an exported model's metadata carries (``"vehicle"``)."""
        return {**asdict(self), "rear_axle_to_center_m": self.rear_axle_to_center_m}


def _from_cpp(v: _vehicle.VehicleParams) -> Vehicle:
    return Vehicle(v.length_m, v.width_m, v.height_m, v.rear_overhang_m, v.wheel_base_m,
                   v.max_steer_rad, v.max_accel_mps2, v.min_accel_mps2)


EGO = _from_cpp(_vehicle.kEgoVehicle)

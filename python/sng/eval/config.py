"""Every parameter of the evaluation in one place, with units and the reason for each value.

Values follow NAVSIM v1.1 / nuPlan where those publish one (docs/definitions.md, section 3); the
others are marked as this project's choice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from sng.comfort import ComfortBounds
from sng.vehicle import EGO, Vehicle


def _check(name: str, value: float, low: float, high: float = math.inf) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and low <= value <= high):
        raise ValueError(f"{name} must be a finite number in [{low}, {high}], got {value!r}")


@dataclass(frozen=True)
class TrackerConfig:
    """LQR lateral + proportional longitudinal tracker on a kinematic bicycle (project tuning),
    its commands applied through nuPlan's first-order actuator lag (KinematicBicycleModel). The
    car's wheel base and actuator limits are the vehicle's (PdmConfig.ego, sng.vehicle)."""

    dt_s: float = 0.1                 # simulation step, NAVSIM's 10 Hz
    lat_q_offset: float = 1.0         # LQR weight on lateral error [1/m^2]
    lat_q_heading: float = 4.0        # LQR weight on heading error [1/rad^2]
    lat_r_steer: float = 2.0          # LQR weight on steering [1/rad^2]
    lon_gain_per_s: float = 2.0       # speed error -> acceleration [1/s]
    # [s] low-pass time constants of the applied acceleration / steering angle behind the
    # commanded ones: nuPlan's KinematicBicycleModel (accel 0.2 s, steering 0.05 s), which NAVSIM
    # simulates; 0 = applied at once (this project's tracker before 2026-12-15)
    accel_time_constant_s: float = 0.2
    steering_time_constant_s: float = 0.05
    # steps ahead from which the feed-forward (reference acceleration and curvature) is taken:
    # about tau / dt, so that the lagged command arrives on time (NAVSIM's LQR tracker anticipates
    # over its 10-step horizon); 0 = the current step's (the tracker before 2026-12-15)
    feedforward_preview_steps: int = 2

    def __post_init__(self) -> None:
        _check("TrackerConfig.dt_s", self.dt_s, 1e-3, 1.0)
        _check("TrackerConfig.accel_time_constant_s", self.accel_time_constant_s, 0.0)
        _check("TrackerConfig.steering_time_constant_s", self.steering_time_constant_s, 0.0)
        if not (isinstance(self.feedforward_preview_steps, int)
                and 0 <= self.feedforward_preview_steps <= 100):
            raise ValueError("TrackerConfig.feedforward_preview_steps must be an int in [0, 100], "
                             f"got {self.feedforward_preview_steps!r}")


@dataclass(frozen=True)
class PdmConfig:
    """The PDM score (NAVSIM v1.1): PDMS = NC x DAC x (w_ttc TTC + w_ep EP + w_c C) / sum(w)."""

    ttc_weight: float = 5.0
    ep_weight: float = 5.0
    comfort_weight: float = 2.0
    horizon_s: float = 4.0                       # plan horizon scored (8 poses at 0.5 s)
    stopped_speed_mps: float = 5e-2              # nuPlan: a track or ego at or below is stopped
    ttc_min_speed_mps: float = 5e-3              # TTC not tested below this ego speed (NAVSIM)
    ttc_horizons_s: tuple[float, ...] = (0.0, 0.3, 0.6, 0.9)  # constant-velocity projections
    ep_min_progress_m: float = 5.0               # EP = 1 when the best progress is below this
    static_collision_score: float = 0.5          # NC for an at-fault hit of a static object
    ahead_angle_rad: float = math.radians(30.0)  # object "ahead": bearing within this of heading
    behind_angle_rad: float = math.radians(150.0)  # object "behind": bearing beyond this
    lane_half_width_m: float = 1.75              # lane corridor around a lane centerline (project)
    # Objects already overlapping the ego box at t = 0 are ignored by NC and TTC (project; NAVSIM's
    # scorer tests them, its PDM-Closed planner ignores them the same way): the world's SUMO
    # traffic sometimes overlaps the externally placed ego, which no plan can be blamed for.
    ignore_initial_overlaps: bool = True
    ego: Vehicle = EGO   # the ego's box (relative to its rear axle), wheel base and limits
    comfort: ComfortBounds = field(default_factory=ComfortBounds)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    # Savitzky-Golay window [steps] of the closed loop's Comfortness (Bench2Drive, derivatives of
    # driven poses: sng.eval.closed_loop); the PDM score's C uses NAVSIM's own filters
    # (sng.comfort.navsim_signals)
    comfort_filter_window: int = 7

    def __post_init__(self) -> None:
        for name in ("ttc_weight", "ep_weight", "comfort_weight"):
            _check(f"PdmConfig.{name}", getattr(self, name), 0.0)
        if self.ttc_weight + self.ep_weight + self.comfort_weight <= 0:
            raise ValueError("PdmConfig: the weights must not all be 0")
        _check("PdmConfig.horizon_s", self.horizon_s, 0.5, 10.0)
        _check("PdmConfig.static_collision_score", self.static_collision_score, 0.0, 1.0)
        if self.comfort_filter_window < 3 or self.comfort_filter_window % 2 == 0:
            raise ValueError(
                f"PdmConfig.comfort_filter_window must be odd and >= 3, got "
                f"{self.comfort_filter_window}")

    @property
    def num_steps(self) -> int:
        """Simulation steps over the horizon (40 at 10 Hz over 4 s)."""
        return round(self.horizon_s / self.tracker.dt_s)


@dataclass(frozen=True)
class ReferencePlannerConfig:
    """PDM-Closed-style reference: IDM along the route centerline at several offsets and speeds."""

    lateral_offsets_m: tuple[float, ...] = (-1.0, 0.0, 1.0)            # PDM-Closed's offsets
    speed_fractions: tuple[float, ...] = (0.2, 0.4, 0.6, 0.8, 1.0)     # of the speed limit
    default_speed_limit_mps: float = 13.89   # 50 km/h when the scene gives none (project)
    idm_min_gap_m: float = 1.0               # IDM s0
    idm_time_headway_s: float = 1.5          # IDM T
    idm_max_accel_mps2: float = 1.5          # IDM a (inside the comfort bound 2.40)
    idm_comfort_decel_mps2: float = 3.0      # IDM b
    idm_exponent: float = 4.0                # IDM delta
    lead_corridor_margin_m: float = 0.3      # extra half width when looking for a lead object
    stop_line_half_width_m: float = 1.75     # a red / yellow stop line this close to the route
    # centerline stops every proposal (PDM-Closed treats red lights as obstacles)
    stop_line_margin_m: float = 1.0          # the nose stops this far before the line

    def __post_init__(self) -> None:
        if not self.lateral_offsets_m or not self.speed_fractions:
            raise ValueError(
                "ReferencePlannerConfig: offsets and speed fractions must be non-empty")
        _check("ReferencePlannerConfig.default_speed_limit_mps", self.default_speed_limit_mps,
               0.1, 70.0)

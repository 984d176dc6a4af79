"""What a real car's localisation, perception and network do to the planner node's inputs, for
the closed loop through the node (sng.runtime.eval_planner.CppPlanner).

    noise = InputNoise.parse("realistic")            # a named level
    noise = InputNoise.parse("realistic,drop_prob=0.1")  # a level with fields changed
    with CppPlanner(model, noise=noise, noise_seed=0) as planner: ...

Each replan (2 Hz in sng.eval.closed_loop), before the messages are published:

- ego pose: x, y and yaw get a zero-mean Gaussian error that is correlated over time (AR(1),
  correlation time ``ego_correlation_s``; localisation errors drift, they do not jump every
  frame), speed vx an independent one;
- objects: each object is left out with probability ``object_miss_prob`` (a missed detection),
  the others get independent Gaussian errors on the centre, heading and velocity;
- traffic lights: each light is left out with probability ``light_miss_prob`` (not recognised:
  occluded, washed out);
- messages: the ego state, the object list, the traffic-light list and each camera image
  (front, and front_narrow for a model that reads it) are each lost with probability
  ``drop_prob`` (the node keeps the last one it got; a lost ego state means no plan this cycle:
  the car goes on with the last plan), and the object list, the light list and the images are
  the previous replan's (0.5 s older, with their own utime) with probability ``late_prob``.

``REALISTIC``: ego 0.2 m / 0.01 rad / 0.1 m/s (an INS with map matching), objects 0.3 m /
0.05 rad / 0.3 m/s with 5 % missed per frame (camera + radar fusion at tens of metres), 5 % of
the lights missed per frame, 5 % of messages lost, 10 % of object lists, light lists and images
one replan late. One seeded generator per route
(the route's scene seed and ``noise_seed``): the same seed gives the same noise, whatever routes
ran before.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from sng import sample as S


@dataclass(frozen=True)
class InputNoise:
    ego_xy_sigma_m: float = 0.0          # [m] std of the ego x and y error
    ego_yaw_sigma_rad: float = 0.0       # [rad] std of the ego heading error
    ego_speed_sigma_mps: float = 0.0     # [m/s] std of the ego vx error (independent per replan)
    ego_correlation_s: float = 2.0       # [s] correlation time of the pose error (> 0)
    object_xy_sigma_m: float = 0.0       # [m] std of each object's centre error
    object_yaw_sigma_rad: float = 0.0    # [rad] std of each object's heading error
    object_velocity_sigma_mps: float = 0.0  # [m/s] std of each object's vx, vy error
    object_miss_prob: float = 0.0        # [0, 1] an object missing from a list
    light_miss_prob: float = 0.0         # [0, 1] a traffic light missing from a list
    drop_prob: float = 0.0               # [0, 1] an ego state, object list or image lost
    late_prob: float = 0.0               # [0, 1] the object / light list, image one replan late

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"InputNoise.{f.name} must be a finite number >= 0, got {v!r}")
            if f.name.endswith("_prob") and v > 1:
                raise ValueError(f"InputNoise.{f.name} must be in [0, 1], got {v}")
        if self.ego_correlation_s <= 0:
            raise ValueError("InputNoise.ego_correlation_s must be > 0, got "
                             f"{self.ego_correlation_s}")

    @property
    def active(self) -> bool:
        return any(getattr(self, f.name) > 0 for f in fields(self) if f.name != "ego_correlation_s")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def parse(cls, text: str) -> InputNoise:
        """"none", "realistic", or either followed by ",field=value" items (or only items)."""
        base, items = cls(), [t.strip() for t in text.split(",") if t.strip()]
        if items and "=" not in items[0]:
            name = items.pop(0)
            if name not in LEVELS:
                raise ValueError(f"input noise: unknown level {name!r}; known: {sorted(LEVELS)}")
            base = LEVELS[name]
        known = {f.name for f in fields(cls)}
        changes = {}
        for item in items:
            key, _, value = item.partition("=")
            key = key.strip()
            if key not in known or not value.strip():
                raise ValueError(f"input noise: expected FIELD=VALUE with FIELD one of "
                                 f"{sorted(known)}, got {item!r}")
            try:
                changes[key] = float(value)
            except ValueError:
                raise ValueError(f"input noise: {key}: expected a number, got {value!r}") from None
        return replace(base, **changes)


REALISTIC = InputNoise(ego_xy_sigma_m=0.2, ego_yaw_sigma_rad=0.01, ego_speed_sigma_mps=0.1,
                       object_xy_sigma_m=0.3, object_yaw_sigma_rad=0.05,
                       object_velocity_sigma_mps=0.3, object_miss_prob=0.05,
                       light_miss_prob=0.05, drop_prob=0.05,
                       late_prob=0.1)
LEVELS = {"none": InputNoise(), "realistic": REALISTIC}


class NoisyInputs:
    """The per-route state of the noise: the generator, the correlated pose error, the last
    object list and image (for late delivery). ``reset(seed)`` at the start of every route."""

    def __init__(self, noise: InputNoise, seed: int = 0) -> None:
        self.noise = noise
        self.reset(seed)

    def reset(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self._pose_err = np.zeros(3)
        self._t: float | None = None
        self.previous: dict[str, object] = {}   # channel -> (utime, payload) published last

    def ego(self, t: float, pose: np.ndarray, vx: float) -> tuple[np.ndarray, float]:
        """Noisy (x, y, yaw) and vx at simulated time t [s]."""
        n = self.noise
        sigma = np.array([n.ego_xy_sigma_m, n.ego_xy_sigma_m, n.ego_yaw_sigma_rad])
        fresh = self.rng.standard_normal(3) * sigma
        if self._t is None:
            self._pose_err = fresh
        else:
            rho = math.exp(-max(t - self._t, 0.0) / n.ego_correlation_s)
            self._pose_err = rho * self._pose_err + math.sqrt(1.0 - rho * rho) * fresh
        self._t = t
        speed = vx + self.rng.standard_normal() * n.ego_speed_sigma_mps
        return np.asarray(pose, float) + self._pose_err, float(speed)

    def objects(self, objects: np.ndarray) -> np.ndarray:
        """(O', 10) rows: missed ones left out, the rest with noisy centre, heading, velocity."""
        n = self.noise
        arr = np.array(objects, dtype=float).reshape(-1, S.OBJECT_COLUMNS)
        keep = self.rng.random(len(arr)) >= n.object_miss_prob
        err = self.rng.standard_normal((len(arr), 5))
        arr[:, S.OBJ_X] += err[:, 0] * n.object_xy_sigma_m
        arr[:, S.OBJ_Y] += err[:, 1] * n.object_xy_sigma_m
        arr[:, S.OBJ_YAW] += err[:, 2] * n.object_yaw_sigma_rad
        arr[:, S.OBJ_VX] += err[:, 3] * n.object_velocity_sigma_mps
        arr[:, S.OBJ_VY] += err[:, 4] * n.object_velocity_sigma_mps
        return arr[keep]

    def traffic_lights(self, lights: np.ndarray) -> np.ndarray:
        """(n', 3) Scene.traffic_lights rows with the missed ones left out."""
        arr = np.asarray(lights, dtype=float).reshape(-1, 3)
        return arr[self.rng.random(len(arr)) >= self.noise.light_miss_prob]

    def dropped(self) -> bool:
        return bool(self.rng.random() < self.noise.drop_prob)

    def late(self) -> bool:
        return bool(self.rng.random() < self.noise.late_prob)

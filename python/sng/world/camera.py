"""Pinhole cameras on the ego and their projection (pure geometry, no rendering).

Frames: ego = rear-axle centre, x forward, y left, z up; camera = x right, y down, z forward
(OpenCV). A camera is mounted at (x, y, z) in the ego frame, turned by ``yaw`` [rad] (0 looks
forward, pi looks back, counter-clockwise) and pitched down by ``pitch`` [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# ego (x fwd, y left, z up) -> camera (x right, y down, z fwd) with no mounting rotation
_EGO_TO_CAM_AXES = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class Camera:
    name: str = "front"
    width: int = 512          # [px]
    height: int = 256         # [px]
    hfov_deg: float = 90.0    # [deg] horizontal field of view (sets fx = fy)
    x: float = 1.8            # [m] ego frame mounting position
    y: float = 0.0            # [m]
    z: float = 1.5            # [m]
    yaw: float = 0.0          # [rad] 0 forward, pi backward
    pitch: float = 0.05       # [rad] positive looks down

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"Camera.width/height must be > 0, got {self.width}x{self.height}")
        if not 1.0 < self.hfov_deg < 179.0:
            raise ValueError(f"Camera.hfov_deg must be in (1, 179), got {self.hfov_deg}")
        for name in ("x", "y", "z", "yaw", "pitch"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"Camera.{name} must be finite, got {getattr(self, name)}")

    @property
    def K(self) -> np.ndarray:
        f = self.width / 2.0 / math.tan(math.radians(self.hfov_deg) / 2.0)
        return np.array([[f, 0.0, self.width / 2.0], [0.0, f, self.height / 2.0],
                         [0.0, 0.0, 1.0]])

    def rotation_cam_from_ego(self) -> np.ndarray:
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        r_yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])  # mount in ego frame
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        # pitch down about the camera x axis (y down, z forward): the optical axis tilts
        # towards +y, so a level ray ahead appears above the image centre (y_c = -sin(pitch))
        r_pitch = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
        return r_pitch @ _EGO_TO_CAM_AXES @ r_yaw.T

    @property
    def extrinsics(self) -> np.ndarray:
        """(4, 4) camera-from-ego transform."""
        r = self.rotation_cam_from_ego()
        t = -r @ np.array([self.x, self.y, self.z])
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = r, t
        return m

    def cam_from_world(self, ego_pose: np.ndarray) -> np.ndarray:
        """(4, 4) camera-from-world transform for an ego rear-axle pose (x, y, yaw), ground z=0."""
        x, y, yaw = (float(v) for v in ego_pose)
        c, s = math.cos(yaw), math.sin(yaw)
        ego_from_world = np.eye(4)
        ego_from_world[:3, :3] = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        ego_from_world[:3, 3] = -ego_from_world[:3, :3] @ np.array([x, y, 0.0])
        return self.extrinsics @ ego_from_world

    def project_world(self, ego_pose: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) and depths (N,) of world points (N, 3); depth <= 0 is behind."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        m = self.cam_from_world(ego_pose)
        pc = pts @ m[:3, :3].T + m[:3, 3]
        z = pc[:, 2]
        uv = (pc @ self.K.T)[:, :2] / np.where(np.abs(z) < 1e-9, 1e-9, z)[:, None]
        return uv, z

    def project_ego(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels and depths of ego-frame points (N, 3)."""
        return self.project_world(np.zeros(3), pts)


FRONT_CAMERA = Camera()
REAR_CAMERA = Camera(name="rear", x=-0.9, z=1.4, yaw=math.pi, pitch=0.08)
# A narrow, level front camera beside the wide one, for what lies at stopping distance: 30 deg
# horizontal (15.3 deg vertical) at 256 x 128, so f = 478 px, mounted where the wide one is.
# At 35 m (stopping from 14 m/s) a traffic light's lamp (0.6 m) is 9 px across and a car (1.85
# m wide) 27 px as rendered, 5 and 14 px at a 128 x 64 model input (the wide camera: 5 and 17
# px at 512 x 256, 0 and 4 px at 128 x 64; tests/test_world_narrow_camera.py). Level (no
# pitch): the ground is seen from 11 m on, a light 3.2 m up is wholly in view from 12.5 m out.
# A quarter of the wide camera's pixels.
FRONT_NARROW_CAMERA = Camera(name="front_narrow", width=256, height=128, hfov_deg=30.0,
                             pitch=0.0)

# LCM channels the closed loop publishes the cameras on (both sng.image_t)
CHANNEL_FRONT = "CAMERA_FRONT"
CHANNEL_FRONT_NARROW = "CAMERA_FRONT_NARROW"

"""The narrow front camera: a light and a car at stopping distance are several pixels across.

Stopping from 14 m/s (50 km/h) at the expert's comfortable 2-4 m/s^2 takes 25-50 m; the
measurements are at 35 m ahead of the camera, on the frame as rendered (256 x 128) and on a
candidate model input of half that size (128 x 64, cv2.INTER_AREA). Rendered pixels, not
projected sizes: what a model would see.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sng.world.camera import FRONT_CAMERA, FRONT_NARROW_CAMERA
from sng.world.render import ASPHALT, CameraRenderer, TopDownRaster

DISTANCE_M = 35.0
MODEL_INPUT = (128, 64)  # (width, height) candidate model input for the narrow camera


def flat_raster() -> TopDownRaster:
    """A uniform asphalt plane: 0.5 m pixels, x -50..150, y -50..150."""
    return TopDownRaster.blank(-50.0, -50.0, 150.0, 150.0, 2.0, ASPHALT)


def _extent_px(mask: np.ndarray) -> tuple[int, int]:
    """(width, height) in pixels of the True region of a mask (0 if empty)."""
    cols, rows = np.nonzero(mask.any(axis=0))[0], np.nonzero(mask.any(axis=1))[0]
    if len(cols) == 0:
        return 0, 0
    return int(cols[-1] - cols[0] + 1), int(rows[-1] - rows[0] + 1)


def _red_lamp(img: np.ndarray) -> np.ndarray:
    """Pixels of a red lamp (RGB), including anti-aliased ones that are at least half red."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r > 120) & (r - g > 60) & (r - b > 60)


def _frames(camera, size: tuple[int, int] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(empty road, with a red light, with a car) at DISTANCE_M ahead of the camera."""
    ren = CameraRenderer(flat_raster(), camera)
    ego = np.zeros(3)
    x = camera.x + DISTANCE_M
    empty = ren.render(ego, np.zeros((0, 10)))
    light = ren.render(ego, np.zeros((0, 10)), np.array([[x, 0.0, 0.0]]))  # red (state 0)
    # a car whose rear is DISTANCE_M ahead: centre half a length further
    car = np.array([[x + 2.3, 0.0, 0.0, 4.6, 1.85, 1.5, 0.0, 0.0, 1, 0]])
    with_car = ren.render(ego, car)
    if size is not None:
        empty, light, with_car = (cv2.resize(f, size, interpolation=cv2.INTER_AREA)
                                  for f in (empty, light, with_car))
    return empty, light, with_car


def measure(camera, size: tuple[int, int] | None = None) -> dict[str, tuple[int, int]]:
    empty, light, car = _frames(camera, size)
    changed = np.abs(car.astype(int) - empty.astype(int)).sum(-1) > 30
    return {"lamp": _extent_px(_red_lamp(light)), "car": _extent_px(changed)}


def test_narrow_camera_geometry():
    cam = FRONT_NARROW_CAMERA
    assert (cam.width, cam.height, cam.hfov_deg) == (256, 128, 30.0)
    assert cam.K[0, 0] == pytest.approx(128 / np.tan(np.radians(15.0)))  # 477.7 px
    assert cam.extrinsics.shape == (4, 4) and cam.pitch == 0.0
    # it looks where the wide camera looks: the same point ahead projects to the centre column
    uv, z = cam.project_ego(np.array([[50.0, 0.0, cam.z]]))
    assert z[0] > 0 and uv[0, 0] == pytest.approx(cam.width / 2)


def test_light_and_car_at_stopping_distance_are_several_pixels_across():
    narrow, narrow_in = measure(FRONT_NARROW_CAMERA), measure(FRONT_NARROW_CAMERA, MODEL_INPUT)
    wide, wide_in = measure(FRONT_CAMERA), measure(FRONT_CAMERA, (128, 64))
    print(f"\nat {DISTANCE_M:.0f} m, (width, height) px: narrow 256x128 {narrow}, "
          f"narrow at 128x64 {narrow_in}, wide 512x256 {wide}, wide at 128x64 {wide_in}")
    # measured: narrow 256x128 lamp 9 px, car 27 px; at 128x64 lamp 5, car 14; the wide
    # camera: 5 and 17 px at 512x256, 0 (below the lamp threshold) and 4 px at 128x64
    # rendered frame: lamp ~9 px (f x 0.6 m / 35 m = 8.2, drawn as a disc of radius 4)
    assert narrow["lamp"][0] >= 7 and narrow["car"][0] >= 22
    # the candidate model input keeps them several pixels across
    assert narrow_in["lamp"][0] >= 3 and narrow_in["car"][0] >= 11
    # where the wide camera at the tiny model's input gives the lamp at most a pixel or two
    assert wide_in["lamp"][0] <= 2 and narrow_in["lamp"][0] >= 2 * max(wide_in["lamp"][0], 1)
    assert narrow_in["car"][0] >= 3 * wide_in["car"][0]


def test_narrow_camera_sees_the_light_from_about_10_m_on():
    """Level, 15.3 deg vertical: a light 3.2 m up is wholly in view from ~12.5 m, partly down
    to ~10.5 m, and out of the frame nearer (the wide camera covers what is closer)."""
    ren = CameraRenderer(flat_raster(), FRONT_NARROW_CAMERA)
    for d, visible in ((13.0, True), (60.0, True), (10.0, False)):
        img = ren.render(np.zeros(3), np.zeros((0, 10)),
                         np.array([[FRONT_NARROW_CAMERA.x + d, 0.0, 0.0]]))
        assert _red_lamp(img).any() == visible, d

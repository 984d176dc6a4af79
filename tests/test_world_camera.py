"""Pinhole projection and the OpenCV renderer of the traffic world."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from sng.world import maps
from sng.world.camera import FRONT_CAMERA, REAR_CAMERA, Camera
from sng.world.network import RoadNetwork
from sng.world.render import (
    ASPHALT,
    GRASS,
    MAX_RASTER_PX,
    CameraRenderer,
    MapRaster,
    TopDownRaster,
    render_bev,
)


def test_point_ahead_projects_to_principal_point():
    cam = Camera(pitch=0.0, z=1.5, x=2.0)
    uv, z = cam.project_ego(np.array([[12.0, 0.0, 1.5]]))
    assert z[0] == pytest.approx(10.0)
    assert uv[0] == pytest.approx([cam.width / 2, cam.height / 2])


@pytest.mark.parametrize("point,expected", [
    # 10 m ahead of the camera, 2 m left and 1 m up: u = cx - f * 0.2, v = cy - f * 0.1
    ((12.0, 2.0, 2.5), (256.0 - 256.0 * 0.2, 128.0 - 256.0 * 0.1)),
    ((22.0, -5.0, 1.5), (256.0 + 256.0 * 0.25, 128.0)),
])
def test_known_points_project_to_expected_pixels(point, expected):
    cam = Camera(width=512, height=256, hfov_deg=90.0, pitch=0.0, z=1.5, x=2.0)  # f = 256 px
    uv, _ = cam.project_ego(np.array([point]))
    assert uv[0] == pytest.approx(expected, abs=1e-6)


def test_world_projection_uses_ego_pose():
    cam = Camera(pitch=0.0, z=1.5, x=2.0)
    pose = np.array([100.0, 50.0, math.pi / 2])  # facing north
    uv, z = cam.project_world(pose, np.array([[100.0, 62.0, 1.5]]))  # 12 m north of the axle
    assert z[0] == pytest.approx(10.0)
    assert uv[0] == pytest.approx([cam.width / 2, cam.height / 2])


def test_pitch_moves_the_horizon_up_in_the_image():
    flat, down = Camera(pitch=0.0), Camera(pitch=0.1)
    p = np.array([[1000.0, 0.0, 1.5]])  # far away at camera height: on the horizon
    assert down.project_ego(p)[0][0, 1] < flat.project_ego(p)[0][0, 1]


def test_rear_camera_sees_behind():
    _, z_front = REAR_CAMERA.project_ego(np.array([[10.0, 0.0, 1.0]]))
    _, z_back = REAR_CAMERA.project_ego(np.array([[-10.0, 0.0, 1.0]]))
    assert z_back[0] > 0 > z_front[0]


@pytest.mark.parametrize("kwargs,field", [
    ({"width": 0}, "width"), ({"hfov_deg": 180.0}, "hfov_deg"), ({"pitch": math.nan}, "pitch"),
    ({"x": math.inf}, "x")])
def test_bad_camera_parameters(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Camera(**kwargs)


@pytest.fixture(scope="module")
def straight_world(tmp_path_factory):
    """The first generated grid's network and raster."""
    d = tmp_path_factory.mktemp("cam")
    rn = RoadNetwork(maps.build_map("grid", 1, d))
    return rn, MapRaster(rn)


def _on_lane(rn):
    lane = max((g for g in rn.lanes.values() if not g.internal), key=lambda g: len(g.shape)
               and np.linalg.norm(g.shape[-1] - g.shape[0]))
    a, b = lane.shape[0], lane.shape[-1]
    yaw = math.atan2(b[1] - a[1], b[0] - a[0])
    return np.array([a[0] + 5 * math.cos(yaw), a[1] + 5 * math.sin(yaw), yaw])


def test_rendered_box_lands_where_it_projects(straight_world):
    rn, raster = straight_world
    pose = _on_lane(rn)
    cam = Camera(pitch=0.0)
    r = CameraRenderer(raster, cam)
    d = 15.0
    obj = np.array([[pose[0] + d * math.cos(pose[2]), pose[1] + d * math.sin(pose[2]), pose[2],
                     4.5, 1.8, 1.5, 0.0, 0.0, 1.0, 0.0]])  # id 0: red body
    empty = r.render(pose, np.zeros((0, 10)))
    img = r.render(pose, obj)
    # the centre of the box's rear face: 15 - 2.25 m ahead of the axle, 0.75 m up
    uv, _ = cam.project_ego(np.array([[d - 2.25, 0.0, 0.75]]))
    u, v = (int(round(c)) for c in uv[0])
    assert np.abs(img[v, u].astype(int) - empty[v, u].astype(int)).sum() > 60
    # far to the side of the box the image is unchanged
    assert np.array_equal(img[v, 5], empty[v, 5])


def test_render_shows_road_below_and_sky_above(straight_world):
    rn, raster = straight_world
    img = CameraRenderer(raster, FRONT_CAMERA).render(_on_lane(rn), np.zeros((0, 10)))
    assert img.shape == (256, 512, 3) and img.dtype == np.uint8
    road = img[-5, 256].astype(int)   # just ahead of the car, RGB
    assert np.abs(road - np.array(ASPHALT[::-1])).sum() < 40
    sky = img[3, 256]
    assert sky[2] > sky[0]  # blue-ish (RGB)
    assert not np.array_equal(img[-5, 256], np.array(GRASS[::-1]))


def test_render_is_deterministic(straight_world):
    rn, raster = straight_world
    pose = _on_lane(rn)
    obj = np.array([[pose[0] + 20 * math.cos(pose[2]), pose[1] + 20 * math.sin(pose[2]), 0.3,
                     4.5, 1.8, 1.5, 0, 0, 1, 7]])
    lights = np.array([[pose[0] + 30 * math.cos(pose[2]), pose[1] + 30 * math.sin(pose[2]), 0]])
    r = CameraRenderer(raster, FRONT_CAMERA)
    assert np.array_equal(r.render(pose, obj, lights), r.render(pose, obj, lights))
    b = render_bev(raster, pose, obj)
    assert b.shape == (256, 256, 3)
    assert np.array_equal(b, render_bev(raster, pose, obj))


def test_boxes_behind_the_camera_are_skipped(straight_world):
    rn, raster = straight_world
    pose = _on_lane(rn)
    behind = np.array([[pose[0] - 10 * math.cos(pose[2]), pose[1] - 10 * math.sin(pose[2]),
                        pose[2], 4.5, 1.8, 1.5, 0, 0, 1, 3]])
    r = CameraRenderer(raster, FRONT_CAMERA)
    assert np.array_equal(r.render(pose, behind), r.render(pose, np.zeros((0, 10))))


def test_render_speed_smoke(straight_world):
    """Not a timing target (see python/benchmarks/world_render.py): renders stay well under 1 s."""
    rn, raster = straight_world
    r = CameraRenderer(raster, FRONT_CAMERA)
    t = time.perf_counter()
    r.render(_on_lane(rn), np.zeros((0, 10)))
    assert time.perf_counter() - t < 1.0


def test_top_down_raster_pixels_and_world_agree():
    r = TopDownRaster.blank(-10.0, -5.0, 30.0, 15.0, 2.0, GRASS)
    assert r.image.shape == (40, 80, 3) and (r.res, r.x0, r.y1) == (2.0, -10.0, 15.0)
    assert np.all(r.image == GRASS)
    pts = np.array([[-10.0, 15.0], [30.0, -5.0], [0.25, 2.5]])
    px = r.to_px(pts)
    np.testing.assert_allclose(px[:2], [[0.0, 0.0], [80.0, 40.0]])   # top left, bottom right
    back = (r.world_from_px() @ np.c_[px, np.ones(len(px))].T).T[:, :2]
    np.testing.assert_allclose(back, pts)
    assert r.to_px(np.zeros((2, 3, 2))).shape == (2, 3, 2)


def test_top_down_raster_caps_its_size_and_checks_its_frame():
    big = TopDownRaster.blank(0.0, 0.0, 10 * MAX_RASTER_PX, 10.0, 5.0, ASPHALT)
    assert big.image.shape[1] == MAX_RASTER_PX and big.res == pytest.approx(0.1)
    assert TopDownRaster.blank(3.0, 3.0, 3.0, 3.0, 5.0, ASPHALT).image.shape == (1, 1, 3)
    img = np.zeros((2, 2, 3), np.uint8)
    for res in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="TopDownRaster.res"):
            TopDownRaster(img, res, 0.0, 0.0)
    with pytest.raises(ValueError, match="corner"):
        TopDownRaster(img, 1.0, math.inf, 0.0)

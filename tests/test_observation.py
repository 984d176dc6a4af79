"""The one planner-visible Observation (sng.eval.planners) and the hand-made scene builder."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from training_data import make_sample

from sng.eval import handmade
from sng.eval.closed_loop import world_images
from sng.eval.planners import CAMERAS, Observation, sample_images


def test_public_view_hides_the_future_unless_privileged() -> None:
    scene = handmade.straight_road_scene("s", objects=[handmade.vehicle(70.0, 0.0, vx=5.0)])
    assert scene.expert is not None and scene.objects_future is not None
    public = Observation.from_scene(scene)
    assert public.expert is None and public.scene.expert is None
    # the public scene re-forecasts at constant velocity, not from the log
    np.testing.assert_allclose(public.scene.objects_future[0, :, 0],
                               70.0 + 5.0 * 0.5 * np.arange(1, 9))
    assert public.images == {} and public.t_s is None
    oracle = Observation.from_scene(scene, privileged=True)
    np.testing.assert_array_equal(oracle.expert, scene.expert)
    assert oracle.scene.expert is None


def test_sample_cameras_become_images() -> None:
    sample = make_sample("left", 20.0, ("turn",), 3, seed=1)
    obs = Observation.from_scene(handmade.straight_road_scene("s"), sample)
    assert set(obs.images) == {"front"} and obs.images["front"] == sample.image_front
    assert sample_images(sample) == {"front": sample.image_front}
    # explicit images win over the sample's; an open-loop sample has no simulated time
    rgb = np.zeros((4, 4, 3), np.uint8)
    obs = Observation.from_scene(handmade.straight_road_scene("s"), sample, images={"rear": rgb})
    assert list(obs.images) == ["rear"] and obs.t_s is None


def test_world_images_names_only_rendered_cameras() -> None:
    rgb = np.zeros((4, 4, 3), np.uint8)
    assert world_images(SimpleNamespace(image_front=None, image_front_narrow=None)) == {}
    got = world_images(SimpleNamespace(image_front=rgb, image_front_narrow=None))
    assert list(got) == ["front"] and set(got) <= set(CAMERAS)


@pytest.mark.parametrize("kwargs,match", [
    ({"images": {"side": b"x"}}, "unknown camera"),
    ({"t_s": float("nan")}, "t_s: must be finite"),
    ({"t_s": float("inf")}, "t_s: must be finite"),
])
def test_observation_rejects_bad_fields(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        Observation(handmade.straight_road_scene("s"), **kwargs)


@pytest.mark.parametrize("num_objects", [0, 1, 2, 3, 100])
def test_route_scene_on_the_runtime_routes(num_objects: int) -> None:
    xy, man = handmade.left_turn(turn_x=30.0, radius_m=20.0)
    cars = np.concatenate([handmade.stopped_car(10.0 + i, 6.0, i) for i in range(num_objects)]
                          or [np.zeros((0, 10))])
    scene = handmade.route_scene("turn", xy, man, (0.0, 0.0, 0.0), 7.0, cars)
    assert scene.objects.shape == (num_objects, 10) and scene.speed_mps == 7.0
    assert scene.drivable_area == [] and scene.maneuvers[0, 1] == 3   # Action.TURN_LEFT
    area = handmade.corridor(xy, 4.0)
    assert area.shape[1] == 2 and len(area) > 4


def test_route_scene_and_corridor_reject_bad_input() -> None:
    xy, man = handmade.straight_road()
    with pytest.raises(ValueError, match="ego_pose"):
        handmade.route_scene("bad", xy, man, (0.0, float("nan"), 0.0), 5.0)
    with pytest.raises(ValueError, match="route_xy"):
        handmade.route_scene("bad", xy[:1], man, (0.0, 0.0, 0.0), 5.0)
    for width in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="half_width_m"):
            handmade.corridor(xy, width)


def test_stopped_car_is_a_vehicle_row() -> None:
    np.testing.assert_array_equal(handmade.stopped_car(12.0, 3.0, 9)[0],
                                  handmade.vehicle(12.0, 3.0, object_id=9))
    assert handmade.arc_length(np.array([[0.0, 0.0], [3.0, 4.0]])).tolist() == [0.0, 5.0]

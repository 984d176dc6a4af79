"""sng.runtime.messages.InputPublisher: the one way an Observation becomes the node's input
messages (order, utimes, traffic lights from the scene, one JPEG encode per frame, noise)."""

from __future__ import annotations

import math

import numpy as np

import sng
from sng.eval import handmade
from sng.eval.planners import Observation
from sng.runtime import messages
from sng.runtime.input_noise import InputNoise, NoisyInputs


class FakeBus:
    def __init__(self) -> None:
        self.sent: list[tuple[str, bytes]] = []

    def publish(self, channel: str, data: bytes) -> None:
        self.sent.append((channel, data))

    def channels(self) -> list[str]:
        return [c for c, _ in self.sent]

    def last(self, channel: str, lcm_type):
        return lcm_type.decode(next(d for c, d in reversed(self.sent) if c == channel))


LANE_IN = np.array([[-20.0, 0.0], [10.0, 0.0], [40.0, 0.0]])     # east, ends at x = 40
LANE_CROSS = np.array([[43.0, -30.0], [43.0, -3.0]])              # north, ends at (43, -3)


def observation(lights: np.ndarray, lanes=(LANE_IN, LANE_CROSS), images=None) -> Observation:
    xy, man = handmade.straight_road()
    scene = handmade.route_scene("pub", xy, man, (0.0, 0.0, 0.0), 8.0,
                                 handmade.stopped_car(20.0, 6.0, 5))
    scene.traffic_lights = np.asarray(lights, float).reshape(-1, 3)
    scene.lanes = list(lanes)
    return Observation(scene, images=images or {}, t_s=0.0)


def route(xy=None):
    xy_, man = handmade.straight_road()
    return messages.route_msg(1, 1, xy_ if xy is None else xy, man)


def test_stop_line_yaw_is_the_direction_of_the_lane_ending_there():
    assert messages.stop_line_yaw(40.0, 0.0, [LANE_IN, LANE_CROSS]) == 0.0
    assert math.isclose(messages.stop_line_yaw(43.0, -3.0, [LANE_IN, LANE_CROSS]), math.pi / 2)
    assert messages.stop_line_yaw(43.5, -3.2, [LANE_IN, LANE_CROSS]) == math.pi / 2
    assert messages.stop_line_yaw(10.0, 0.0, [LANE_IN]) is None    # a lane passes, none ends
    assert messages.stop_line_yaw(40.0, 0.0, []) is None
    assert messages.stop_line_yaw(40.0, 0.0, [np.array([[40.0, 0.0]])]) is None  # one point


def test_publishes_every_input_once_with_one_utime_and_the_ego_state_last():
    bus = FakeBus()
    rgb = handmade.synthetic_camera_image(64, 32)
    pub = messages.InputPublisher(bus)
    obs = observation([[40.0, 0.0, 0], [43.0, -3.0, 2], [90.0, 9.0, 1]],
                      images={"front": rgb, "front_narrow": rgb})
    assert pub.publish(123, obs, route())
    assert bus.channels() == ["ROUTE", "OBJECTS", "TRAFFIC_LIGHTS", "CAMERA_FRONT",
                              "CAMERA_FRONT_NARROW", "EGO_STATE"]
    lights = bus.last("TRAFFIC_LIGHTS", sng.traffic_light_list_t)
    assert lights.utime == 123
    # the third light has no lane ending at it: its direction is unknown, it is left out
    assert [(tl.id, tl.state, tl.x, tl.y, tl.width) for tl in lights.lights] == [
        (1, sng.traffic_light_t.STATE_RED, 40.0, 0.0, messages.STOP_LINE_WIDTH_M),
        (2, sng.traffic_light_t.STATE_GREEN, 43.0, -3.0, messages.STOP_LINE_WIDTH_M)]
    assert [tl.yaw for tl in lights.lights] == [0.0, math.pi / 2]
    for channel, t in (("OBJECTS", sng.object_list_t), ("CAMERA_FRONT", sng.image_t),
                       ("EGO_STATE", sng.ego_state_t)):
        assert bus.last(channel, t).utime == 123, channel
    assert bus.last("CAMERA_FRONT_NARROW", sng.image_t).camera_name == "front_narrow"
    # the same lights again: the same ids; a new stop line gets the next id
    pub.publish(124, observation([[43.0, -3.0, 1], [40.0, 0.0, 1]]), route())
    again = bus.last("TRAFFIC_LIGHTS", sng.traffic_light_list_t)
    assert [(tl.id, tl.state) for tl in again.lights] == [
        (2, sng.traffic_light_t.STATE_YELLOW), (1, sng.traffic_light_t.STATE_YELLOW)]
    pub.publish(125, observation([[40.0, 0.0, 0]], lanes=[LANE_IN[:, :] + [0.0, 5.0],
                                                          np.array([[0, 5.0], [40.0, 5.0]])]),
                route())
    assert bus.last("TRAFFIC_LIGHTS", sng.traffic_light_list_t).num_lights == 0


def test_a_fixed_frame_is_encoded_once_and_a_missing_front_camera_gets_the_fallback():
    bus = FakeBus()
    rgb = handmade.synthetic_camera_image(64, 32)
    fallback = messages.image_msg(0, rgb=handmade.synthetic_camera_image(32, 16))
    pub = messages.InputPublisher(bus, fallback_image=fallback)
    pub.publish(1, observation([], images={"front": rgb}), route())
    pub.publish(2, observation([], images={"front": rgb}), route())
    a, b = [sng.image_t.decode(d) for c, d in bus.sent if c == "CAMERA_FRONT"]
    assert (a.utime, b.utime) == (1, 2) and a.data == b.data
    other = rgb.copy()
    other[0, 0] = 255 - other[0, 0]
    pub.publish(3, observation([], images={"front": other}), route())
    assert bus.last("CAMERA_FRONT", sng.image_t).data != a.data
    pub.publish(4, observation([]), route())
    sent = bus.last("CAMERA_FRONT", sng.image_t)
    assert (sent.utime, sent.width, sent.data) == (4, 32, fallback.data)


def test_noise_misses_lights_and_drops_or_delays_the_light_list():
    obs = observation([[40.0, 0.0, 0]])
    bus = FakeBus()
    pub = messages.InputPublisher(bus, noise=NoisyInputs(InputNoise(light_miss_prob=1.0)))
    pub.publish(1, obs, route())
    assert bus.last("TRAFFIC_LIGHTS", sng.traffic_light_list_t).num_lights == 0
    bus = FakeBus()
    pub = messages.InputPublisher(bus, noise=NoisyInputs(InputNoise(late_prob=1.0)))
    pub.publish(1, obs, route())
    pub.publish(2, obs, route())
    assert [sng.traffic_light_list_t.decode(d).utime for c, d in bus.sent
            if c == "TRAFFIC_LIGHTS"] == [1, 1]   # the second replan sent the first's list
    bus = FakeBus()
    pub = messages.InputPublisher(bus, noise=NoisyInputs(InputNoise(drop_prob=1.0)))
    assert not pub.publish(1, obs, route())       # the ego state was lost: no plan
    assert bus.channels() == ["ROUTE"]


def test_realistic_noise_names_its_light_miss_level():
    assert InputNoise.parse("realistic").light_miss_prob == 0.05
    assert InputNoise.parse("realistic,light_miss_prob=0.2").light_miss_prob == 0.2

"""The light channels from Python (sng.features.light_channels, FeatureBuilder.build(lights=...)):
shape, values on a hand-computed straight route, errors, and the "lights" key of built inputs."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

pytest.importorskip("sng._features", reason="feature library bindings not built")

from sng import core, features, vehicle
from sng.models import preset
from sng.models.tokenizer import PRE_TOKENIZER_RULE

TABLE = {"max_tokens": 24, "bos": 2, "eos": 3, "pad": 0, "unk": 1,
         "pre_tokenizer": PRE_TOKENIZER_RULE, "words": {"In": [4], "m": [5]}}
NOSE_M = vehicle.EGO.rear_axle_to_center_m + 0.5 * vehicle.EGO.length_m
RED, YELLOW, GREEN = features.LIGHT_RED, features.LIGHT_YELLOW, features.LIGHT_GREEN


def straight() -> core.Route:
    """East along y = 0 from x = 0 to x = 200, a point every metre."""
    return core.Route(np.array([[x, 0.0] for x in range(201)], float), np.zeros((0, 4)))


def test_constants_match_the_wire_codes() -> None:
    from sng import traffic_light_t  # lcm-gen's Python output (the build folder)

    assert features.LIGHT_CHANNELS == 4
    assert (features.LIGHT_UNKNOWN, RED, YELLOW, GREEN) == (
        traffic_light_t.STATE_UNKNOWN, traffic_light_t.STATE_RED, traffic_light_t.STATE_YELLOW,
        traffic_light_t.STATE_GREEN)


def test_red_light_ahead_by_hand() -> None:
    # rear axle at s = 10; the stop line at x = 40, 0.5 m left: 30 - NOSE_M ahead of the nose
    c = features.light_channels(straight(), 10.0, np.array([[40.0, 0.5, RED]]))
    assert c.dtype == np.float32 and c.shape == (4,)
    np.testing.assert_allclose(c, [1, 0, 0, (30.0 - NOSE_M) / 80.0], rtol=1e-6)
    # explicit parameters: nose 4 m, range 60 m: (40 - 14) / 60
    c = features.light_channels(straight(), 10.0, np.array([[40.0, -1.0, YELLOW]]), range_m=60.0,
                                lateral_m=1.5, nose_offset_m=4.0)
    np.testing.assert_allclose(c, [0, 1, 0, 26.0 / 60.0], rtol=1e-6)
    # lists work like arrays; nearest wins; beside the road, behind and unknown skipped
    lights = [[70.0, 0.0, GREEN], [30.0, 0.0, 0], [35.0, 3.0, RED], [5.0, 0.0, RED],
              [50.0, 0.0, YELLOW], [np.nan, 0.0, RED]]
    np.testing.assert_allclose(features.light_channels(straight(), 10.0, lights),
                               [0, 1, 0, (40.0 - NOSE_M) / 80.0], rtol=1e-6)


def test_no_light_ahead() -> None:
    none = [0, 0, 0, 1]
    np.testing.assert_array_equal(features.light_channels(straight(), 10.0, np.zeros((0, 3))), none)
    # at the axle, under the bonnet, beyond the range, past the route's end
    for x in (10.0, 12.0, 10.0 + 80.0 + NOSE_M + 0.5, 250.0):
        np.testing.assert_array_equal(
            features.light_channels(straight(), 10.0, np.array([[x, 0.0, RED]])), none)


def test_bad_lights_raise_value_error_naming_lights() -> None:
    route = straight()
    for bad in (np.zeros(3), np.zeros((2, 2)), np.zeros((1, 3, 1)), "red"):
        with pytest.raises(ValueError, match=r"^lights: expected an \(n, 3\)"):
            features.light_channels(route, 0.0, bad)
    for code in (4.0, -1.0, 1.5, np.nan):
        with pytest.raises(ValueError, match=rf"lights\[1, 2\]: color code {code}"):
            features.light_channels(route, 0.0, np.array([[40.0, 0.0, RED], [40.0, 0.0, code]]))
    with pytest.raises(ValueError, match="light_params.range_m"):
        features.light_channels(route, 0.0, np.zeros((0, 3)), range_m=0.0)
    with pytest.raises(ValueError, match="light_params.lateral_m"):
        features.light_channels(route, 0.0, np.zeros((0, 3)), lateral_m=50.0)
    with pytest.raises(ValueError, match="s_ego"):
        features.light_channels(route, float("nan"), np.zeros((0, 3)))


def _builder(metadata_extra: dict | None = None) -> features.FeatureBuilder:
    meta = features.model_metadata(preset("tiny"))
    return features.FeatureBuilder(meta | (metadata_extra or {}), TABLE)


def test_build_returns_lights_when_given_or_read() -> None:
    pose, motion = np.array([10.0, 0.0, 0.0]), np.zeros(4)
    lights = np.array([[40.0, 0.5, RED]])
    want = [1, 0, 0, (30.0 - NOSE_M) / 80.0]
    plain = _builder()
    assert not plain.reads_lights and "lights" not in plain.build(straight(), pose, motion)
    f = plain.build(straight(), pose, motion, s_hint=10.0, lights=lights)
    assert f["lights"].dtype == np.float32 and f["lights"].shape == (4,)
    np.testing.assert_allclose(f["lights"], want, rtol=1e-6)
    # a model that reads lights: always the key, [0, 0, 0, 1] without a list
    spec = {"input_spec": {"inputs": [{"name": "ego"}, {"name": "lights"}]}}
    reads = _builder(spec)
    assert reads.reads_lights and reads.light_params["range_m"] == 80.0
    np.testing.assert_array_equal(reads.build(straight(), pose, motion)["lights"], [0, 0, 0, 1])
    np.testing.assert_allclose(reads.build(straight(), pose, motion, lights=lights)["lights"],
                               want, rtol=1e-6)
    # the metadata's "lights" block sets the parameters; pickling keeps them
    custom = _builder({**spec, "lights": {"range_m": 50.0}})
    np.testing.assert_allclose(custom.build(straight(), pose, motion, lights=lights)["lights"],
                               [1, 0, 0, (30.0 - NOSE_M) / 50.0], rtol=1e-6)
    again = pickle.loads(pickle.dumps(custom))
    assert again.reads_lights and again.light_params["range_m"] == 50.0
    with pytest.raises(ValueError, match="metadata.json.lights.range_m"):
        _builder({"lights": {"range_m": -1.0}})
    with pytest.raises(ValueError, match=r"lights\[0, 2\]"):
        plain.build(straight(), pose, motion, lights=np.array([[40.0, 0.5, 7.0]]))

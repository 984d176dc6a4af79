"""sng.features (the C++ feature builder from Python): inputs, errors, pickling, counterfactuals."""

from __future__ import annotations

import pickle

import cv2
import numpy as np
import pytest

pytest.importorskip("sng._features", reason="feature library bindings not built")

from sng import core, features
from sng.models import preset
from sng.models.tokenizer import PRE_TOKENIZER_RULE

TABLE = {"max_tokens": 24, "bos": 2, "eos": 3, "pad": 0, "unk": 1,
         "pre_tokenizer": PRE_TOKENIZER_RULE,
         "words": {w: [4 + i] for i, w in enumerate(
             ["In", "m", "(", "s", ")", ",", ".", "turn", "left", "right", "keep", "Then",
              "enter", "the", "roundabout", "and", "take", "third", "exit", "lane"])}}


def left_turn() -> core.Route:
    """East 40 m, then north 60 m; a left turn at s = 40 m with a left-turn-lane hint."""
    pts = [[x, 0.0] for x in range(41)] + [[40.0, y] for y in range(1, 61)]
    return core.Route(np.array(pts, float), np.array([[40.0, 3, 5, 0]]))


@pytest.fixture(scope="module")
def builder() -> features.FeatureBuilder:
    return features.FeatureBuilder.from_model_config(preset("tiny"), TABLE)


def _jpeg(h: int = 256, w: int = 512) -> bytes:
    rgb = np.random.default_rng(0).integers(0, 256, (h, w, 3), dtype=np.uint8)
    return cv2.imencode(".jpg", rgb)[1].tobytes()


def test_build_shapes_and_values(builder) -> None:
    f = builder.build(left_turn(), np.array([30.0, 0.0, 0.0]), np.array([3.0, 4.0, 0.5, 0.0]),
                      s_hint=30.0, image=_jpeg())
    assert f["text"] == "In 10 m (2 s), enter the left turn lane and turn left."  # hypot = 5
    assert f["tbt_ids"].dtype == np.int64 and f["tbt_ids"].shape == (24,)
    assert f["tbt_mask"].dtype == np.bool_ and f["tbt_mask"].sum() == 19  # 17 words + bos + eos
    assert f["path"].dtype == np.float32 and f["path"].shape == (4, 2)
    assert f["path_mask"].tolist() == [1, 1, 1, 1] and f["command"] == int(core.Command.kLeft)
    np.testing.assert_array_equal(f["ego"], np.float32([3, 4, 0.5, 0]))
    assert f["image"].shape == (3, 64, 128) and f["image"].dtype == np.float32
    assert isinstance(f["sng"], core.Sng) and f["sng"].localization.s == pytest.approx(30.0)
    assert "image" not in builder.build(left_turn(), np.array([30.0, 0, 0]), np.zeros(4))
    assert features.tbt_speed_mps(np.array([3.0, 4.0, 0.0, 0.0])) == 5.0


def test_rgb_arrays_and_cached_decodes_give_the_same_image(builder) -> None:
    data = _jpeg()
    spec = builder.metadata["image_preprocessing"]
    cached = features.decode_resize(data, spec)
    args = (left_turn(), np.array([5.0, 0, 0]), np.zeros(4))
    a = builder.build(*args, image=data)["image"]
    b = builder.build(*args, image=cached)["image"]
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, features.normalize(cached, features.image_spec(spec)))


@pytest.mark.parametrize("kwargs,message", [
    ({"ego_pose": np.zeros(2)}, "ego_pose: expected a \\(3,\\)"),
    ({"ego_state": np.array([np.nan, 0, 0, 0])}, "ego_state.vx: nan"),
    ({"image": b"not an image"}, "image: 12 bytes"),
    ({"image": np.zeros((4, 4), np.uint8)}, "image: expected \\(H, W, 3\\) uint8"),
    ({"image": np.zeros((4, 4, 3), np.float32)}, "image: expected \\(H, W, 3\\) uint8"),
    ({"counterfactual": "flip"}, "counterfactual: expected"),
])
def test_bad_input_is_named(builder, kwargs: dict, message: str) -> None:
    args = {"route": left_turn(), "ego_pose": np.zeros(3), "ego_state": np.zeros(4), **kwargs}
    with pytest.raises(ValueError, match=message):
        builder.build(**args)


def test_bad_metadata_and_table_are_named() -> None:
    meta = features.model_metadata(preset("tiny"))
    with pytest.raises(ValueError, match="path.num_points"):
        features.FeatureBuilder({**meta, "path": {"num_points": 0, "spacing_m": 10}}, TABLE)
    with pytest.raises(ValueError, match="pre_tokenizer"):
        features.FeatureBuilder(meta, {**TABLE, "pre_tokenizer": "whitespace"})
    with pytest.raises(ValueError, match="interpolation"):
        features.image_spec({**meta["image_preprocessing"], "interpolation": "cubic"})


def test_builder_pickles_and_noise_follows_the_seed(builder) -> None:
    noisy = features.FeatureBuilder.from_model_config(preset("tiny"), TABLE, path_noise=True)
    again = pickle.loads(pickle.dumps(noisy))
    args = (left_turn(), np.array([5.0, 0, 0]), np.zeros(4), 5.0, None)
    p7 = noisy.build(*args, noise_seed=7)["path"]
    np.testing.assert_array_equal(p7, again.build(*args, noise_seed=7)["path"])
    assert not np.array_equal(p7, noisy.build(*args, noise_seed=8)["path"])
    np.testing.assert_array_equal(builder.build(*args, noise_seed=7)["path"],
                                  builder.build(*args, noise_seed=8)["path"])


def test_counterfactuals(builder) -> None:
    args = (left_turn(), np.array([30.0, 0.0, 0.0]), np.array([5.0, 0, 0, 0]), 30.0, _jpeg())
    base = builder.build(*args)
    assert features.COUNTERFACTUALS == ("none", "mirror", "mirror_path", "mirror_text",
                                        "swap_command")
    right = "In 10 m (2 s), enter the right turn lane and turn right."
    for name, path, text, command in (("none", False, False, False),
                                      ("mirror", True, True, True),
                                      ("mirror_path", True, False, False),
                                      ("mirror_text", False, True, False),
                                      ("swap_command", False, False, True)):
        f = builder.build(*args, counterfactual=name)
        want_path = base["path"] * np.float32([1, -1]) if path else base["path"]
        np.testing.assert_array_equal(f["path"], want_path)
        assert f["text"] == (right if text else base["text"]), name
        assert (f["tbt_ids"] != base["tbt_ids"]).any() == text, name
        assert f["command"] == (int(core.Command.kRight) if command else base["command"]), name
        np.testing.assert_array_equal(f["image"], base["image"])
        np.testing.assert_array_equal(f["path_mask"], base["path_mask"])
        assert f["sng"].localization.s == base["sng"].localization.s


def test_counterfactual_keeps_a_roundabout(builder) -> None:
    route = core.Route(np.array([[x, 0.0] for x in range(200)], float),
                       np.array([[50.0, 8, 7, 3], [90.0, 1, 7, 3], [150.0, 3, 1, 0]]))
    f = builder.build(route, np.array([15.0, 0, 0]), np.array([8.75, 0, 0, 0]),
                      counterfactual="mirror_text")
    assert f["text"] == ("In 35 m (4 s), enter the roundabout and take the third exit. "
                         "Then turn right.")
    tbt = core.Tbt(current_action=core.Action.kKeepLeft, distance_m=1.0, time_s=1.0,
                   hint=core.Hint.kEnterRightTurnLane)
    m = features.MirrorTbt(tbt)
    assert (m.current_action, m.hint) == (core.Action.kKeepRight, core.Hint.kEnterLeftTurnLane)

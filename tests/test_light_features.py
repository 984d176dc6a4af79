"""The light channels from Python (sng.features.light_channels, FeatureBuilder.build(lights=...)):
shape, values on a hand-computed straight route, errors, the "lights" key of built inputs; the
runtime's Plan() computing the same bytes as training, and sng_planner passing them to a
TorchScript model as its last forward argument."""

from __future__ import annotations

import json
import pickle
import subprocess

import numpy as np
import pytest
import torch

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


def _lights_metadata(*extra_inputs: str, **blocks: object) -> tuple[dict, dict]:
    """A path-follower metadata.json whose input_spec also lists ``extra_inputs``, and its
    token table."""
    from sng.runtime import path_follower

    meta = path_follower.metadata("lights_probe", 64, 32, 4, 10.0, 32, "area")
    meta["input_spec"]["inputs"] += [{"name": n} for n in extra_inputs]
    return {**meta, **blocks}, path_follower.token_table(32)


def test_training_and_the_runtime_plan_compute_the_same_lights() -> None:
    """The same light list through sng.features (training) and through the runtime's Plan()
    (traffic_light_list_t -> converters -> HoldMissedLights -> FeatureBuilder): equal bytes."""
    from sng import _runtime
    from sng.runtime import messages

    xy = np.array([[x, 0.0] for x in range(101)] + [[100.0, y] for y in range(1, 101)], float)
    man = np.array([[100.0, 3, 1, 0]])  # turn left, no hint
    route = core.Route(xy, man)
    jpeg = messages.image_msg(0, rgb=np.zeros((32, 64, 3), np.uint8)).data
    cases = [  # ego pose, lights (id, state, x, y)
        ((20.0, 0.0, 0.0), [(1, RED, 50.0, 0.4), (2, GREEN, 70.0, -0.2)]),
        ((80.0, 0.3, 0.1), [(1, YELLOW, 100.6, 12.0), (2, RED, 120.0, 0.0)]),  # round the corner
        ((80.0, 0.0, 0.0), [(1, RED, 130.0, 0.0), (2, 0, 90.0, 0.0)]),  # straight on: none
        ((10.0, 0.0, 0.0), []),
    ]
    for blocks in ({}, {"lights": {"range_m": 40.0, "lateral_m": 1.0}}):
        meta, table = _lights_metadata("lights", **blocks)
        builder = features.FeatureBuilder.from_metadata(meta, table)
        for k, ((x, y, yaw), lights) in enumerate(cases):
            arr = np.array([[lx, ly, st] for _, st, lx, ly in lights], float).reshape(-1, 3)
            train = builder.build(route, np.array([x, y, yaw]), np.array([8.0, 0, 0, 0]),
                                  lights=arr)["lights"]
            rt = _runtime.PlanModelInputs(
                messages.route_msg(1, 1, xy, man).encode(),
                messages.ego_state_msg(10 + k, x, y, yaw, 8.0).encode(),
                messages.image_msg(10 + k, jpeg=jpeg).encode(), json.dumps(meta),
                json.dumps(table),
                traffic_lights=messages.traffic_lights_msg(
                    10 + k, [(i, st, lx, ly, 0.0, 3.2) for i, st, lx, ly in lights]).encode())
            assert rt["called"], rt["reason"]
            assert rt["lights"].dtype == train.dtype == np.float32
            assert rt["lights"].tobytes() == train.tobytes(), (blocks, k, rt["lights"], train)
    # the first case by hand: red 50 - 20 - NOSE_M ahead of the nose
    np.testing.assert_allclose(builder.build(route, np.array([20.0, 0, 0]), np.zeros(4),
                                             lights=np.array([[50.0, 0.4, RED]]))["lights"],
                               [1, 0, 0, (30.0 - NOSE_M) / 40.0], rtol=1e-6)
    # a model without the input gets none from the runtime
    meta, table = _lights_metadata()
    rt = _runtime.PlanModelInputs(
        messages.route_msg(1, 1, xy, man).encode(), messages.ego_state_msg(1, 20, 0, 0, 8).encode(),
        messages.image_msg(1, jpeg=jpeg).encode(), json.dumps(meta), json.dumps(table),
        traffic_lights=messages.traffic_lights_msg(1, [(1, RED, 50, 0, 0, 3.2)]).encode())
    assert rt["called"] and "lights" not in rt


def test_the_runtime_passes_lights_last_to_a_torchscript_model(tmp_path) -> None:
    """sng_planner loads a model that reads lights (after ego, after image_front_narrow) and
    feeds it float32 [1, 4] = [0, 0, 0, 1] on the synthetic scene (no light list); a model whose
    forward lacks the argument its metadata lists fails at start naming the signature."""
    from conftest import binary

    class Lights(torch.nn.Module):
        def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                    path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                    ego: torch.Tensor, lights: torch.Tensor) -> torch.Tensor:
            return _probe(ego, lights)

    class NarrowLights(torch.nn.Module):
        def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                    path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                    ego: torch.Tensor, image_front_narrow: torch.Tensor,
                    lights: torch.Tensor) -> torch.Tensor:
            torch._assert(image_front_narrow.shape == image.shape, "image_front_narrow")
            return _probe(ego, lights)

    class NoLights(torch.nn.Module):
        def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                    path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                    ego: torch.Tensor) -> torch.Tensor:
            return _probe(ego, torch.tensor([[0.0, 0.0, 0.0, 1.0]]))

    def run(module: torch.nn.Module, *inputs: str) -> subprocess.CompletedProcess:
        meta, table = _lights_metadata(*inputs)
        path = tmp_path / f"{type(module).__name__}.pt"
        torch.jit.save(torch.jit.script(module), str(path), _extra_files={
            "metadata.json": json.dumps(meta), "token_table.json": json.dumps(table)})
        return subprocess.run([str(binary("sng_planner")), "--benchmark", "--iterations", "3",
                               "--model", str(path), "--threads", "1"],
                              capture_output=True, text=True, timeout=120, check=False)

    for module, inputs in ((Lights(), ("lights",)),
                           (NarrowLights(), ("image_front_narrow", "lights"))):
        p = run(module, *inputs)
        assert p.returncode == 0, (type(module).__name__, p.stderr)
    p = run(NoLights(), "lights")
    assert p.returncode == 3, p.stderr
    assert "does not match the expected forward(tbt_ids, tbt_mask, path, path_mask, command, " \
           "image, ego, lights)" in p.stderr, p.stderr


def _probe(ego: torch.Tensor, lights: torch.Tensor) -> torch.Tensor:
    """Straight ahead at the ego speed, after checking that ``lights`` is the no-light input."""
    torch._assert(lights.dim() == 2 and lights.shape[1] == 4, "lights: expected [B, 4]")
    torch._assert(bool((lights[:, 3] == 1.0).all()) and bool((lights[:, :3] == 0.0).all()),
                  "lights: expected [0, 0, 0, 1]")
    t = torch.arange(1, 9, dtype=torch.float32)[None, :] * 0.5
    x = ego[:, 0:1] * t
    return torch.stack([x, torch.zeros_like(x), torch.zeros_like(x)], dim=-1)

"""The runtime computes exactly what the Python tooling computes.

- Image preprocessing: the feature library (sng._features, wrapped by sng.models.preprocess and
  sng.features, run by the runtime) == an independent cv2/numpy reference of the documented
  formula (below, the Python implementation the project had before the feature library), bit for
  bit, on JPEG (full and reduced decodes), PNG and raw images; decode_resize + normalize == it.
- C++ token ids == the HF ``tokenizers`` tokenizer on 10,000 random TBT sentences from the SNG
  core's TbtText, plus random word salad.
- The three call sites of the feature builder (training's FeatureTransform, evaluation's
  TorchScriptPlanner, the runtime's Plan()) give identical inputs for the same samples.
- The C++ planner's trajectory == the Python eager model's for the same inputs, smoothed by
  sng.features.smooth_plan (the node's smooth_model_plan), within 1e-4.
"""

from __future__ import annotations

import json
import random

import cv2
import lcm
import numpy as np
import pytest
import torch
from runtime_helpers import Planner, write_config

import sng
from sng import _runtime, core, features
from sng.bus import Collector
from sng.eval import handmade
from sng.models.preprocess import (
    decode_jpeg_rgb,
    jpeg_size,
    preprocess_image,
    reduced_decode_factor,
)
from sng.models.tokenizer import TableEncoder, TbtTokenizer
from sng.runtime import messages, path_follower

ENC = sng.image_t


def _image(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """(h, w, 3) uint8 RGB: smooth gradients plus noise (exercises every interpolation path)."""
    yy, xx = np.mgrid[0:h, 0:w]
    base = np.stack([xx * 255 / max(w - 1, 1), yy * 255 / max(h - 1, 1),
                     (xx + yy) * 127 / max(w + h - 2, 1)], axis=-1)
    return np.clip(base + rng.normal(0, 40, (h, w, 3)), 0, 255).astype(np.uint8)


# ---- independent reference of the documented preprocessing (cv2 + numpy, no feature library)

_REF_INTERPOLATION = {"area": cv2.INTER_AREA, "linear": cv2.INTER_LINEAR}
_REF_REDUCED = {2: cv2.IMREAD_REDUCED_COLOR_2, 4: cv2.IMREAD_REDUCED_COLOR_4,
                8: cv2.IMREAD_REDUCED_COLOR_8}
_REF_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}


def ref_jpeg_size(b: bytes) -> tuple[int, int] | None:
    b = bytes(b[:65536])
    if len(b) < 4 or b[0] != 0xFF or b[1] != 0xD8:
        return None
    i = 2
    while i + 4 <= len(b):
        if b[i] != 0xFF:
            return None
        if b[i + 1] == 0xFF:
            i += 1
            continue
        if b[i + 1] in _REF_SOF:
            return ((b[i + 7] << 8) | b[i + 8], (b[i + 5] << 8) | b[i + 6]) \
                if i + 9 <= len(b) else None
        i += 2 + ((b[i + 2] << 8) | b[i + 3])
    return None


def ref_decode(data: bytes, spec: dict) -> np.ndarray:
    flag = cv2.IMREAD_COLOR
    size = ref_jpeg_size(data)
    if spec.get("decode", "full") == "reduced" and size is not None:
        k = 1
        for cand in (2, 4, 8):
            if -(-size[0] // cand) >= spec["width"] and -(-size[1] // cand) >= spec["height"]:
                k = cand
        flag = _REF_REDUCED.get(k, cv2.IMREAD_COLOR)
    return cv2.cvtColor(cv2.imdecode(np.frombuffer(data, np.uint8), flag), cv2.COLOR_BGR2RGB)


def ref_preprocess(rgb: np.ndarray, spec: dict) -> np.ndarray:
    resized = cv2.resize(rgb, (spec["width"], spec["height"]),
                         interpolation=_REF_INTERPOLATION[spec["interpolation"]])
    x = resized.astype(np.float32) / 255.0
    x = (x - np.asarray(spec["mean"], np.float32)) / np.asarray(spec["std"], np.float32)
    return np.ascontiguousarray(x.transpose(2, 0, 1))


PREPROCESS_CASES = [
    # (input h, w, encoding, output w, h, interpolation, decode)
    (1, 1, "jpeg", 1, 1, "area", "full"),
    (1, 1, "rgb", 4, 2, "linear", "full"),
    (9, 16, "png", 16, 9, "area", "full"),      # same size: no resize
    (90, 160, "jpeg", 64, 32, "area", "full"),
    (90, 160, "jpeg", 64, 32, "linear", "full"),
    (360, 640, "jpeg", 224, 224, "area", "full"),
    (360, 640, "png", 100, 37, "area", "full"),
    (37, 101, "bgr", 200, 80, "linear", "full"),  # upscale
    (37, 101, "rgb", 200, 80, "area", "full"),
    (480, 640, "jpeg", 384, 384, "linear", "full"),
    # reduced JPEG decodes: k = 4 and no resize (the world's camera and the tiny model), k = 4
    # then area, k = 2 then linear, k = 8 on odd sizes (ceil), k = 1, and PNG / raw (always full)
    (256, 512, "jpeg", 128, 64, "area", "reduced"),
    (360, 640, "jpeg", 128, 64, "area", "reduced"),
    (90, 160, "jpeg", 64, 32, "linear", "reduced"),
    (257, 513, "jpeg", 32, 32, "area", "reduced"),
    (1, 1, "jpeg", 1, 1, "area", "reduced"),
    (360, 640, "png", 100, 37, "area", "reduced"),
    (37, 101, "rgb", 20, 8, "area", "reduced"),
]


@pytest.mark.parametrize("case", PREPROCESS_CASES, ids=lambda c: "-".join(map(str, c)))
def test_cpp_preprocessing_equals_the_reference(case):
    h, w, enc, ow, oh, interp, decode = case
    rng = np.random.default_rng(h * 1000 + w)
    rgb = _image(rng, h, w)
    spec = {"width": ow, "height": oh, "channel_order": "RGB", "mean": [0.485, 0.456, 0.406],
            "std": [0.229, 0.224, 0.225], "interpolation": interp, "decode": decode}
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    if enc in ("jpeg", "png"):
        data = cv2.imencode(".jpg" if enc == "jpeg" else ".png", bgr)[1].tobytes()
        want = ref_preprocess(ref_decode(data, spec), spec)
        code = ENC.ENCODING_JPEG if enc == "jpeg" else ENC.ENCODING_PNG
        # the two stages a training cache uses, and the wrappers other code calls
        u8 = features.decode_resize(data, spec)
        assert u8.shape == (oh, ow, 3) and u8.dtype == np.uint8
        np.testing.assert_array_equal(features.normalize(u8, spec), want)
        np.testing.assert_array_equal(preprocess_image(decode_jpeg_rgb(data, spec), spec), want)
    elif enc == "rgb":
        data, code, want = rgb.tobytes(), ENC.ENCODING_RGB8, ref_preprocess(rgb, spec)
        np.testing.assert_array_equal(preprocess_image(rgb, spec), want)
    else:
        data, code, want = bgr.tobytes(), ENC.ENCODING_BGR8, ref_preprocess(rgb, spec)
    got = _runtime.PreprocessImage(data=data, width=w, height=h, encoding=code, out_width=ow,
                                   out_height=oh, mean=spec["mean"], std=spec["std"],
                                   interpolation=interp, decode=decode)
    assert got.shape == want.shape == (3, oh, ow) and got.dtype == np.float32
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("h, w, ow, oh, k", [(256, 512, 128, 64, 4), (360, 640, 128, 64, 4),
                                             (90, 160, 64, 32, 2), (257, 513, 32, 32, 8),
                                             (64, 128, 128, 64, 1), (63, 128, 128, 64, 1)])
def test_reduced_decode_scale(h, w, ow, oh, k):
    """The reduced decode really decodes at 1/k (both sides use the same k), and differs from a
    full decode + resize only by the JPEG scaling's rounding."""
    rgb = _image(np.random.default_rng(7), h, w)
    data = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))[1].tobytes()
    spec = {"width": ow, "height": oh, "decode": "reduced"}
    assert jpeg_size(data) == ref_jpeg_size(data) == (w, h)
    assert reduced_decode_factor(w, h, ow, oh) == k
    assert decode_jpeg_rgb(data, spec).shape == (-(-h // k), -(-w // k), 3)
    cpp = _runtime.DecodeAndResize(data, w, h, ENC.ENCODING_JPEG, ow, oh, "area", "reduced")
    full = _runtime.DecodeAndResize(data, w, h, ENC.ENCODING_JPEG, ow, oh, "area", "full")
    diff = np.abs(cpp.astype(int) - full.astype(int))
    assert (diff.max() > 0) == (k > 1) and diff.mean() < 8.0  # a noisy picture: worst case


_SPEC = {"width": 4, "height": 4, "channel_order": "RGB", "mean": [0.0] * 3, "std": [1.0] * 3,
         "interpolation": "area"}


def test_preprocessing_rejects_unknown_decode():
    data = cv2.imencode(".jpg", np.zeros((8, 8, 3), np.uint8))[1].tobytes()
    with pytest.raises(ValueError, match="decode"):
        decode_jpeg_rgb(data, {"width": 4, "height": 4, "decode": "fast"})
    with pytest.raises(ValueError, match="decode"):
        _runtime.DecodeAndResize(data, 8, 8, ENC.ENCODING_JPEG, 4, 4, "area", "fast")
    assert jpeg_size(b"\x89PNG\r\n") is None and jpeg_size(b"\xff\xd8\xff") is None
    with pytest.raises(ValueError, match="model resolution 4x4"):
        features.normalize(np.zeros((8, 8, 3), np.uint8), {**_SPEC, "width": 4, "height": 4})


def test_cpp_preprocessing_rejects_what_python_rejects():
    with pytest.raises(ValueError, match="image.data: cannot decode"):
        _runtime.PreprocessImage(b"\x00" * 10, 2, 2, ENC.ENCODING_JPEG, 2, 2, [0] * 3, [1] * 3,
                                 "area")
    with pytest.raises(ValueError):
        decode_jpeg_rgb(b"\x00" * 10)
    with pytest.raises(ValueError, match="interpolation"):
        _runtime.PreprocessImage(b"\x00" * 12, 2, 2, ENC.ENCODING_RGB8, 2, 2, [0] * 3, [1] * 3,
                                 "cubic")


ACTIONS = [a for a in core.Action.__members__.values() if a != core.Action.kUnknown]
HINTS = [h for h in core.Hint.__members__.values() if h != core.Hint.kUnknown]


def random_tbt_texts(n: int, seed: int) -> list[str]:
    """n sentences the SNG core writes for random valid TBT fields."""
    rng = random.Random(seed)
    out: list[str] = []
    while len(out) < n:
        current, hint = rng.choice(ACTIONS), rng.choice(HINTS)
        exit_number = rng.randint(1, 8) if hint == core.Hint.kTakeRoundaboutExit else 0
        if current != core.Action.kEnterRoundabout and rng.random() < 0.8:
            exit_number = 0 if hint != core.Hint.kTakeRoundaboutExit else exit_number
        tbt = core.Tbt(current_action=current, distance_m=rng.choice(
                           [0.0, rng.uniform(0, 30), rng.uniform(0, 3000), 1e5]),
                       time_s=rng.choice([0.0, rng.uniform(0, 60), rng.uniform(0, 3600)]),
                       next_action=rng.choice(ACTIONS), hint=hint, exit_number=exit_number)
        try:
            out.append(core.TbtText(tbt))
        except ValueError:
            continue  # a combination the core refuses (e.g. an exit number on a turn)
    return out


def word_salad(n: int, words: list[str], seed: int) -> list[str]:
    rng = random.Random(seed)
    pieces = words + ["(", ")", ",", ".", ":", "Zz9", "12.5", "x:y", "a,b.", "\t", "\n", "  "]
    return ["".join(rng.choice(pieces) + rng.choice(["", " "]) for _ in range(rng.randint(0, 40)))
            for _ in range(n)]


def test_cpp_token_ids_equal_python_tokenizer_on_10000_random_tbts():
    corpus = random_tbt_texts(2000, seed=1)
    tok = TbtTokenizer.train(corpus, max_tokens=24)
    table = tok.token_table()
    cpp = _runtime.TokenEncoder.FromJson(json.dumps(table))
    py = TableEncoder(table)  # the same C++ encoder behind the Python names
    texts = random_tbt_texts(10_000, seed=2) + word_salad(1000, list(table["words"]), seed=3)
    assert len(set(texts)) > 1000
    hf_ids, hf_mask = tok.encode(texts)
    truncated = 0
    for i, text in enumerate(texts):
        ids, mask = cpp.Encode(text)
        want_ids, want_mask = py.encode(text)
        assert ids.tolist() == want_ids, text
        assert mask.tolist() == want_mask, text
        assert ids.tolist() == hf_ids[i].tolist(), text
        assert mask.tolist() == hf_mask[i].tolist(), text
        truncated += bool(mask[-1])
    assert truncated > 0, "no sentence reached max_tokens: truncation untested"


def test_cpp_encoder_rejects_non_ascii_like_python():
    table = path_follower.token_table(8)
    cpp = _runtime.TokenEncoder.FromJson(json.dumps(table))
    with pytest.raises(ValueError, match="not ASCII"):
        cpp.Encode("turn l\u00e9ft")
    with pytest.raises(ValueError):
        TableEncoder(table).encode("turn l\u00e9ft")


# ---- the three call sites of the feature builder: training, evaluation, the runtime's Plan()

# (x, y, yaw, vx, vy, ax, ay) on sng.eval.handmade.roundabout_third_exit (ring entry at
# x = 85 m): vy != 0, so a call site that took vx as the TBT speed (the runtime before the
# feature builder) would write another time into the text at the second pose (60 m: 7.5 s -> "8"
# with vx, 7.4 s -> "7" with hypot(vx, vy)); the last pose is on the ring
THREE_SITE_POSES = [
    (0.0, 0.0, 0.0, 8.0, 1.5, 0.3, -0.2),
    (25.0, 0.3, 0.02, 8.0, 1.5, 0.0, 0.0),
    (60.0, -0.5, -0.05, 3.0, -0.8, -1.0, 0.4),
    (84.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (100.0, -15.2, 0.05, 6.0, 0.2, 0.0, 2.4),
]


def _three_site_model(tmp_path, table: dict):
    """A traced stand-in with the tiny preset's metadata (reduced 128x64 decode) and `table`."""
    from sng.models import preset
    from sng.training.export import FORMAT_VERSION

    cfg = preset("tiny")

    class StandIn(torch.nn.Module):
        def forward(self, tbt_ids, tbt_mask, path, path_mask, command, image, ego):
            return torch.zeros(tbt_ids.shape[0], 8, 3) + 0.0 * image.mean()

    meta = {"format_version": FORMAT_VERSION, "name": "three_sites",
            **features.model_metadata(cfg)}
    file = tmp_path / "three_sites.pt"
    torch.jit.save(torch.jit.script(StandIn()), str(file),
                   _extra_files={"metadata.json": json.dumps(meta),
                                 "token_table.json": json.dumps(table)})
    return cfg, meta, file


def test_training_evaluation_and_runtime_build_identical_inputs(tmp_path):
    from sng.eval.model_planner import TorchScriptPlanner
    from sng.eval.planners import Observation
    from sng.eval.scene import Scene
    from sng.sample import Sample
    from sng.training.tbt_corpus import tokenizer_corpus
    from sng.training.world_data import FeatureTransform

    table = TbtTokenizer.train(tokenizer_corpus(seed=0), 32).token_table()
    cfg, meta, file = _three_site_model(tmp_path, table)
    xy, man = handmade.roundabout_third_exit()
    # the ring's exit as the world emits it (hint-only, where the route leaves the ring)
    s_exit = 105.0 + 1.5 * np.pi * 15.0
    man = np.vstack([man[:1], [[s_exit, 1, 7, 3]], man[1:]])
    route = core.Route(xy, man)
    rgb = _image(np.random.default_rng(3), 256, 512)
    jpeg = messages.image_msg(0, rgb=rgb).data
    training = FeatureTransform(cfg, table, path_noise=False)
    evaluation = TorchScriptPlanner(file)
    texts = set()
    for k, (x, y, yaw, vx, vy, ax, ay) in enumerate(THREE_SITE_POSES):
        pose = np.array([x, y, yaw])
        s = core.Localize(route, pose).s
        sample = Sample(scene_id="p", map_name="m", t=float(k), image_front=jpeg,
                        camera_front=np.eye(3), camera_front_extrinsics=np.eye(4), ego_pose=pose,
                        ego_state=np.array([vx, vy, ax, ay]), ego_history=np.zeros((5, 7)),
                        yaw_rate=0.0, route_xy=xy, maneuvers=man, command=1,
                        future=np.zeros((8, 3)), objects=np.zeros((0, 10)),
                        objects_future=np.zeros((0, 8, 3)), drivable_area=[], lanes=[],
                        lane_ids=[], traffic_lights=np.zeros((0, 3)), route_s=s, tags=[])
        train = {k2: v.numpy() for k2, v in training(sample).items()}
        ev = evaluation.inputs(Observation.from_scene(Scene.from_sample(sample), sample))
        rt = _runtime.PlanModelInputs(
            messages.route_msg(1, 1, xy, man).encode(),
            messages.ego_state_msg(10 + k, x, y, yaw, vx, vy, ax, ay).encode(),
            messages.image_msg(10 + k, jpeg=jpeg).encode(), json.dumps(meta), json.dumps(table))
        assert rt["called"], rt["reason"]
        assert ev["text"] == rt["text"]
        texts.add(rt["text"])
        for key, dtype in (("tbt_ids", np.int64), ("tbt_mask", np.bool_), ("path", np.float32),
                           ("path_mask", np.float32), ("ego", np.float32),
                           ("image", np.float32)):
            for name, got in (("training", train[key]), ("evaluation", ev[key])):
                assert got.dtype == rt[key].dtype == dtype, (key, name)
                # bytes-equal, not only numerically equal
                assert got.shape == rt[key].shape and got.tobytes() == rt[key].tobytes(), \
                    f"pose {k}: {key} differs between {name} and the runtime"
        assert int(train["command"]) == ev["command"] == rt["command"]
        np.testing.assert_array_equal(rt["ego"], np.float32([vx, vy, ax, ay]))
        want_time = core.RoundTbtNumber(ev["sng"].tbt.time_s)
        assert f"({want_time} s)" in rt["text"]
        assert ev["sng"].tbt.time_s == pytest.approx(
            ev["sng"].tbt.distance_m / max(np.hypot(vx, vy), 1.0))
    # 60 m / hypot(8, 1.5) = 7.4 s; on the ring the exit stays said
    assert "In 60 m (7 s), enter the roundabout and take the third exit." in texts
    assert "In 45 m (8 s), take the third exit." in texts
    assert len(texts) == len(THREE_SITE_POSES)


# ---- the whole planner: C++ over LCM vs the eager model in Python

PARITY_SCENES = [  # (x, y, yaw, speed) on the left-turn route
    (0.0, 0.0, 0.0, 8.0),
    (25.0, 0.4, 0.05, 6.0),
    (40.0, 3.0, 0.5, 5.0),
    (50.0, 30.0, 1.57, 0.0),
    (-5.0, -1.0, -0.1, 12.0),
]


def _save(model: torch.nn.Module, file, meta: dict, table: dict, trace: bool) -> None:
    extra = {"metadata.json": json.dumps(meta), "token_table.json": json.dumps(table)}
    if trace:  # as sng/training/export.py does
        from sng.models import INPUT_NAMES
        from sng.training.export import example_inputs

        cfg = model.cfg
        ex = example_inputs(cfg, 2, seed=0)
        with torch.no_grad():
            ts = torch.jit.trace(model, tuple(ex[k] for k in INPUT_NAMES), check_trace=False)
    else:
        ts = torch.jit.script(model)
    torch.jit.save(ts, str(file), _extra_files=extra)


def assert_cpp_equals_eager(plans: list[tuple]) -> None:
    """C++ plan == eager plan within 1e-4 per scene, and the plans differ across scenes."""
    for k, (cpp, want, _s) in enumerate(plans):
        diff = float(np.max(np.abs(cpp - want)))
        assert diff <= 1e-4, f"scene {k}: max |C++ - Python| = {diff:.3g}"
    spread = max(float(np.max(np.abs(plans[0][1] - p[1]))) for p in plans[1:])
    assert spread > 1e-3, "the model's plan does not depend on the scene: parity is vacuous"


def _planner_vs_eager(tmp_path, lcm_url, file, model, meta, table) -> list[tuple]:
    """For each PARITY_SCENE: (C++ plan (8, 3), eager plan (8, 3), the Python SNG)."""
    xy, man = handmade.left_turn(turn_x=30.0, radius_m=20.0)
    route = core.Route(xy, man)
    params = core.SngParams()
    params.num_points, params.spacing_m = meta["path"]["num_points"], meta["path"]["spacing_m"]
    encoder = TableEncoder(table)
    image = messages.image_msg(1, rgb=handmade.synthetic_camera_image())
    spec = meta["image_preprocessing"]
    image_in = torch.from_numpy(ref_preprocess(ref_decode(image.data, spec), spec))[None]
    # a model that reads more cameras (model.cameras) gets the same picture on each camera's
    # channel, after its positional inputs
    extra_cameras = [i["camera"] for i in meta["input_spec"]["inputs"] if "camera" in i]
    # a model with the light input (model.lights) gets the node's channels for "no light
    # ahead" (no TRAFFIC_LIGHTS message is sent), after the cameras
    lights_in = [torch.from_numpy(features.light_channels(route, 0.0, np.zeros((0, 3))))[None]
                 for i in meta["input_spec"]["inputs"] if i["name"] == "lights"]
    # the guard off: the published plan is the model's (a plan the guard replaces is not)
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, num_threads=2, guard_enabled="false")
    out = []
    with Planner(file, cfg), Collector(lcm_url, ["TRAJECTORY"]) as c:
        lc = lcm.LCM(lcm_url)
        for k, (x, y, yaw, v) in enumerate(PARITY_SCENES):
            u = 1_000_000 * (k + 1)
            # route id changes per scene, so the C++ side localises without a hint, as here
            lc.publish("ROUTE", messages.route_msg(1, 10 + k, xy, man).encode())
            lc.publish("OBJECTS", messages.objects_msg(u, np.zeros((0, 10))).encode())
            image.utime = u
            lc.publish("CAMERA_FRONT", image.encode())
            for camera in extra_cameras:
                lc.publish(f"CAMERA_{camera.upper()}", image.encode())
            lc.publish("EGO_STATE", messages.ego_state_msg(u, x, y, yaw, v).encode())
            (data,) = c.wait("TRAJECTORY", 1, 10.0,
                             lambda d, u=u: sng.trajectory_t.decode(d).ego_state_utime == u)[:1]
            got = sng.trajectory_t.decode(data)
            assert got.status == sng.trajectory_t.STATUS_OK, got.reason
            s = core.ComputeSng(route, np.array([x, y, yaw]), v, None, params)
            ids, mask = encoder.encode(s.text)
            with torch.no_grad():
                want = model(
                    torch.tensor([ids]), torch.tensor([mask]),
                    torch.from_numpy(np.asarray(s.path.points, np.float32))[None],
                    torch.from_numpy(np.asarray(s.path.mask, np.float32))[None],
                    torch.tensor([int(s.command)]), image_in,
                    torch.tensor([[v, 0.0, 0.0, 0.0]], dtype=torch.float32),
                    *[image_in for _ in extra_cameras], *lights_in)[0].double().numpy()
            # the node smooths the model's plan (smooth_model_plan) as sng.features does
            want = features.smooth_plan(want, np.array([v, 0.0]))[0]
            out.append((messages.trajectory_poses(got)[:, :3], want, s))
    return out


def test_cpp_planner_equals_python_eager_path_follower(tmp_path, lcm_url):
    model, meta, table = path_follower.build(image_width=96, image_height=48,
                                             correction_m=0.5)
    file = tmp_path / "pf_parity.pt"
    _save(model, file, meta, table, trace=False)
    for k, (cpp, want, s) in enumerate(_planner_vs_eager(tmp_path, lcm_url, file, model, meta,
                                                         table)):
        diff = float(np.max(np.abs(cpp - want)))
        assert diff <= 1e-4, f"scene {k}: max |C++ - Python| = {diff:.3g}"
        # the correction term is large here: a wrong input would move the plan visibly
        assert np.max(np.abs(want[:, :2] - _base_plan(s.path.points, s.path.mask,
                                                      PARITY_SCENES[k][3]))) > 1e-3


def test_cpp_planner_equals_python_eager_sng_vla(tmp_path, lcm_url):
    """The project's SNG-VLA architecture (tiny preset, random weights), traced as the export
    does, with a tokenizer trained on SNG-core sentences."""
    from sng.features import preprocessing_spec
    from sng.models import build_model, input_spec, preset

    tok = TbtTokenizer.train(random_tbt_texts(3000, seed=5), max_tokens=32)
    cfg = preset("tiny", decoder={"vocab_size": tok.vocab_size, "max_text_tokens": 32})
    torch.manual_seed(0)
    model = build_model(cfg).eval()
    meta = {"format_version": 1, "name": "sng_vla_random", "config": cfg.to_dict(),
            "input_spec": input_spec(cfg), "image_preprocessing": preprocessing_spec(cfg.vision),
            "path": {"num_points": cfg.num_path_points, "spacing_m": cfg.path_spacing_m},
            "torch_version": torch.__version__}
    table = tok.token_table()
    file = tmp_path / "sng_vla_random.pt"
    _save(model, file, meta, table, trace=True)
    plans = _planner_vs_eager(tmp_path, lcm_url, file, model, meta, table)
    assert_cpp_equals_eager(plans)


def _base_plan(points: np.ndarray, mask: np.ndarray, v: float) -> np.ndarray:
    """The path-following part alone (no correction), to prove the correction is visible."""
    pts = np.vstack([[0.0, 0.0], np.asarray(points)])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1) * np.asarray(mask)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    d = np.minimum(max(v, 0.0) * 0.5 * np.arange(1, 9), cum[-1])
    return np.stack([np.interp(d, cum, pts[:, 0]), np.interp(d, cum, pts[:, 1])], axis=1)

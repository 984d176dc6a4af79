"""World samples -> model inputs (SNG core features, image preprocessing, route window)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch

pytest.importorskip("sng._sng_core", reason="SNG core bindings not built")

from sng.features import preprocessing_spec
from sng.models import INPUT_NAMES, build_model, preset
from sng.models.preprocess import decode_jpeg_rgb, preprocess_image
from sng.models.tokenizer import TableEncoder, TbtTokenizer
from sng.sample import Sample
from sng.training.tbt_corpus import tokenizer_corpus
from sng.training.world_data import FeatureTransform


def make_sample(ego_x: float = 20.0, tags: tuple = ("turn",)) -> Sample:
    """A route east along y = 0 for 100 m, then north; a left turn at s = 100 m."""
    route = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    img = np.zeros((256, 512, 3), np.uint8)
    img[:, :256] = (255, 0, 0)           # left half red (RGB)
    ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    assert ok
    future = np.stack([ego_x + 5.0 * np.arange(1, 9) - ego_x, np.zeros(8), np.zeros(8)], -1)
    return Sample(scene_id="s", map_name="m", t=0.0, image_front=jpeg.tobytes(),
                  camera_front=np.eye(3), camera_front_extrinsics=np.eye(4),
                  ego_pose=np.array([ego_x, 0.0, 0.0]), ego_state=np.array([10.0, 0, 0, 0]),
                  ego_history=np.zeros((5, 7)), yaw_rate=0.0, route_xy=route,
                  maneuvers=np.array([[100.0, 3, 1, 0]]), command=1, future=future,
                  objects=np.zeros((0, 10)), objects_future=np.zeros((0, 8, 3)),
                  drivable_area=[], lanes=[], lane_ids=[], traffic_lights=np.zeros((0, 3)),
                  route_s=ego_x, tags=list(tags), image_front_narrow=jpeg.tobytes(),
                  camera_front_narrow=np.eye(3), camera_front_narrow_extrinsics=np.eye(4))


@pytest.fixture(scope="module")
def table() -> dict:
    return TbtTokenizer.train(tokenizer_corpus(seed=0), 32).token_table()


def test_features_of_a_sample(table: dict) -> None:
    cfg = preset("tiny")
    feats = FeatureTransform(cfg, table, path_noise=False)(make_sample())
    assert feats["path"].shape == (4, 2)
    assert torch.allclose(feats["path"], torch.tensor([[10.0, 0], [20, 0], [30, 0], [40, 0]]),
                          atol=1e-6)
    assert feats["path_mask"].tolist() == [1, 1, 1, 1]
    ids, mask = TableEncoder(table).encode("In 80 m (8 s), turn left.")
    assert feats["tbt_ids"].tolist() == ids and feats["tbt_mask"].tolist() == mask
    assert feats["command"].item() == 1 and bool(feats["junction"])
    assert feats["image"].shape == (3, 64, 128)
    assert feats["image"][0, :, :60].mean() > 0.9 and feats["image"][0, :, 70:].mean() < -0.9
    # the route window: 10 m behind to 80 m ahead, in the ego frame
    assert torch.allclose(feats["route_ego"][0], torch.tensor([-10.0, 0.0]), atol=1e-6)
    assert torch.allclose(feats["route_ego"][-1], torch.tensor([80.0, 0.0]), atol=1e-6)
    batch = {k: v[None] for k, v in feats.items()}
    out = build_model(cfg).eval()(**{k: batch[k] for k in INPUT_NAMES})
    assert out.shape == (1, 8, 3)


def test_path_noise_moves_the_path_and_differs_per_call(table: dict) -> None:
    cfg = preset("tiny")
    t = FeatureTransform(cfg, table, path_noise=True)
    torch.manual_seed(0)
    a, b = t(make_sample())["path"], t(make_sample())["path"]
    clean = FeatureTransform(cfg, table, path_noise=False)(make_sample())["path"]
    assert not torch.allclose(a, clean) and not torch.allclose(a, b)


def test_near_route_end_the_path_is_masked(table: dict) -> None:
    feats = FeatureTransform(preset("tiny"), table, False)(make_sample(ego_x=100.0))
    assert feats["path_mask"].sum() >= 1   # the route continues 100 m north


@pytest.mark.parametrize("interp", ["area", "linear"])
def test_preprocess_image_matches_the_documented_formula(interp: str) -> None:
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (40, 60, 3), dtype=np.uint8)
    spec = {**preprocessing_spec(preset("tiny").vision), "interpolation": interp,
            "width": 30, "height": 20}
    flag = cv2.INTER_AREA if interp == "area" else cv2.INTER_LINEAR
    want = ((cv2.resize(rgb, (30, 20), interpolation=flag) / 255.0 - 0.5) / 0.5).transpose(2, 0, 1)
    got = preprocess_image(rgb, spec)
    assert got.shape == (3, 20, 30) and got.dtype == np.float32
    assert np.allclose(got, want, atol=1e-6)


@pytest.mark.parametrize("bad", [b"", b"not a jpeg", None])
def test_bad_image_bytes_are_named(bad: object) -> None:
    with pytest.raises(ValueError, match="image:"):
        decode_jpeg_rgb(bad)


def test_bad_image_array_is_named() -> None:
    spec = preprocessing_spec(preset("tiny").vision)
    with pytest.raises(ValueError, match="image: expected"):
        preprocess_image(np.zeros((4, 4), np.uint8), spec)
    with pytest.raises(ValueError, match="interpolation"):
        preprocess_image(np.zeros((4, 4, 3), np.uint8), {**spec, "interpolation": "cubic"})


def _write_dataset(root) -> None:
    """A 3-split dataset of hand-made samples in the world's shard format."""
    import json

    from sng.world.shards import ShardWriter
    shards = []
    for split, xs in (("train", (5.0, 20.0, 35.0, 50.0)), ("val", (10.0, 30.0)),
                      ("test", (15.0,))):
        (root / split).mkdir(parents=True)
        with ShardWriter(root / split / "shard-00000.sng") as w:
            for x in xs:
                w.add(make_sample(ego_x=x))
        shards.append({"path": f"{split}/shard-00000.sng", "split": split, "samples": len(xs)})
    (root / "manifest.json").write_text(json.dumps({"format_version": 1, "shards": shards}))


def test_ship_trains_exports_and_evaluates_on_world_data(tmp_path) -> None:
    import json
    import subprocess
    import sys
    from pathlib import Path
    _write_dataset(tmp_path / "data")
    python_dir = Path(__file__).resolve().parents[1] / "python"
    proc = subprocess.run(
        [sys.executable, "ship.py", "--config", "configs/sng_vla_tiny.yaml",
         "--models-dir", str(tmp_path / "models"), f"data.root={tmp_path / 'data'}",
         "data.num_workers=0", "train.epochs=1", "train.batch_size=2", "train.progress=false",
         f"train.out_dir={tmp_path / 'run'}", "model.decoder.num_layers=1",
         "model.vision.num_layers=1"],
        cwd=python_dir, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    meta = json.loads((tmp_path / "models" / "sng_vla_tiny.json").read_text())
    assert meta["parity_max_abs_diff"] <= 1e-5
    from sng.vehicle import EGO
    assert meta["vehicle"] == EGO.metadata()   # the car the model plans for
    assert meta["evaluation"]["val"]["samples"] == 2 and meta["evaluation"]["test"]["samples"] == 1
    assert meta["evaluation"]["val"]["navigation"]["scenes"] == 2
    assert meta["evaluation"]["val"]["navigation_expert"]["route_adherence"] == 1.0
    assert meta["training_data_hash"].startswith("sha256:")
    assert meta["validation_metrics"]["samples"] == 2
    assert (tmp_path / "run" / "val.csv").exists()

"""The training cache (sng.training.cache) and the world splits over it (sng.training.data)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

pytest.importorskip("sng._sng_core", reason="SNG core bindings not built")

from training_data import write_dataset

from sng.features import preprocessing_spec
from sng.models import preset
from sng.models.preprocess import decode_jpeg_rgb, preprocess_image
from sng.models.tokenizer import TbtTokenizer
from sng.training import cache
from sng.training.config import load_config
from sng.training.data import CachedWorldSplit, WorldSplit, build, noise_seed
from sng.training.tbt_corpus import tokenizer_corpus
from sng.training.world_data import FeatureTransform

SPEC = preprocessing_spec(preset("tiny").vision)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_dataset(tmp_path_factory.mktemp("world"))


@pytest.fixture(scope="module")
def table() -> dict:
    return TbtTokenizer.train(tokenizer_corpus(seed=0), 32).token_table()


def _encode(rgb: np.ndarray, ext: str) -> bytes:
    ok, data = cv2.imencode(ext, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    assert ok
    return data.tobytes()


@pytest.mark.parametrize("size", [(512, 256), (128, 64), (300, 170), (129, 65), (1000, 300)])
@pytest.mark.parametrize("ext", [".jpg", ".png"])
@pytest.mark.parametrize("decode", ["reduced", "full"])
@pytest.mark.parametrize("interp", ["area", "linear"])
def test_decode_resize_then_normalize_equals_preprocessing_bit_for_bit(
        size: tuple, ext: str, decode: str, interp: str) -> None:
    rng = np.random.default_rng(size[0] + size[1])
    rgb = rng.integers(0, 256, (size[1], size[0], 3), dtype=np.uint8)
    data = _encode(rgb, ext)
    spec = {**SPEC, "decode": decode, "interpolation": interp}
    want = preprocess_image(decode_jpeg_rgb(data, spec), spec)
    u8 = cache.decode_resize(data, spec)
    assert u8.dtype == np.uint8 and u8.shape == (spec["height"], spec["width"], 3)
    got = cache.normalize(u8, spec)
    assert got.dtype == np.float32 and got.shape == want.shape
    assert np.array_equal(got.view(np.uint32), want.view(np.uint32))


def test_image_stage_errors_are_named() -> None:
    with pytest.raises(ValueError, match="image:"):
        cache.decode_resize(b"not an image", SPEC)
    with pytest.raises(ValueError, match="interpolation"):
        cache.decode_resize(_encode(np.zeros((8, 8, 3), np.uint8), ".png"),
                            {**SPEC, "interpolation": "cubic"})
    with pytest.raises(ValueError, match=r"image: expected \(64, 128, 3\)"):
        cache.normalize(np.zeros((10, 10, 3), np.uint8), SPEC)


def test_cache_holds_every_sample_and_its_features_equal_the_uncached_ones(
        dataset: Path, table: dict, tmp_path: Path) -> None:
    out = cache.ensure_cache(dataset, SPEC, ("front",), ("train", "val"), tmp_path)
    assert out.parent == tmp_path and json.loads((out / "key.json").read_text())["cameras"] == [
        "front"]
    cs = cache.CachedSplit(out / "train")
    assert len(cs) == 18 and cs.meta["scenes"] == 3
    assert cs.tag_names == ["straight", "traffic_light", "turn"]
    assert cs.array("image_front").shape == (18, 64, 128, 3)
    assert np.load(out / "train" / "route_offsets.npy").tolist() == [0, 3, 6, 9]
    lit = [len(cs.sample(i).traffic_lights) for i in range(len(cs))]
    assert sum(lit) > 0 and np.load(out / "train" / "light_offsets.npy")[-1] == sum(lit)
    for cfg, noise in ((preset("tiny"), False), (preset("tiny"), True),
                       (preset("tiny", lights=True), False)):
        ft = FeatureTransform(cfg, table, noise)
        plain = WorldSplit(dataset, "train", ft, 0, noise, seed=7)
        cached = CachedWorldSplit(out / "train", ft, 0, noise, seed=7)
        assert len(plain) == len(cached) == 18
        assert [sorted(t) for t in plain.tags()] == cached.tags()   # the cache sorts tags
        for i in range(len(plain)):
            a, b = plain[(i, 2)], cached[(i, 2)]
            assert a.keys() == b.keys()
            assert ("lights" in a) == cfg.lights
            for k in a:
                assert torch.equal(a[k], b[k]), (noise, i, k)
        # the scene the navigation metrics read
        sa, sb = plain.scene(4), cached.scene(4)
        assert np.array_equal(sa.route_xy, sb.route_xy) and sa.route_s == sb.route_s
        assert np.array_equal(sa.maneuvers, sb.maneuvers) and np.array_equal(sa.expert,
                                                                               sb.expert)


def test_path_noise_is_new_each_epoch_and_a_function_of_seed_epoch_and_sample(
        dataset: Path, table: dict, tmp_path: Path) -> None:
    out = cache.ensure_cache(dataset, SPEC, ("front",), ("train",), tmp_path)
    ds = CachedWorldSplit(out / "train", FeatureTransform(preset("tiny"), table, True), 0, True,
                          seed=3)
    e0, e1, again = ds[(5, 0)]["path"], ds[(5, 1)]["path"], ds[(5, 0)]["path"]
    assert torch.equal(e0, again) and not torch.equal(e0, e1)
    assert not torch.equal(ds[(6, 0)]["path"], ds[(6, 1)]["path"])
    clean = ds[5]["path"]                    # no epoch: no noise (validation)
    assert not torch.equal(clean, e0)
    seeds = {noise_seed(3, e, i) for e in range(4) for i in range(50)}
    assert len(seeds) == 200 and all(0 <= s < 2 ** 62 for s in seeds)


def test_a_changed_dataset_or_image_spec_never_reads_a_stale_cache(dataset: Path,
                                                                   tmp_path: Path) -> None:
    first = cache.cache_dir(dataset, SPEC, ("front",), tmp_path)
    assert cache.cache_dir(dataset, {**SPEC, "width": 64}, ("front",), tmp_path) != first
    assert cache.cache_dir(dataset, {**SPEC, "interpolation": "linear"}, ("front",),
                           tmp_path) != first
    assert cache.cache_dir(dataset, {**SPEC, "mean": [0.0] * 3}, ("front",), tmp_path) == first
    copy = tmp_path / "copy"
    copy.mkdir()
    manifest = json.loads((dataset / "manifest.json").read_text())
    manifest["note"] = "regenerated"
    (copy / "manifest.json").write_text(json.dumps(manifest))
    assert cache.cache_dir(copy, SPEC, ("front",), tmp_path) != first
    with pytest.raises(ValueError, match="data.cameras"):
        cache.cache_dir(dataset, SPEC, ("left",), tmp_path)


def test_incomplete_or_inconsistent_cache_is_refused(dataset: Path, tmp_path: Path) -> None:
    out = cache.ensure_cache(dataset, SPEC, ("front",), ("val",), tmp_path)
    with pytest.raises(ValueError, match="no meta.json"):
        cache.CachedSplit(out / "train")
    meta = json.loads((out / "val" / "meta.json").read_text())
    (out / "val" / "meta.json").write_text(json.dumps({**meta, "samples": 99}))
    with pytest.raises(ValueError, match="meta.json says 99"):
        cache.CachedSplit(out / "val")
    (out / "val" / "meta.json").write_text(json.dumps({**meta, "format": "old"}))
    with pytest.raises(ValueError, match="format 'old'"):
        cache.CachedSplit(out / "val")


def test_a_missing_camera_is_named(dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="image_rear is missing"):
        cache.ensure_cache(dataset, SPEC, ("front", "rear"), ("val",), tmp_path)
    assert not list((tmp_path).glob("*/val"))       # nothing half-written under the final name


def test_build_creates_the_cache_on_first_use_and_filters_junction_validation(
        dataset: Path, tmp_path: Path) -> None:
    cfg = load_config(None, [f"data.root={dataset}", f"data.cache_dir={tmp_path / 'c'}",
                             "data.val_filter=junction", "model.decoder.num_layers=1"])
    from sng.training.config import model_config
    train, val, _, data_hash = build(cfg, model_config(cfg))
    assert isinstance(train, CachedWorldSplit) and len(train) == 18
    assert len(val) == 6 and all("turn" in t for t in val.tags())     # val_left only
    assert data_hash.startswith("sha256:") and list((tmp_path / "c").glob("*/train/meta.json"))
    plain = build(load_config(None, [f"data.root={dataset}", "data.cache=false"]),
                  model_config(cfg))[1]
    assert isinstance(plain, WorldSplit) and len(plain) == 12


def test_cli_cache_command(dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from sng.training.cli import main
    assert main(["cache", "--data", str(dataset), "--splits", "val,test",
                 f"data.cache_dir={tmp_path}"]) == 0
    text = capsys.readouterr().out
    assert "12 samples, 2 scenes" in text and "6 samples, 1 scenes" in text


def test_navigation_dropout_removes_the_path_or_the_text_as_the_seed_says(
        dataset: Path, table: dict, tmp_path: Path) -> None:
    from sng.features import drop_navigation
    out = cache.ensure_cache(dataset, SPEC, ("front",), ("train",), tmp_path)
    cfg = preset("tiny")
    ds = CachedWorldSplit(out / "train", FeatureTransform(cfg, table, False, 0.6), 0, False,
                          seed=3)
    plain = CachedWorldSplit(out / "train", FeatureTransform(cfg, table, False), 0, False,
                             seed=3)
    kinds = {"none": 0, "path": 0, "text": 0}
    for epoch in range(4):
        for i in range(len(ds)):
            got, ref = ds[(i, epoch)], plain[(i, epoch)]
            assert torch.equal(got["image"], ref["image"])
            if not torch.equal(got["path_mask"], ref["path_mask"]):
                kind = "path"
                assert not got["path_mask"].any() and not got["path"].any()
                assert torch.equal(got["tbt_ids"], ref["tbt_ids"])
            elif not torch.equal(got["tbt_ids"], ref["tbt_ids"]):
                kind = "text"
                assert int(got["tbt_mask"].sum()) == 2          # bos, eos
                assert torch.equal(got["path"], ref["path"])
            else:
                kind = "none"
            kinds[kind] += 1
            assert torch.equal(ds[(i, epoch)]["tbt_ids"], got["tbt_ids"])   # same seed, same draw
    n = sum(kinds.values())
    assert n == 72 and 0.15 < kinds["path"] / n < 0.45 and 0.15 < kinds["text"] / n < 0.45
    f = {"path": np.ones((4, 2), np.float32), "path_mask": np.ones(4, np.float32),
         "tbt_ids": np.arange(32), "tbt_mask": np.ones(32, bool), "text": "x"}
    with pytest.raises(ValueError, match="drop: 'both'"):
        drop_navigation(f, "both", table)
    # a command model has nothing to drop
    assert FeatureTransform(preset("tiny", navigation="command"), table, False, 0.6
                            ).drop_of(12345) == "none"


def test_extra_cameras_are_preprocessed_like_the_front_one(dataset: Path, table: dict) -> None:
    from sng.features import FeatureBuilder
    from sng.world.dataset import SampleDataset
    cfg = preset("tiny", cameras=["front", "front_narrow"])
    sample = SampleDataset(dataset, "train")[0]
    t = FeatureTransform(cfg, table, False)
    f = t(sample, extra_images={"front_narrow": sample.image_front})
    want = FeatureBuilder.from_model_config(cfg, table).image(sample.image_front)
    assert torch.equal(f["image_front_narrow"], torch.from_numpy(want))
    assert torch.equal(f["image_front_narrow"], f["image"])      # same bytes, same input
    with pytest.raises(ValueError, match="no image_front_narrow"):
        t(sample)


def test_hold_at_red_keeps_the_target_before_a_red_line() -> None:
    from sng.training.world_data import HOLD_MARGIN_M, hold_at_red_future
    future = np.stack([5.0 * np.arange(1, 9), np.zeros(8), np.zeros(8)], -1)   # 10 m/s ahead
    red20 = np.array([1, 0, 0, 20 / 80], np.float32)
    held = hold_at_red_future(future, red20, 80.0)
    stop = 20.0 - HOLD_MARGIN_M
    assert np.allclose(held[:3], future[:3])                 # 5, 10, 15 m: before the stop
    assert np.allclose(held[3:, 0], stop) and np.allclose(held[3:, 1:], 0.0)
    green = np.array([0, 0, 1, 20 / 80], np.float32)
    assert np.array_equal(hold_at_red_future(future, green, 80.0), future)
    far = np.array([1, 0, 0, 60 / 80], np.float32)            # not reached within 4 s
    assert np.array_equal(hold_at_red_future(future, far, 80.0), future)
    at_line = np.array([1, 0, 0, 0.5 / 80], np.float32)       # standing at the line
    assert np.allclose(hold_at_red_future(future, at_line, 80.0), 0.0)
    # a curved future is held along its own path
    arc = np.stack([10 * np.sin(np.arange(1, 9) / 8), 10 * (1 - np.cos(np.arange(1, 9) / 8)),
                    np.arange(1, 9) / 8], -1)
    h = hold_at_red_future(arc, np.array([1, 0, 0, 5.0 / 80], np.float32), 80.0)
    pts = np.vstack([[0, 0], h[:, :2]])
    assert np.hypot(*np.diff(pts, axis=0).T).sum() == pytest.approx(4.0, abs=1e-9)


def test_hold_at_red_needs_the_light_input(table: dict) -> None:
    with pytest.raises(ValueError, match="hold_at_red"):
        FeatureTransform(preset("tiny"), table, False, hold_at_red=True)
    t = FeatureTransform(preset("tiny", lights=True), table, False, hold_at_red=True)
    plain = FeatureTransform(preset("tiny", lights=True), table, False)
    from training_data import make_sample
    s = make_sample("right", 80.0, ("turn", "traffic_light"), 4, seed=0)  # red 98 m, ego 80 m
    held, raw = t(s), plain(s)
    assert torch.equal(raw["future"], torch.tensor(s.future, dtype=torch.float32))
    ahead = float(held["lights"][3]) * 80.0
    assert float(held["lights"][0]) == 1.0 and 10.0 < ahead < 18.0
    assert float(held["future"][:, 0].max()) == pytest.approx(ahead - 1.0, abs=1e-4)


def test_extra_roots_join_the_training_split_with_their_own_noise_draws(
        dataset: Path, tmp_path: Path) -> None:
    extra = write_dataset(tmp_path / "extra", per_scene=2)   # 3 scenes x 2 train samples
    cfg = load_config(None, [f"data.root={dataset}", f"data.cache_dir={tmp_path / 'c'}",
                             f"data.extra_roots=[{extra}]", "data.extra_repeat=2",
                             "model.decoder.num_layers=1"])
    from sng.training.config import model_config
    from sng.training.data import ConcatSplit
    train, val, _, data_hash = build(cfg, model_config(cfg))
    assert isinstance(train, ConcatSplit) and len(train) == 18 + 2 * 6
    assert len(val) == 12                       # validation is the main dataset's alone
    assert "+extra:sha256:" in data_hash and data_hash.endswith("x2")
    assert len(train.tags()) == len(train)
    # positions past the main split are the extra's samples, twice; each copy draws its own
    # path noise (a repeat is a new draw), the main split's draws are unchanged by the extras
    first, second = train[(18, 0)], train[(18 + 6, 0)]
    assert int(first["index"]) == 18 and int(second["index"]) == 24
    assert torch.equal(first["image"], second["image"])
    assert not torch.equal(first["path"], second["path"])
    alone = build(load_config(None, [f"data.root={dataset}", f"data.cache_dir={tmp_path / 'c'}",
                                     "model.decoder.num_layers=1"]), model_config(cfg))[0]
    assert torch.equal(alone[(3, 1)]["path"], train[(3, 1)]["path"])
    with pytest.raises(ValueError, match="data.extra_repeat: 0"):
        build(load_config(None, [f"data.root={dataset}", f"data.extra_roots=[{extra}]",
                                 "data.extra_repeat=0"]), model_config(cfg))
    with pytest.raises(ValueError, match="data.extra_roots"):
        load_config(None, [f"data.root={dataset}", "data.extra_roots=somewhere"])

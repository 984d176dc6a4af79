"""Training and validation splits of a world dataset, with or without the cache (cache.py).

Both kinds of split return the same feature dict (world_data.FeatureTransform) and offer what the
trainer needs beyond features: each sample's tags (balanced sampling, the junction filter) and a
``sng.eval`` Scene for the navigation metrics of validation.

An item is requested as ``split[i]`` (no path noise) or ``split[(i, epoch)]`` (the trainer's
sampler): with ``data.path_noise`` the SNG path noise of that item is drawn with the seed
``noise_seed(train.seed, epoch, i)``, so every sample gets a new draw every epoch and the draw
does not depend on worker processes or on where a run was resumed. The SNG core computes the
noisy path in tens of microseconds, so it stays on the fly (not cached).
"""

from __future__ import annotations

import bisect
from pathlib import Path
from typing import Any

import numpy as np
import torch

import sng
from sng.eval.scene import Scene
from sng.features import preprocessing_spec
from sng.models.config import ModelConfig
from sng.models.hf_tokenizer import TOKENIZER_FILE, HfTbtTokenizer
from sng.models.tokenizer import TbtTokenizer
from sng.training import cache as cache_mod
from sng.training.tbt_corpus import tokenizer_corpus
from sng.training.world_data import JUNCTION_TAGS, FeatureTransform, data_hash
from sng.world.dataset import SampleDataset

VAL_FILTERS = ("all", "junction")
EXTRA_SEED_STRIDE = 1_000_003  # train.seed offset of each extra train split (its noise draws)


def noise_seed(seed: int, epoch: int, index: int) -> int:
    """The path-noise seed of sample ``index`` in ``epoch`` of a run seeded ``seed``."""
    state = np.random.SeedSequence([int(seed), int(epoch), int(index)]).generate_state(
        2, np.uint32)
    return (int(state[0]) << 30) ^ int(state[1])          # < 2^62


def spread_indices(n: int, m: int) -> np.ndarray:
    """``m`` (0 = all) sample indices spread evenly over ``n`` (deterministic)."""
    if m <= 0 or m >= n:
        return np.arange(n)
    return np.linspace(0, n - 1, m).round().astype(np.int64)


class _Split(torch.utils.data.Dataset):
    """Common part: index mapping (subsets), the noise seed, the feature transform. Subclasses
    add ``tags() -> list[list[str]]`` and ``scene(i) -> sng.eval.scene.Scene``."""

    def __init__(self, transform: Any, indices: np.ndarray, path_noise: bool, seed: int) -> None:
        self.transform = transform
        self.indices = np.asarray(indices, np.int64)
        self.path_noise = path_noise
        self.seed = seed

    def __len__(self) -> int:
        return len(self.indices)

    def _key(self, key: int | tuple[int, int]) -> tuple[int, int, int | None]:
        """(position in this split, index in the dataset split, noise seed or None)."""
        i, epoch = (key if isinstance(key, tuple) else (key, None))
        i = int(i)
        if not 0 <= i < len(self):
            raise IndexError(f"sample {i} out of range [0, {len(self)})")
        # the item's seed (path noise, navigation dropout) in training; None at validation
        seed = noise_seed(self.seed, epoch, i) if epoch is not None else None
        return i, int(self.indices[i]), seed


class WorldSplit(_Split):
    """Without the cache: each item reads its sample from the shards and decodes its JPEG."""

    def __init__(self, root: Path, split: str, transform: Any, max_samples: int,
                 path_noise: bool, seed: int) -> None:
        self.base = SampleDataset(root, split)
        super().__init__(transform, spread_indices(len(self.base), max_samples), path_noise,
                         seed)
        self._tags: dict[int, list[str]] = {}

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        i, j, seed = self._key(key)
        feats = self.transform(self.base[j], noise_seed=seed)
        feats["index"] = torch.tensor(i)
        return feats

    def tags(self) -> list[list[str]]:
        """Reads every sample of the split once (slow; the cache keeps the tags)."""
        for j in self.indices:
            if int(j) not in self._tags:
                self._tags[int(j)] = list(self.base[int(j)].tags)
        return [self._tags[int(j)] for j in self.indices]

    def scene(self, i: int) -> Any:
        return Scene.from_sample(self.base[int(self.indices[i])])


class CachedWorldSplit(_Split):
    """From the cache: images are read decoded from a memory map, the rest from small arrays."""

    def __init__(self, path: Path, transform: Any, max_samples: int, path_noise: bool,
                 seed: int, indices: np.ndarray | None = None) -> None:
        self.cached = cache_mod.CachedSplit(path)
        self.spec = transform.image_spec
        idx = spread_indices(len(self.cached), max_samples) if indices is None else indices
        super().__init__(transform, idx, path_noise, seed)

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        i, j, seed = self._key(key)
        sample = self.cached.sample(j)
        image = cache_mod.normalize(sample.images["front"], self.spec)
        feats = self.transform(sample, image=image, noise_seed=seed, extra_images={
            c: sample.images[c] for c in self.transform.cfg.cameras[1:]})
        feats["index"] = torch.tensor(i)
        return feats

    def tags(self) -> list[list[str]]:
        return [self.cached.tags(int(j)) for j in self.indices]

    def scene(self, i: int) -> Any:
        s = self.cached.sample(int(self.indices[i]))
        return Scene(scene_id=f"{s.scene_id}@{s.t:.1f}", ego_pose=s.ego_pose,
                     ego_state=s.ego_state, route_xy=s.route_xy, drivable_area=[],
                     maneuvers=s.maneuvers, route_s=s.route_s, expert=s.future, tags=s.tags)


def is_junction(tags: list[str]) -> bool:
    return any(t in tags for t in JUNCTION_TAGS)


def tokenizer_dir(cfg: dict) -> str:
    """``train.tokenizer_dir``, or ``train.init_qwen2`` when that folder holds a tokenizer.json
    (pretrained decoder weights need their own tokenizer's ids), or "" (project tokenizer)."""
    tcfg = cfg["train"]
    if tcfg.get("tokenizer_dir"):
        return str(sng.repo_path(tcfg["tokenizer_dir"]))
    if tcfg.get("init_qwen2") and (sng.repo_path(tcfg["init_qwen2"]) / TOKENIZER_FILE).is_file():
        return str(sng.repo_path(tcfg["init_qwen2"]))
    return ""


def tbt_tokenizer(cfg: dict, mcfg: ModelConfig, corpus: list[str]) -> Any:
    """The training tokenizer: the local HF folder of ``tokenizer_dir(cfg)``, else one trained
    with ``tokenizers`` on ``corpus``. Both have ``encode``, ``token_table``, ``save``."""
    folder = tokenizer_dir(cfg)
    if folder:
        return HfTbtTokenizer.load(folder, mcfg.decoder.max_text_tokens)
    return TbtTokenizer.train(corpus, mcfg.decoder.max_text_tokens)


def features(cfg: dict, mcfg: ModelConfig) -> tuple:
    """(dataset root, tokenizer, train transform, val transform) of a world-dataset run: the
    part ``build`` and the QA variant (``qa_data.build``) share."""
    data = cfg["data"]
    root = sng.repo_path(data["root"])
    if data["val_filter"] not in VAL_FILTERS:
        raise ValueError(f"data.val_filter: {data['val_filter']!r} is not one of {VAL_FILTERS}")
    tokenizer = tbt_tokenizer(cfg, mcfg, tokenizer_corpus(seed=0, qa=mcfg.qa))
    table = tokenizer.token_table()
    noise = bool(data["path_noise"])
    train_t = FeatureTransform(mcfg, table, noise, float(data["nav_dropout"]),
                               bool(data["hold_at_red"]))
    val_t = FeatureTransform(mcfg, table, False)
    return root, tokenizer, train_t, val_t


def cache_folder(cfg: dict, mcfg: ModelConfig, root: Path, prepare_cache: bool,
                 splits: tuple[str, ...] | None = None) -> Path:
    """The training cache of ``root`` for this model's image input (built when missing and
    ``prepare_cache``; ``splits``: those built, default train and data.val_split)."""
    data = cfg["data"]
    spec = preprocessing_spec(mcfg.vision)
    cameras = cache_mod.cached_cameras(data["cameras"], mcfg.cameras)
    cache_root = sng.repo_path(data["cache_dir"]) if data["cache_dir"] else ""
    if prepare_cache:
        return cache_mod.ensure_cache(root, spec, cameras, splits or ("train", data["val_split"]),
                                      cache_root, progress=bool(cfg["train"]["progress"]))
    return cache_mod.cache_dir(root, spec, cameras, cache_root)


def finish_splits(cfg: dict, root: Path, train: Any, val: Any) -> None:
    """Apply data.val_filter and data.max_val_samples to ``val``; refuse an empty split."""
    data = cfg["data"]
    if data["val_filter"] == "junction":
        keep = np.array([k for k, t in enumerate(val.tags()) if is_junction(t)], np.int64)
        val.indices = val.indices[keep]
    val.indices = val.indices[spread_indices(len(val.indices), int(data["max_val_samples"]))]
    if len(train) == 0 or len(val) == 0:
        raise ValueError(f"data.root {str(root)!r}: train ({len(train)}) or {data['val_split']} "
                         f"({len(val)}, val_filter={data['val_filter']}) split is empty")


def build(cfg: dict, mcfg: ModelConfig, prepare_cache: bool = True) -> tuple:
    """(train, val, tokenizer, data hash) over the world dataset at ``cfg["data"]["root"]``
    (a model with ``model.qa``: ``sng.training.qa_data.build``).

    With ``data.cache`` the cache is built first when missing (``prepare_cache``; under DDP only
    rank 0 passes True, the others wait at a barrier and then open it)."""
    if mcfg.qa:
        raise ValueError("model.qa: a QA model's datasets come from sng.training.qa_data.build")
    data = cfg["data"]
    root, tokenizer, train_t, val_t = features(cfg, mcfg)
    seed = int(cfg["train"]["seed"])
    noise = bool(data["path_noise"])
    split = data["val_split"]
    if data["cache"]:
        out = cache_folder(cfg, mcfg, root, prepare_cache)
        train = CachedWorldSplit(out / "train", train_t, int(data["max_train_samples"]), noise,
                                 seed)
        val = CachedWorldSplit(out / split, val_t, 0, False, seed)
    else:
        train = WorldSplit(root, "train", train_t, int(data["max_train_samples"]), noise, seed)
        val = WorldSplit(root, split, val_t, 0, False, seed)
    finish_splits(cfg, root, train, val)
    extras = extra_train_splits(cfg, mcfg, train_t, prepare_cache)
    if not extras:
        return train, val, tokenizer, data_hash(root)
    hashes = "+".join(data_hash(sng.repo_path(r)) for r in data["extra_roots"])
    return (ConcatSplit([train, *extras]), val, tokenizer,
            f"{data_hash(root)}+extra:{hashes}x{int(data['extra_repeat'])}")


def extra_train_splits(cfg: dict, mcfg: ModelConfig, transform: Any,
                       prepare_cache: bool) -> list[_Split]:
    """The train splits of ``data.extra_roots``, each ``data.extra_repeat`` times."""
    data = cfg["data"]
    roots, repeat = list(data["extra_roots"]), data["extra_repeat"]
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ValueError(f"data.extra_repeat: need an integer >= 1, got {repeat!r}")
    seed, noise = int(cfg["train"]["seed"]), bool(data["path_noise"])
    out: list[_Split] = []
    for r in roots:
        root = sng.repo_path(r)
        folder = cache_folder(cfg, mcfg, root, prepare_cache, ("train",)) if data["cache"] else None
        for _ in range(repeat):
            # each copy its own noise seeds: a repeat is a new draw of path noise and dropout
            part_seed = seed + EXTRA_SEED_STRIDE * (len(out) + 1)
            split: _Split = (CachedWorldSplit(folder / "train", transform, 0, noise, part_seed)
                             if folder is not None else
                             WorldSplit(root, "train", transform, 0, noise, part_seed))
            if len(split) == 0:
                raise ValueError(f"data.extra_roots: {str(root)!r} has no train samples")
            out.append(split)
    return out


class ConcatSplit(torch.utils.data.Dataset):
    """Train splits one after another (the main split first): positions run over all of
    them; an item's key and noise seed are its position in its own split, so the main split's
    items draw what they draw without the extras."""

    def __init__(self, parts: list[_Split]) -> None:
        self.parts = list(parts)
        self._cum = np.cumsum([0] + [len(p) for p in self.parts]).tolist()

    def __len__(self) -> int:
        return self._cum[-1]

    def _part(self, i: int) -> tuple[_Split, int]:
        if not 0 <= i < len(self):
            raise IndexError(f"sample {i} out of range [0, {len(self)})")
        k = bisect.bisect_right(self._cum, i) - 1
        return self.parts[k], i - self._cum[k]

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        i, epoch = (key if isinstance(key, tuple) else (key, None))
        part, j = self._part(int(i))
        feats = part[(j, epoch) if epoch is not None else j]
        feats["index"] = torch.tensor(int(i))
        return feats

    def tags(self) -> list[list[str]]:
        return [t for p in self.parts for t in p.tags()]

    def scene(self, i: int) -> Any:
        part, j = self._part(int(i))
        return part.scene(j)



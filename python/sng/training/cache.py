"""Training cache: a world dataset's samples decoded once into memory-mapped numpy arrays.

Training reads every sample once per epoch; without the cache that is a pickle load of the whole
sample (objects, lanes, drivable area) plus a JPEG decode each time. The cache keeps what the
features and the validation metrics need, decoded to the model's resolution:

    <cache root>/<key>/key.json            what the key was made of (below)
    <cache root>/<key>/<split>/meta.json   written last: counts, shapes, tag and scene names
    <cache root>/<key>/<split>/image_<camera>.npy   (N, H, W, 3) uint8 RGB at the model input size
    .../ego_pose.npy (N, 3) f8, ego_state.npy (N, 4) f8, ego_history.npy (N, 5, 7) f8,
    .../route_s.npy (N,) f8, t.npy (N,) f8, command.npy (N,) i8, future.npy (N, 8, 3) f8 [GT],
    .../tags.npy (N, T) bool over meta["tags"], scene.npy (N,) i4 (index into the scene arrays),
    .../route_xy.npy (sum P, 2) f8 + route_offsets.npy (S + 1,) i8 (one route per scene),
    .../maneuvers.npy (sum K, 4) f8 + maneuver_offsets.npy (S + 1,) i8
    .../traffic_lights.npy (sum n, 3) f8 + light_offsets.npy (N + 1,) i8 (Sample.traffic_lights)

The key is the sha256 of {cache format, sha256 of the dataset's manifest.json, the image
decode/resize spec (width, height, interpolation, decode, channel order), cameras}: a changed
dataset, image size or camera list gets a new folder, so a stale cache is never read. The
normalisation (mean, std) is not in the key: training applies it when it reads an image.
A split is written to ``<split>.partial-<pid>`` and renamed when complete; a folder with the
final name is always whole.

Image stages: ``decode_resize`` (bytes -> uint8 (H, W, 3), what the cache stores) and
``normalize`` (uint8 -> float32 (3, H, W), applied when training reads a sample). Their
composition equals ``preprocess.preprocess_image(preprocess.decode_jpeg_rgb(...))`` bit for bit
(tests/test_training_cache.py); both are the C++ feature library's (``sng.features``).

    sng-train cache --data DIR --config configs/sng_vla_tiny.yaml [--splits train,val,test]
    (= python -m sng.training.cli cache ...)
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

import sng
from sng import features
from sng.features import preprocessing_spec
from sng.training.config import load_config, model_config
from sng.world.dataset import SampleDataset

CACHE_FORMAT = "sng-train-cache-2"   # 2: traffic lights per sample
CAMERAS = ("front", "front_narrow", "rear")   # Sample.image_<camera>
IMAGE_KEY_FIELDS = ("width", "height", "interpolation", "decode", "channel_order")
# per-sample arrays: name -> (dtype, shape after N)
SAMPLE_ARRAYS = {
    "ego_pose": ("f8", (3,)), "ego_state": ("f8", (4,)), "ego_history": ("f8", (5, 7)),
    "route_s": ("f8", ()), "t": ("f8", ()), "command": ("i8", ()), "future": ("f8", (8, 3)),
    "scene": ("i4", ()),
}


# ---- image stages -----------------------------------------------------------------------------

def decode_resize(data: bytes, spec: dict) -> np.ndarray:
    """Encoded image bytes -> (height, width, 3) uint8 RGB at the model input size of ``spec``
    (decode as ``spec["decode"]``, then ``cv2.resize`` with ``spec["interpolation"]``): the C++
    feature library's ``sng.features.decode_resize``."""
    return features.decode_resize(data, spec)


def normalize(u8: np.ndarray, spec: dict) -> np.ndarray:
    """(height, width, 3) uint8 RGB at the model size -> (3, height, width) float32 normalised
    (/255, (x - mean) / std, CHW): the C++ feature library's ``sng.features.normalize``."""
    if np.shape(u8)[:2] != (int(spec["height"]), int(spec["width"])):
        raise ValueError(f"image: expected ({spec['height']}, {spec['width']}, 3) uint8, got "
                         f"{np.shape(u8)}")
    return features.normalize(np.ascontiguousarray(u8), spec)


# ---- key ---------------------------------------------------------------------------------------

def manifest_sha256(root: str | Path) -> str:
    path = Path(root) / "manifest.json"
    if not path.is_file():
        raise ValueError(f"{path}: no manifest (dataset missing or still being generated)")
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cached_cameras(data_cameras: list[str], model_cameras: tuple[str, ...]) -> tuple[str, ...]:
    """The cameras a training run caches: the model's (``model.cameras``) first, then any
    other ``data.cameras`` (so the training run and ``sng-train cache`` use one cache key)."""
    return tuple(dict.fromkeys([*model_cameras, *data_cameras]))


def cache_key(root: str | Path, spec: dict, cameras: tuple[str, ...] = ("front",)) -> dict:
    """What a cache folder's name is the hash of."""
    for cam in cameras:
        if cam not in CAMERAS:
            raise ValueError(f"data.cameras: {cam!r} is not one of {CAMERAS}")
    if not cameras:
        raise ValueError("data.cameras: empty (the model reads the front camera)")
    return {"format": CACHE_FORMAT, "manifest_sha256": manifest_sha256(root),
            "image": {k: spec[k] for k in IMAGE_KEY_FIELDS}, "cameras": list(cameras)}


def cache_dir(root: str | Path, spec: dict, cameras: tuple[str, ...] = ("front",),
              cache_root: str | Path = "") -> Path:
    """``<cache_root or <root>/cache>/<first 16 hex of the key's sha256>``."""
    key = cache_key(root, spec, cameras)
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    return Path(cache_root or Path(root) / "cache") / digest


# ---- writing -----------------------------------------------------------------------------------

def build_split(root: str | Path, split: str, spec: dict, cameras: tuple[str, ...],
                out: Path, progress: bool = False) -> Path:
    """Write ``out/<split>`` (atomically) from the dataset's shards of ``split``."""
    t0 = time.perf_counter()
    ds = SampleDataset(root, split)
    n = len(ds)
    final = out / split
    tmp = out / f"{split}.partial-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    h, w = int(spec["height"]), int(spec["width"])
    images = {cam: np.lib.format.open_memmap(tmp / f"image_{cam}.npy", mode="w+", dtype=np.uint8,
                                              shape=(n, h, w, 3)) for cam in cameras}
    arrays = {k: np.zeros((n, *shape), dtype) for k, (dtype, shape) in SAMPLE_ARRAYS.items()}
    tag_rows: list[list[str]] = []
    scene_index: dict[str, int] = {}
    scene_ids: list[str] = []
    map_names: list[str] = []
    routes: list[np.ndarray] = []
    maneuvers: list[np.ndarray] = []
    lights: list[np.ndarray] = []
    bar = None
    if progress:
        bar = tqdm(total=n, desc=f"cache {split}", mininterval=5.0)
    i = 0
    for shard in ds.shards:                      # shard order = SampleDataset index order
        for j in range(len(shard)):
            s = shard[j]
            for cam in cameras:
                data = getattr(s, f"image_{cam}")
                if data is None:
                    raise ValueError(f"sample {i} of {split} ({s.scene_id} t={s.t}): "
                                     f"image_{cam} is missing (data.cameras={list(cameras)})")
                images[cam][i] = decode_resize(data, spec)
            if s.scene_id not in scene_index:
                scene_index[s.scene_id] = len(scene_ids)
                scene_ids.append(s.scene_id)
                map_names.append(s.map_name)
                routes.append(np.asarray(s.route_xy, np.float64).reshape(-1, 2))
                maneuvers.append(np.asarray(s.maneuvers, np.float64).reshape(-1, 4))
            for k in ("ego_pose", "ego_state", "ego_history", "future"):
                arrays[k][i] = getattr(s, k)
            arrays["route_s"][i], arrays["t"][i] = s.route_s, s.t
            arrays["command"][i], arrays["scene"][i] = s.command, scene_index[s.scene_id]
            lights.append(np.asarray(s.traffic_lights, np.float64).reshape(-1, 3))
            tag_rows.append(list(s.tags))
            i += 1
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    tag_names = sorted({t for row in tag_rows for t in row})
    tags = np.zeros((n, len(tag_names)), bool)
    for r, row in enumerate(tag_rows):
        for t in row:
            tags[r, tag_names.index(t)] = True
    arrays["tags"] = tags
    arrays["route_xy"] = np.concatenate(routes) if routes else np.zeros((0, 2))
    arrays["route_offsets"] = np.cumsum([0] + [len(r) for r in routes]).astype(np.int64)
    arrays["maneuvers"] = np.concatenate(maneuvers) if maneuvers else np.zeros((0, 4))
    arrays["maneuver_offsets"] = np.cumsum([0] + [len(m) for m in maneuvers]).astype(np.int64)
    arrays["traffic_lights"] = np.concatenate(lights) if lights else np.zeros((0, 3))
    arrays["light_offsets"] = np.cumsum([0] + [len(x) for x in lights]).astype(np.int64)
    for k, a in arrays.items():
        np.save(tmp / f"{k}.npy", a)
    for mm in images.values():
        mm.flush()
    del images
    meta = {"format": CACHE_FORMAT, "split": split, "samples": n, "scenes": len(scene_ids),
            "cameras": list(cameras), "tags": tag_names, "scene_ids": scene_ids,
            "map_names": map_names, "image_shape": [h, w, 3],
            "build_s": round(time.perf_counter() - t0, 2)}
    (tmp / "meta.json").write_text(json.dumps(meta))
    try:
        os.replace(tmp, final)
    except OSError:                              # another process finished the split first
        shutil.rmtree(tmp, ignore_errors=True)
        CachedSplit(final)                       # ... and it must be whole
    return final


def ensure_cache(root: str | Path, spec: dict, cameras: tuple[str, ...] = ("front",),
                 splits: tuple[str, ...] = ("train", "val"), cache_root: str | Path = "",
                 progress: bool = False) -> Path:
    """The cache folder for (dataset, spec, cameras), building the splits it lacks."""
    out = cache_dir(root, spec, cameras, cache_root)
    out.mkdir(parents=True, exist_ok=True)
    key_file = out / "key.json"
    if not key_file.exists():
        tmp = key_file.with_suffix(f".tmp-{os.getpid()}")
        tmp.write_text(json.dumps(cache_key(root, spec, cameras), indent=1))
        os.replace(tmp, key_file)
    for split in splits:
        if not (out / split / "meta.json").is_file():
            build_split(root, split, spec, cameras, out, progress)
    return out


# ---- reading -----------------------------------------------------------------------------------

@dataclass
class CachedSample:
    """The fields of ``sng.sample.Sample`` that the cache keeps (images decoded, per camera)."""
    scene_id: str
    map_name: str
    t: float
    images: dict[str, np.ndarray]    # camera -> (H, W, 3) uint8 RGB at the model input size
    ego_pose: np.ndarray             # (3,)
    ego_state: np.ndarray            # (4,)
    ego_history: np.ndarray          # (5, 7)
    route_xy: np.ndarray             # (P, 2)
    maneuvers: np.ndarray            # (K, 4)
    command: int
    future: np.ndarray               # (8, 3) [GT]
    route_s: float
    tags: list[str] = field(default_factory=list)
    traffic_lights: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (n, 3)

    @property
    def image_front(self) -> np.ndarray:
        """The front camera, decoded (the feature builder takes a uint8 image as is)."""
        return self.images["front"]


class CachedSplit:
    """Read-only view of one cached split; arrays are memory-mapped lazily in each process
    (DataLoader workers each map the files; pickling carries only the folder)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        meta_file = self.path / "meta.json"
        if not meta_file.is_file():
            raise ValueError(f"{self.path}: not a complete cache split (no meta.json)")
        self.meta = json.loads(meta_file.read_text())
        if self.meta.get("format") != CACHE_FORMAT:
            raise ValueError(f"{meta_file}: format {self.meta.get('format')!r}, expected "
                             f"{CACHE_FORMAT!r}")
        self.cameras = tuple(self.meta["cameras"])
        self.tag_names = list(self.meta["tags"])
        self._arrays: dict[str, np.ndarray] = {}
        self._pid = -1
        n = len(self)
        for k in [*SAMPLE_ARRAYS, "tags", *(f"image_{c}" for c in self.cameras)]:
            if len(self.array(k)) != n:
                raise ValueError(f"{self.path / (k + '.npy')}: {len(self.array(k))} rows, "
                                 f"meta.json says {n}")
        if len(self.array("light_offsets")) != n + 1:
            raise ValueError(f"{self.path / 'light_offsets.npy'}: "
                             f"{len(self.array('light_offsets'))} rows, expected {n + 1}")

    def __len__(self) -> int:
        return int(self.meta["samples"])

    def array(self, name: str) -> np.ndarray:
        if self._pid != os.getpid():
            self._arrays, self._pid = {}, os.getpid()
        if name not in self._arrays:
            path = self.path / f"{name}.npy"
            if not path.is_file():
                raise ValueError(f"{path}: missing from the cache")
            self._arrays[name] = np.load(path, mmap_mode="r")
        return self._arrays[name]

    def image(self, i: int, camera: str = "front") -> np.ndarray:
        if camera not in self.cameras:
            raise ValueError(f"camera {camera!r}: not cached (cached: {list(self.cameras)})")
        return np.asarray(self.array(f"image_{camera}")[i])

    def tags(self, i: int) -> list[str]:
        return [self.tag_names[j] for j in np.flatnonzero(self.array("tags")[i])]

    def sample(self, i: int) -> CachedSample:
        if not 0 <= i < len(self):
            raise IndexError(f"{self.path}: sample {i} out of range [0, {len(self)})")
        a = self.array
        s = int(a("scene")[i])
        ro, mo, lo = a("route_offsets"), a("maneuver_offsets"), a("light_offsets")
        return CachedSample(
            scene_id=self.meta["scene_ids"][s], map_name=self.meta["map_names"][s],
            t=float(a("t")[i]), images={c: self.image(i, c) for c in self.cameras},
            ego_pose=np.array(a("ego_pose")[i]), ego_state=np.array(a("ego_state")[i]),
            ego_history=np.array(a("ego_history")[i]),
            route_xy=np.array(a("route_xy")[ro[s]:ro[s + 1]]),
            maneuvers=np.array(a("maneuvers")[mo[s]:mo[s + 1]]), command=int(a("command")[i]),
            future=np.array(a("future")[i]), route_s=float(a("route_s")[i]), tags=self.tags(i),
            traffic_lights=np.array(a("traffic_lights")[lo[i]:lo[i + 1]]))

    def __getstate__(self) -> dict:
        st = self.__dict__.copy()
        st["_arrays"], st["_pid"] = {}, -1
        return st


def main(argv: list[str] | None = None) -> int:
    """``sng-train cache``: build (or check) the training cache of a dataset."""
    p = argparse.ArgumentParser(prog="sng-train cache", description=main.__doc__)
    p.add_argument("--config", help="training YAML (its model image spec and data section)")
    p.add_argument("--data", help="dataset folder (default: the config's data.root)")
    p.add_argument("--splits", default="train,val,test", help="comma-separated splits")
    p.add_argument("overrides", nargs="*", help="key.sub=value, as for training")
    args = p.parse_args(argv)
    splits = tuple(s for s in args.splits.split(",") if s)
    cfg = load_config(args.config, args.overrides)
    root = sng.repo_path(args.data or cfg["data"]["root"])
    mcfg = model_config(cfg)
    spec = preprocessing_spec(mcfg.vision)
    cameras = cached_cameras(cfg["data"]["cameras"], mcfg.cameras)
    cache_root = sng.repo_path(cfg["data"]["cache_dir"]) if cfg["data"]["cache_dir"] else ""
    out = ensure_cache(root, spec, cameras, splits, cache_root, progress=True)
    for split in splits:
        cs = CachedSplit(out / split)
        print(f"{out / split}: {len(cs)} samples, {cs.meta['scenes']} scenes, tags "
              f"{cs.tag_names}, built in {cs.meta['build_s']} s")
    return 0

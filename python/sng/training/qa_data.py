"""SNG-QA training data: world samples joined with their QA pairs through the training cache.

The QA files (``sng-qa generate``, ``python/sng/qa/README.md``) are read once per split and their
text re-encoded with the model's tokenizer; the ids are written beside the cached split, so a
training run reads neither shards nor JSON:

    <cache split>/qa-<key>/meta.json            written last: counts, types, left-out pairs
    .../pair_sample.npy (M,) i8    cache index of each pair's sample (pairs sorted by it)
    .../pair_type.npy (M,) i1      index into meta["types"]
    .../text_ids.npy (sum T,) i4 + text_offsets.npy (M + 1,) i8
                                   [bos] prompt [eos] [bos] answer [eos] per pair
    .../prompt_len.npy (M,) i4     tokens of [bos] prompt [eos] (the masked part)
    .../sample_offsets.npy (N + 1,) i8   pairs of cache sample i: sample_offsets[i] .. [i + 1]

Join: a QA line's ``id`` is ``<source shard>:<sample>:<type>``; ``sample`` indexes the source
shard, and the cache holds the split's shards in the dataset manifest's order (as
``SampleDataset``), so cache index = offset of the shard + sample. Key: sha256 of {format, the QA
manifest's sha256 (it lists each QA file's and each source shard's sha256), the token table's
sha256, the question types, the text lengths}: other QA data, another tokenizer or other lengths
get another folder. A pair whose prompt or answer is longer than the model's
``decoder.max_prompt_tokens`` / ``max_answer_tokens`` is left out (counted in meta.json).

Which pair an item trains on: ``pick_pair`` draws, from the item's seed (``data.noise_seed`` of
(train.seed, epoch, position): new each epoch, the same after a resume), "no text" with
probability ``qa.plain_share`` (the trajectory-only forward, the runtime's planning contract),
else one of the sample's pairs uniformly. Validation uses a fixed pair per sample.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import torch

import sng
from sng.qa import phrases as P
from sng.qa.model_text import TextEncoder, prompt_text
from sng.training import cache as cache_mod
from sng.training.cache import CachedSplit, manifest_sha256
from sng.training.data import CachedWorldSplit, cache_folder, features, finish_splits, tokenizer_dir
from sng.training.world_data import FeatureTransform, data_hash
from sng.world.dataset import load_manifest

QA_CACHE_FORMAT = "sng-qa-cache-1"
PICK_SALT = 0x9A51   # separates the pair draw from the path noise and the navigation dropout


def qa_manifest(root: str | Path) -> dict:
    path = Path(root) / "manifest.json"
    if not path.is_file():
        raise ValueError(f"qa.root {str(root)!r}: no manifest.json (run sng-qa generate)")
    return json.loads(path.read_text())


def qa_hash(root: str | Path) -> str:
    return hashlib.sha256((Path(root) / "manifest.json").read_bytes()).hexdigest()


def qa_key(root: str | Path, table: dict, types: tuple[str, ...], max_prompt: int,
           max_answer: int) -> dict:
    return {"format": QA_CACHE_FORMAT, "qa_manifest_sha256": qa_hash(root),
            "token_table_sha256": hashlib.sha256(
                json.dumps(table, sort_keys=True).encode()).hexdigest(),
            "types": list(types), "max_prompt_tokens": int(max_prompt),
            "max_answer_tokens": int(max_answer)}


def check_types(types: list[str] | tuple[str, ...]) -> tuple[str, ...]:
    bad = [t for t in types if t not in P.QUESTION_TYPES]
    if bad or not types:
        raise ValueError(f"qa.types: {list(types)!r}: expected a non-empty list of "
                         f"{P.QUESTION_TYPES}")
    return tuple(types)


def _shard_offsets(data_root: Path, split: str) -> tuple[dict[str, int], int]:
    offsets, n = {}, 0
    for s in load_manifest(data_root)["shards"]:
        if s["split"] == split:
            offsets[s["path"]] = n
            n += int(s["samples"])
    return offsets, n


def build_qa_split(qa_root: Path, data_root: Path, split: str, cache_split: Path, table: dict,
                   types: tuple[str, ...], max_prompt: int, max_answer: int) -> Path:
    """Write (atomically) and return ``cache_split/qa-<key>``; a complete folder is reused."""
    key = qa_key(qa_root, table, types, max_prompt, max_answer)
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    final = cache_split / f"qa-{digest}"
    if (final / "meta.json").is_file():
        return final
    manifest = qa_manifest(qa_root)
    if manifest["dataset"]["manifest_sha256"] != manifest_sha256(data_root):
        raise ValueError(f"qa.root {str(qa_root)!r}: made from dataset manifest "
                         f"{manifest['dataset']['manifest_sha256'][:12]}, data.root "
                         f"{str(data_root)!r} has {manifest_sha256(data_root)[:12]}")
    n = len(CachedSplit(cache_split))
    offsets, total = _shard_offsets(data_root, split)
    if total != n:
        raise ValueError(f"{cache_split}: {n} cached samples, the dataset's {split} shards hold "
                         f"{total}")
    missing = sorted(set(offsets) - {e["source"] for e in manifest["shards"]})
    if missing:
        raise ValueError(f"qa.root {str(qa_root)!r}: no QA file for {len(missing)} {split} "
                         f"shards (first {missing[0]}); run sng-qa generate on all splits")
    enc = TextEncoder(table)
    rows: list[tuple[int, int, list[int], int]] = []
    left_out = {"prompt_too_long": 0, "answer_too_long": 0}
    for entry in manifest["shards"]:
        if entry["split"] != split:
            continue
        base = offsets[entry["source"]]
        with open(qa_root / entry["path"]) as f:
            for line in f:
                r = json.loads(line)
                if r["type"] not in types:
                    continue
                if not 0 <= int(r["sample"]) < int(entry["samples"]):
                    raise ValueError(f"{qa_root / entry['path']}: id {r['id']!r} sample out of "
                                     f"range [0, {entry['samples']})")
                try:
                    prompt = enc(prompt_text(r["question"], r["tbt_text"]), max_prompt)
                except ValueError as e:
                    if "more than" not in str(e):
                        raise
                    left_out["prompt_too_long"] += 1
                    continue
                try:
                    answer = enc(r["answer"], max_answer)
                except ValueError as e:
                    if "more than" not in str(e):
                        raise
                    left_out["answer_too_long"] += 1
                    continue
                rows.append((base + int(r["sample"]), types.index(r["type"]), prompt + answer,
                             len(prompt)))
    rows.sort(key=lambda x: (x[0], x[1]))
    tmp = cache_split / f"qa-{digest}.partial-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    sample = np.array([r[0] for r in rows], np.int64)
    np.save(tmp / "pair_sample.npy", sample)
    np.save(tmp / "pair_type.npy", np.array([r[1] for r in rows], np.int8))
    np.save(tmp / "prompt_len.npy", np.array([r[3] for r in rows], np.int32))
    np.save(tmp / "text_ids.npy", np.concatenate([np.asarray(r[2], np.int32) for r in rows])
            if rows else np.zeros(0, np.int32))
    np.save(tmp / "text_offsets.npy", np.cumsum([0] + [len(r[2]) for r in rows]).astype(np.int64))
    np.save(tmp / "sample_offsets.npy", np.searchsorted(sample, np.arange(n + 1)).astype(np.int64))
    counts = {t: int((np.array([r[1] for r in rows]) == i).sum()) for i, t in enumerate(types)}
    (tmp / "meta.json").write_text(json.dumps({
        **key, "split": split, "samples": n, "pairs": len(rows), "pairs_by_type": counts,
        "samples_with_pairs": int((np.diff(np.searchsorted(sample, np.arange(n + 1))) > 0).sum()),
        "left_out": left_out}, indent=1))
    try:
        os.replace(tmp, final)
    except OSError:                         # another process finished it first
        shutil.rmtree(tmp, ignore_errors=True)
    return final


class QaPairs:
    """Read-only view of one ``qa-<key>`` folder (memory-mapped lazily per process)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not (self.path / "meta.json").is_file():
            raise ValueError(f"{self.path}: not a complete QA cache (no meta.json)")
        self.meta = json.loads((self.path / "meta.json").read_text())
        self.types = tuple(self.meta["types"])
        self._arrays: dict[str, np.ndarray] = {}
        self._pid = -1

    def array(self, name: str) -> np.ndarray:
        if self._pid != os.getpid():
            self._arrays, self._pid = {}, os.getpid()
        if name not in self._arrays:
            self._arrays[name] = np.load(self.path / f"{name}.npy", mmap_mode="r")
        return self._arrays[name]

    def pairs_of(self, sample: int) -> range:
        so = self.array("sample_offsets")
        return range(int(so[sample]), int(so[sample + 1]))

    def text(self, pair: int) -> tuple[np.ndarray, int, str]:
        """(text ids, prompt length, question type) of a pair."""
        to = self.array("text_offsets")
        ids = np.array(self.array("text_ids")[to[pair]:to[pair + 1]], np.int64)
        return ids, int(self.array("prompt_len")[pair]), self.types[int(self.array(
            "pair_type")[pair])]

    def __getstate__(self) -> dict:
        st = self.__dict__.copy()
        st["_arrays"], st["_pid"] = {}, -1
        return st


def pick_pair(pairs: range, seed: int | None, plain_share: float, position: int) -> int:
    """The pair an item trains on (-1 = none, the trajectory-only forward). With a seed
    (training): "none" with probability ``plain_share``, else uniform over ``pairs``; without
    (validation): the pair ``position`` mod the count, so validation covers every type."""
    if len(pairs) == 0:
        return -1
    if seed is None:
        return pairs[position % len(pairs)]
    u = np.random.default_rng([int(seed), PICK_SALT]).random(2)
    if u[0] < plain_share:
        return -1
    return pairs[min(int(u[1] * len(pairs)), len(pairs) - 1)]


class QaWorldSplit(CachedWorldSplit):
    """A cached world split whose items also carry QA text: ``text_ids`` (T,) int64 (empty for
    an item without text), ``prompt_len``, ``qa_type`` (index into ``types``, -1 = none). Batches
    need ``collate`` (text padded to the batch's longest). Navigation dropout applies only to
    items without text (an answer about the TBT needs the TBT)."""

    def __init__(self, path: Path, qa_path: Path, transform: Any, plain_transform: Any,
                 max_samples: int, path_noise: bool, seed: int, plain_share: float,
                 pad: int) -> None:
        super().__init__(path, transform, max_samples, path_noise, seed)
        self.qa = QaPairs(qa_path)
        self.plain_transform = plain_transform    # with navigation dropout (items w/o text)
        self.plain_share = plain_share
        self.pad = pad

    def __getitem__(self, key: int | tuple[int, int]) -> dict[str, torch.Tensor]:
        i, j, seed = self._key(key)
        pair = pick_pair(self.qa.pairs_of(j), seed, self.plain_share, i)
        sample = self.cached.sample(j)
        image = cache_mod.normalize(sample.images["front"], self.spec)
        transform = self.plain_transform if pair < 0 else self.transform
        feats = transform(sample, image=image, noise_seed=seed, extra_images={
            c: sample.images[c] for c in transform.cfg.cameras[1:]})
        feats["index"] = torch.tensor(i)
        if pair < 0:
            feats["text_ids"] = torch.zeros(0, dtype=torch.int64)
            feats["prompt_len"] = torch.tensor(0)
            feats["qa_type"] = torch.tensor(-1)
        else:
            ids, plen, qtype = self.qa.text(pair)
            feats["text_ids"] = torch.from_numpy(ids)
            feats["prompt_len"] = torch.tensor(plen)
            feats["qa_type"] = torch.tensor(self.qa.types.index(qtype))
        return feats

    def collate(self, items: list[dict[str, torch.Tensor]]) -> dict[str, torch.Tensor]:
        return collate_text(items, self.pad)


def collate_text(items: list[dict[str, torch.Tensor]], pad: int) -> dict[str, torch.Tensor]:
    """Default collation of the fixed-size fields; ``text_ids`` padded to the longest (B, T)
    with ``text_valid`` (B, T) and ``answer_mask`` (B, T): True at the positions whose next token
    is an answer target (the answer's words and its [eos])."""
    from torch.utils.data import default_collate
    texts = [it["text_ids"] for it in items]
    batch = default_collate([{k: v for k, v in it.items() if k != "text_ids"} for it in items])
    t = max([len(x) for x in texts] + [1])
    ids = torch.full((len(texts), t), pad, dtype=torch.int64)
    valid = torch.zeros(len(texts), t, dtype=torch.bool)
    target = torch.zeros(len(texts), t, dtype=torch.bool)
    for r, x in enumerate(texts):
        ids[r, :len(x)] = x
        valid[r, :len(x)] = True
        plen = int(batch["prompt_len"][r])
        if len(x):
            target[r, plen:len(x) - 1] = True    # the answer's [bos] .. last word predict next
    batch.update(text_ids=ids, text_valid=valid, answer_mask=target)
    return batch


def qa_losses(logits: torch.Tensor, text_ids: torch.Tensor,
              answer_mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Cross-entropy of the answer tokens (mean over them; 0 when the batch has none), the
    number of answer tokens, and the number predicted right (greedy)."""
    n = answer_mask.sum()
    if int(n) == 0:
        zero = logits.sum() * 0.0
        return zero, n, n
    pred = logits[:, :-1][answer_mask[:, :-1]].float()            # (n, V)
    target = text_ids[:, 1:][answer_mask[:, :-1]]                  # (n,)
    ce = torch.nn.functional.cross_entropy(pred, target)
    return ce, n, (pred.argmax(-1) == target).sum()


def qa_dir_name(qa_root: Path, table: dict, types: tuple[str, ...], d: Any) -> str:
    """The folder name ``build_qa_split`` writes under a cache split for these QA settings."""
    key = qa_key(qa_root, table, types, d.max_prompt_tokens, d.max_answer_tokens)
    return "qa-" + hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


def build(cfg: dict, mcfg: Any, prepare_cache: bool = True) -> tuple:
    """(train, val, tokenizer, data hash) of a QA model (``model.qa``): the cached world splits
    of ``sng.training.data.build`` joined with the QA pairs at ``qa.root``."""
    data, qa = cfg["data"], cfg["qa"]
    if tokenizer_dir(cfg):
        raise ValueError(f"train.tokenizer_dir {tokenizer_dir(cfg)!r}: QA training needs the "
                         "project's word-level tokenizer (the runtime decodes answer ids word by "
                         "word); leave tokenizer_dir empty")
    root, tokenizer, train_t, val_t = features(cfg, mcfg)
    qa_root = sng.repo_path(qa["root"])
    types = check_types(qa["types"])
    table = tokenizer.token_table()
    seed = int(cfg["train"]["seed"])
    noise = bool(data["path_noise"])
    split = data["val_split"]
    out = cache_folder(cfg, mcfg, root, prepare_cache)
    d = mcfg.decoder
    qa_dirs = {}
    for name in ("train", split):
        qa_dirs[name] = (build_qa_split(qa_root, root, name, out / name, table, types,
                                        d.max_prompt_tokens, d.max_answer_tokens)
                         if prepare_cache else out / name / qa_dir_name(qa_root, table, types, d))
    qa_t = FeatureTransform(mcfg, table, noise)               # no navigation dropout
    pad = int(table["pad"])
    train = QaWorldSplit(out / "train", qa_dirs["train"], qa_t, train_t,
                         int(data["max_train_samples"]), noise, seed, float(qa["plain_share"]), pad)
    val = QaWorldSplit(out / split, qa_dirs[split], val_t, val_t, 0, False, seed, 0.0, pad)
    finish_splits(cfg, root, train, val)
    return train, val, tokenizer, f"{data_hash(root)}+qa:sha256:{qa_hash(qa_root)}"

"""The shortcut the issue allows: one vision encoder trained once on the world, frozen, its
tokens cached, shared by the ablation runs (the paper starts every run from pretrained SigLIP).

The encoder is the vision tower (``SngVla.vision``: patch embedding, ViT, post-layernorm) of the
encoder run's checkpoint (specs.ENCODER, seed 0). A run trained with it:

- loads those weights into its own vision tower and freezes them (requires_grad False: AdamW
  skips them, the checkpoint and the export carry them unchanged, so the exported file runs the
  tower at inference like any other);
- in training steps, reads the tower's output for each sample from the token cache
  ``<work>/tokens/<key>/tokens_<camera>.npy`` ((N, patches, width) float32 over the train
  split's positions, written once per (encoder checkpoint, dataset, image spec, cameras, train
  subset)) instead of running it; validation runs the tower itself;
- every CHECK_EVERY steps (and at the first) compares the cached tokens with the tower run on the
  batch's own images and raises when they differ by more than CHECK_TOLERANCE (a cache that
  does not belong to the data or the encoder cannot go unnoticed).

The trainer (``sng.training.trainer``) has no hook for this: ``frozen_vision`` replaces its
module-level ``build_model`` and ``model_inputs`` for the duration of one ``train`` call (the
worker process of one run, ``runs.worker``). The change that would make this adapter a trainer
option is listed in this folder's README ("Trainer support it would need").
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch

from sng.experiments.ids import file_sha256, sha256_json
from sng.features import preprocessing_spec
from sng.models import camera_input
from sng.models.layers import SiglipVision
from sng.training import data as world_splits
from sng.training import trainer
from sng.training.config import model_config
from sng.training.trainer import load_checkpoint

TOKENS_FORMAT = "sng-vision-tokens-1"
CHECK_EVERY = 500        # [steps] cached tokens compared with the tower on the batch's images
CHECK_TOLERANCE = 1e-4   # max abs difference allowed (float32 tower, batch composition)
BATCH = 64               # samples per tower pass while writing the cache


def encoder_weights(checkpoint: Path) -> dict[str, torch.Tensor]:
    """The ``vision.*`` tensors of a training checkpoint (names without the prefix)."""
    ckpt = load_checkpoint(checkpoint)
    out = {k[len("vision."):]: v for k, v in ckpt["model"].items() if k.startswith("vision.")}
    if not out:
        raise ValueError(f"encoder checkpoint {checkpoint}: no vision.* tensors (arch "
                         f"{ckpt.get('model_config', {}).get('arch')!r} has no vision tower)")
    return out


def train_split(cfg: dict):
    """(train split, ModelConfig) exactly as the trainer builds them for ``cfg``."""
    mcfg = model_config(cfg)
    train, _, _, data_hash = world_splits.build(cfg, mcfg, prepare_cache=True)
    return train, mcfg, data_hash


def token_key(cfg: dict, encoder_sha: str, train, mcfg, data_hash: str) -> str:
    return sha256_json({"format": TOKENS_FORMAT, "encoder_sha256": encoder_sha,
                        "data_hash": data_hash, "image": preprocessing_spec(mcfg.vision),
                        "cameras": list(mcfg.cameras), "vision": mcfg.to_dict()["vision"],
                        "positions": hashlib.sha256(np.asarray(train.indices, np.int64)
                                                    .tobytes()).hexdigest()})


def image_inputs(mcfg) -> list[str]:
    return ["image", *(camera_input(c) for c in mcfg.cameras[1:])]


def build_tokens(cfg: dict, encoder_checkpoint: Path, tokens_root: Path) -> Path:
    """The token cache folder for ``cfg``'s train split and the encoder (written if missing)."""
    train, mcfg, data_hash = train_split(cfg)
    if mcfg.arch != "sng_vla":
        raise ValueError(f"frozen vision: model.arch={mcfg.arch!r} has no SigLIP-layout tower")
    sha = file_sha256(encoder_checkpoint)
    out = Path(tokens_root) / token_key(cfg, sha, train, mcfg, data_hash)[:16]
    if (out / "meta.json").is_file():
        return out
    tower = SiglipVision(mcfg.vision)
    tower.load_state_dict(encoder_weights(encoder_checkpoint))
    tower.eval()
    tmp = out.with_name(out.name + f".partial-{os.getpid()}")
    tmp.mkdir(parents=True, exist_ok=True)
    names = image_inputs(mcfg)
    n = len(train)
    arrays = {}
    with torch.no_grad():
        for start in range(0, n, BATCH):
            items = [train[i] for i in range(start, min(n, start + BATCH))]
            for name in names:
                feats = tower(torch.stack([it[name] for it in items]).float()).numpy()
                if name not in arrays:
                    arrays[name] = np.lib.format.open_memmap(
                        tmp / f"tokens_{name}.npy", "w+", np.float32, (n, *feats.shape[1:]))
                arrays[name][start:start + len(items)] = feats
    for a in arrays.values():
        a.flush()
    (tmp / "meta.json").write_text(json.dumps({
        "format": TOKENS_FORMAT, "encoder_checkpoint": str(encoder_checkpoint),
        "encoder_sha256": sha, "data_hash": data_hash, "samples": n, "inputs": names,
        "shape": list(next(iter(arrays.values())).shape)}, indent=1))
    if out.exists():                 # another process finished first: keep its folder
        shutil.rmtree(tmp)
    else:
        os.replace(tmp, out)
    return out


class TokenLookup:
    """The vision tower's forward in training steps: the cached tokens of the batch's samples,
    one camera after the other in the model's camera order (SngVla.plan's call order)."""

    def __init__(self, tower: torch.nn.Module, folder: Path, names: list[str]) -> None:
        self.tower = tower
        self.tower_forward = tower.forward          # the real forward (validation, checks)
        self.arrays = [np.load(folder / f"tokens_{n}.npy", mmap_mode="r") for n in names]
        self.positions: np.ndarray | None = None
        self.calls = 0
        self.steps = 0

    def set_batch(self, index: torch.Tensor | None) -> None:
        self.positions = None if index is None else index.numpy().astype(np.int64)
        self.calls = 0

    def __call__(self, image: torch.Tensor) -> torch.Tensor:
        if not self.tower.training or self.positions is None:
            return self.tower_forward(image)
        cam = self.calls % len(self.arrays)
        if cam == 0:
            self.steps += 1
        self.calls += 1
        tokens = torch.from_numpy(np.ascontiguousarray(self.arrays[cam][self.positions]))
        if self.steps % CHECK_EVERY == 1 or CHECK_EVERY == 1:
            with torch.no_grad():
                real = self.tower_forward(image.float())
            diff = float((real - tokens).abs().max())
            if diff > CHECK_TOLERANCE:
                raise RuntimeError(f"frozen vision: cached tokens of camera input {cam} differ "
                                   f"from the tower's output by {diff:.3g} (> {CHECK_TOLERANCE}) "
                                   "at batch positions " + str(self.positions[:8].tolist()))
        return tokens.to(image.device)


@contextmanager
def frozen_vision(cfg: dict, encoder_checkpoint: Path, tokens_root: Path) -> Iterator[None]:
    """Inside: ``sng.training.trainer.train(cfg)`` trains with the encoder's tower frozen and
    its tokens read from the cache (built first when missing)."""
    folder = build_tokens(cfg, encoder_checkpoint, tokens_root)
    weights = encoder_weights(encoder_checkpoint)
    build_model, model_inputs = trainer.build_model, trainer.model_inputs
    lookups: list[TokenLookup] = []

    def frozen_build(mcfg):
        model = build_model(mcfg)
        model.vision.load_state_dict(weights)
        model.vision.requires_grad_(False)
        lookup = TokenLookup(model.vision, folder, image_inputs(mcfg))
        model.vision.forward = lookup
        lookups.append(lookup)
        return model

    def indexed_inputs(batch, device, mcfg):
        for lookup in lookups:
            lookup.set_batch(batch.get("index"))
        return model_inputs(batch, device, mcfg)

    trainer.build_model, trainer.model_inputs = frozen_build, indexed_inputs
    try:
        yield
    finally:
        trainer.build_model, trainer.model_inputs = build_model, model_inputs

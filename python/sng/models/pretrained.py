"""Load a user's local Hugging Face checkpoints into SNG-VLA by parameter-name mapping.

- Qwen2 / Qwen2.5 (``Qwen2ForCausalLM`` or ``Qwen2Model`` folder, ``*.safetensors``):
  ``model.<name>`` (or ``<name>`` for a bare Qwen2Model) -> ``decoder.<name>``; ``lm_head`` is
  tied to the embeddings and is skipped.
- SigLIP (``SiglipModel`` or ``SiglipVisionModel`` folder): ``vision_model.<name>`` ->
  ``vision.<name>`` (a bare SiglipVisionModel saved by transformers 5 has no prefix); the
  pooling head (``vision_model.head.*``) and the text tower are skipped.
Nothing is downloaded: the folders must exist locally. Shapes must match the config (use the
``paper`` preset for Qwen2.5-0.5B + siglip-so400m-patch14-384).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from safetensors.torch import load_file
from torch import nn


def _read_safetensors(folder: Path) -> dict[str, torch.Tensor]:
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"pretrained folder {str(folder)!r}: not a directory")
    files = sorted(folder.glob("*.safetensors"))
    if not files:
        raise ValueError(f"pretrained folder {str(folder)!r}: no *.safetensors file")
    state: dict[str, torch.Tensor] = {}
    for f in files:
        state.update(load_file(str(f)))
    return state


def _copy(target: nn.Module, mapped: dict[str, torch.Tensor], source: str) -> int:
    own = target.state_dict()
    missing = sorted(set(own) - set(mapped))
    if missing:
        raise ValueError(f"{source}: checkpoint lacks {len(missing)} parameters, e.g. "
                         f"{missing[:3]}")
    for name, value in mapped.items():
        if name not in own:
            continue
        if own[name].shape != value.shape:
            raise ValueError(f"{source}: parameter {name} has shape {tuple(value.shape)}, the "
                             f"model expects {tuple(own[name].shape)} (wrong preset?)")
    target.load_state_dict({k: v.to(own[k].dtype) for k, v in mapped.items() if k in own})
    return len(own)


def load_qwen2(decoder: nn.Module, folder: str | Path) -> int:
    """Copy a Qwen2 checkpoint's decoder weights into ``decoder`` (a Qwen2Decoder). Returns the
    number of tensors loaded."""
    state = _read_safetensors(Path(folder))
    mapped = {}
    for key, value in state.items():
        if key.startswith("lm_head."):
            continue
        name = key.removeprefix("model.")
        mapped[name] = value
    return _copy(decoder, mapped, f"Qwen2 checkpoint {folder}")


def load_siglip(vision: nn.Module, folder: str | Path) -> int:
    """Copy a SigLIP checkpoint's vision tower into ``vision`` (a SiglipVision)."""
    state = _read_safetensors(Path(folder))
    prefix = "vision_model." if any(k.startswith("vision_model.") for k in state) else ""
    mapped = {}
    for key, value in state.items():
        if not key.startswith(prefix) or key.startswith(prefix + "head."):
            continue
        mapped[key[len(prefix):]] = value
    return _copy(vision, mapped, f"SigLIP checkpoint {folder}")


def checkpoint_config(folder: str | Path) -> dict:
    """The ``config.json`` of a Hugging Face folder (to check it against a preset)."""
    path = Path(folder) / "config.json"
    if not path.is_file():
        raise ValueError(f"pretrained folder {str(folder)!r}: no config.json")
    return json.loads(path.read_text())

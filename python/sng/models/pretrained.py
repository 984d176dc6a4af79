"""Load a user's local Hugging Face Qwen2 / SigLIP checkpoints into SNG-VLA, strictly.

- Qwen2 / Qwen2.5 (``Qwen2ForCausalLM`` or bare ``Qwen2Model`` folder): ``model.<name>`` (or
  ``<name>``) -> ``decoder.<name>``; ``lm_head.weight`` -> ``decoder.lm_head.weight`` when the
  model's head is untied (``DecoderConfig.tie_word_embeddings=False``). A tied model accepts an
  ``lm_head.weight`` only when it equals the embedding matrix.
- SigLIP (``SiglipModel`` or ``SiglipVisionModel`` folder): ``vision_model.<name>`` (or
  ``<name>``, a bare SiglipVisionModel saved by transformers 5) -> ``vision.<name>``; the text
  tower, ``logit_scale`` / ``logit_bias`` and the pooling head (``head.*``) are skipped.

Strict by default: ``config.json`` is compared field by field with the model's config, every
checkpoint tensor must have a place in the model and every model tensor a source, shapes must
agree, and a SigLIP position grid must equal the model's patch grid. All problems are gathered
into one ValueError naming the field or tensor and both values. ``partial=True`` turns them
into one UserWarning and loads every tensor whose name and shape fit, leaving the rest as
initialised. ``load_siglip(..., interpolate_pos_encoding=True)`` resamples a checkpoint's
square position grid to the model's grid once, as transformers' ``interpolate_pos_encoding``
does per call (bicubic, ``align_corners=False``).

Files: with ``model.safetensors.index.json`` exactly the shards its ``weight_map`` names are
read (each tensor must be in the file the index names); without it, ``model.safetensors`` only.
Other ``*.safetensors`` files in the folder are ignored, as transformers ignores them.
``pytorch_model.bin`` is not read: unpickling it can run code stored in the file.
Nothing is downloaded: the folders must exist locally.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
import torch.nn.functional as F
from safetensors.torch import load_file
from torch import nn

SAFETENSORS_FILE = "model.safetensors"
INDEX_FILE = "model.safetensors.index.json"
# Buffers older transformers versions saved and every version recomputes: never parameters.
RECOMPUTED_BUFFERS = ("rotary_emb.inv_freq", "embeddings.position_ids")
# transformers' class defaults for fields a config.json may omit (transformers writes only the
# fields that differ from them in some versions; siglip-so400m-patch14-384's vision_config does).
QWEN2_DEFAULTS = {"vocab_size": 151936, "hidden_size": 4096, "intermediate_size": 22016,
                  "num_hidden_layers": 32, "num_attention_heads": 32, "hidden_act": "silu",
                  "rms_norm_eps": 1e-6, "rope_theta": 10000.0, "tie_word_embeddings": False,
                  "use_sliding_window": False}
SIGLIP_VISION_DEFAULTS = {"hidden_size": 768, "intermediate_size": 3072,
                          "num_hidden_layers": 12, "num_attention_heads": 12, "num_channels": 3,
                          "image_size": 224, "patch_size": 16, "hidden_act": "gelu_pytorch_tanh",
                          "layer_norm_eps": 1e-6}
_LIST_MAX = 4  # tensor names quoted per problem


def _read_safetensors(folder: Path) -> dict[str, torch.Tensor]:
    """The checkpoint's tensors by the file rule above."""
    if not folder.is_dir():
        raise ValueError(f"pretrained folder {str(folder)!r}: not a directory")
    index_path = folder / INDEX_FILE
    if index_path.is_file():
        return _read_index(folder, index_path)
    if (folder / SAFETENSORS_FILE).is_file():
        return load_file(str(folder / SAFETENSORS_FILE))
    others = sorted(p.name for p in folder.glob("*.safetensors"))
    bins = sorted(p.name for p in folder.glob("pytorch_model*.bin"))
    if others:
        raise ValueError(f"pretrained folder {str(folder)!r}: no {SAFETENSORS_FILE} and no "
                         f"{INDEX_FILE}, only {others}: which files form the checkpoint is "
                         f"unknown without the shard index")
    if bins:
        raise ValueError(f"pretrained folder {str(folder)!r}: holds {bins} but no "
                         f"{SAFETENSORS_FILE}: .bin checkpoints are not supported (safetensors "
                         f"only), because unpickling one can run code stored in the file; "
                         f"convert it with transformers (from_pretrained, then save_pretrained, "
                         f"which writes safetensors)")
    raise ValueError(f"pretrained folder {str(folder)!r}: no {SAFETENSORS_FILE} (nor "
                     f"{INDEX_FILE})")


def _read_index(folder: Path, index_path: Path) -> dict[str, torch.Tensor]:
    where = f"{index_path}"
    weight_map = json.loads(index_path.read_text()).get("weight_map")
    if not isinstance(weight_map, dict) or not weight_map:
        raise ValueError(f"{where}: no weight_map (tensor name -> file)")
    state: dict[str, torch.Tensor] = {}
    for name in sorted(set(weight_map.values())):
        if not isinstance(name, str) or Path(name).name != name:
            raise ValueError(f"{where}: names {name!r}, not a file name in the folder")
        if not (folder / name).is_file():
            raise ValueError(f"{where}: names {name}, which is not in the folder")
        for key, value in load_file(str(folder / name)).items():
            if weight_map.get(key) != name:
                raise ValueError(f"{where}: tensor {key} is in {name} but the index maps it to "
                                 f"{weight_map.get(key)}")
            state[key] = value
    absent = sorted(set(weight_map) - set(state))
    if absent:
        raise ValueError(f"{where}: {len(absent)} tensors are not in the file the index names, "
                         f"e.g. {absent[0]} (index: {weight_map[absent[0]]})")
    return state


def checkpoint_config(folder: str | Path) -> dict:
    """The ``config.json`` of a Hugging Face folder."""
    path = Path(folder) / "config.json"
    if not path.is_file():
        raise ValueError(f"pretrained folder {str(folder)!r}: no config.json (needed to check "
                         f"the checkpoint against the model's config)")
    return json.loads(path.read_text())


def _names(names: list[str]) -> str:
    shown = ", ".join(names[:_LIST_MAX])
    return shown + (f", ... ({len(names) - _LIST_MAX} more)" if len(names) > _LIST_MAX else "")


def _plural(n: int) -> str:
    return f"{n} tensor" + ("" if n == 1 else "s")


def _compare(hf: dict, defaults: dict, pairs: list[tuple[str, str, Any]], part: str,
             problems: list[str]) -> None:
    """Append a problem for each (HF field, our field, our value) pair that differs."""
    for hf_name, our_name, ours in pairs:
        value = hf.get(hf_name)
        if value is None:
            value = defaults[hf_name]
        same = (math.isclose(value, ours, rel_tol=1e-9)
                if isinstance(ours, float) and isinstance(value, (int, float))
                else value == ours)
        if not same:
            problems.append(f"config.json {hf_name}={value!r}, the model has "
                            f"ModelConfig.{part}.{our_name}={ours!r}")


def _require(hf: dict, defaults: dict, name: str, ok: Callable[[Any], bool], value_doc: str,
             problems: list[str]) -> None:
    """Append a problem when a field the model cannot vary has another value."""
    value = hf.get(name, defaults.get(name))
    if not ok(value):
        problems.append(f"config.json {name}={value!r}, the model supports only {value_doc}")


def _qwen2_config_problems(hf: dict, cfg: Any) -> list[str]:
    problems: list[str] = []
    d = {**QWEN2_DEFAULTS,
         "num_key_value_heads": hf.get("num_attention_heads") or QWEN2_DEFAULTS[
             "num_attention_heads"]}
    _require(hf, d, "model_type", lambda v: v == "qwen2", "'qwen2'", problems)
    rope = hf.get("rope_parameters") or {}
    theta = rope.get("rope_theta", hf.get("rope_theta"))      # transformers 5 | 4 layout
    _compare({**hf, "rope_theta": theta}, d, [
        ("hidden_size", "hidden_size", cfg.hidden_size),
        ("num_hidden_layers", "num_layers", cfg.num_layers),
        ("num_attention_heads", "num_heads", cfg.num_heads),
        ("num_key_value_heads", "num_kv_heads", cfg.num_kv_heads),
        ("intermediate_size", "intermediate_size", cfg.intermediate_size),
        ("vocab_size", "vocab_size", cfg.vocab_size),
        ("rope_theta", "rope_theta", cfg.rope_theta),
        ("rms_norm_eps", "rms_norm_eps", cfg.rms_norm_eps),
        ("tie_word_embeddings", "tie_word_embeddings", cfg.tie_word_embeddings),
    ], "decoder", problems)
    _require(hf, d, "hidden_act", lambda v: v == "silu", "'silu' (SwiGLU)", problems)
    _require(hf, d, "use_sliding_window", lambda v: not v, "false (full attention)", problems)
    _require(hf, d, "layer_types", lambda v: v is None or set(v) <= {"full_attention"},
             "full_attention layers", problems)
    _require(hf, d, "head_dim", lambda v: v is None or v == cfg.hidden_size // cfg.num_heads,
             f"hidden_size / num_heads = {cfg.hidden_size // cfg.num_heads}", problems)
    rope_type = rope.get("rope_type", "default")
    if rope_type != "default":
        problems.append(f"config.json rope_parameters.rope_type={rope_type!r}, the model "
                        f"supports only 'default' (no RoPE scaling)")
    scaling = hf.get("rope_scaling")
    if scaling and not (isinstance(scaling, dict)
                        and scaling.get("rope_type", scaling.get("type")) == "default"):
        problems.append(f"config.json rope_scaling={scaling!r}, the model supports only null "
                        f"(no RoPE scaling)")
    return problems


def _siglip_vision_config(hf: dict) -> dict:
    """The vision part of a SiglipModel's config.json, or a SiglipVisionModel's own."""
    if hf.get("model_type") == "siglip":
        return {"model_type": "siglip_vision_model", **(hf.get("vision_config") or {})}
    return hf


def _siglip_config_problems(hf: dict, cfg: Any) -> list[str]:
    problems: list[str] = []
    d = SIGLIP_VISION_DEFAULTS
    _require(hf, d, "model_type", lambda v: v == "siglip_vision_model",
             "'siglip' or 'siglip_vision_model'", problems)
    _compare(hf, d, [
        ("hidden_size", "hidden_size", cfg.hidden_size),
        ("num_hidden_layers", "num_layers", cfg.num_layers),
        ("num_attention_heads", "num_heads", cfg.num_heads),
        ("intermediate_size", "intermediate_size", cfg.intermediate_size),
        ("patch_size", "patch_size", cfg.patch_size),
        ("layer_norm_eps", "layer_norm_eps", cfg.layer_norm_eps),
    ], "vision", problems)
    _require(hf, d, "hidden_act", lambda v: v == "gelu_pytorch_tanh", "'gelu_pytorch_tanh'",
             problems)
    _require(hf, d, "num_channels", lambda v: v == 3, "3 (RGB)", problems)
    return problems


def _load(target: nn.Module, mapped: dict[str, tuple[str, torch.Tensor]], unplaced: list[str],
          problems: list[str], ckpt_name: Callable[[str], str], source: str,
          partial: bool, loader: str, skip: frozenset[str] = frozenset()) -> int:
    """Copy ``mapped`` (model name -> (checkpoint name, tensor)) into ``target``; ``unplaced``
    are checkpoint tensors with no model name; ``skip`` model tensors not to take from the
    checkpoint (their problem is already in ``problems``)."""
    own = target.state_dict()
    unexpected = sorted(unplaced + [c for n, (c, _) in mapped.items() if n not in own])
    missing = sorted(ckpt_name(n) for n in own if n not in mapped and n not in skip)
    if unexpected:
        problems.append(f"the model lacks {_plural(len(unexpected))}: {_names(unexpected)}")
    if missing:
        problems.append(f"the checkpoint lacks {_plural(len(missing))}: {_names(missing)}")
    fit, reshaped = {}, []
    for name, (cname, value) in sorted(mapped.items()):
        if name not in own or name in skip:
            continue
        if own[name].shape != value.shape:
            reshaped.append(f"tensor {cname} has shape {tuple(value.shape)}, the model expects "
                            f"{tuple(own[name].shape)}")
            continue
        fit[name] = value.to(own[name].dtype)
    problems.extend(reshaped[:_LIST_MAX])
    if len(reshaped) > _LIST_MAX:
        problems.append(f"... and {len(reshaped) - _LIST_MAX} more tensors of another shape")
    if problems:
        text = f"{source} does not fit the model:\n  - " + "\n  - ".join(problems)
        if not partial:
            raise ValueError(text + f"\n({loader}(..., partial=True) loads the tensors that fit)")
        warnings.warn(text + f"\n(partial load: {len(fit)} of {len(own)} model tensors loaded)",
                      UserWarning, stacklevel=3)
    target.load_state_dict(fit, strict=not partial)
    return len(fit)


def _recomputed(key: str) -> bool:
    return key.endswith(RECOMPUTED_BUFFERS)


def load_qwen2(decoder: nn.Module, folder: str | Path, *, partial: bool = False) -> int:
    """Copy a Qwen2 checkpoint into ``decoder`` (a Qwen2Decoder). Raises ValueError naming every
    config field and tensor that does not fit, unless ``partial`` (then one UserWarning and only
    the tensors that fit are loaded). Returns the number of tensors loaded."""
    folder = Path(folder)
    state = _read_safetensors(folder)
    cfg = decoder.cfg
    hf = checkpoint_config(folder)
    problems = _qwen2_config_problems(hf, cfg)
    prefix = "model." if any(k.startswith("model.") for k in state) else ""
    mapped, unplaced = {}, []
    for key, value in state.items():
        if _recomputed(key):
            continue
        if key == "lm_head.weight":
            if not cfg.tie_word_embeddings:
                mapped["lm_head.weight"] = (key, value)
            elif not torch.equal(value, state.get(prefix + "embed_tokens.weight", value[:0])):
                if hf.get("tie_word_embeddings", QWEN2_DEFAULTS["tie_word_embeddings"]):
                    problems.append(f"lm_head.weight differs from {prefix}embed_tokens.weight "
                                    f"though config.json ties them")
                else:                   # an untied head: its config problem is listed
                    unplaced.append(key)
        elif key.startswith(prefix):
            mapped[key[len(prefix):]] = (key, value)
        else:
            unplaced.append(key)
    return _load(decoder, mapped, unplaced, problems,
                 lambda n: n if n == "lm_head.weight" else prefix + n,
                 f"Qwen2 checkpoint {folder}", partial, "load_qwen2")


def load_siglip(vision: nn.Module, folder: str | Path, *, partial: bool = False,
                interpolate_pos_encoding: bool = False) -> int:
    """Copy a SigLIP checkpoint's vision tower into ``vision`` (a SiglipVision). Strict and
    ``partial`` as ``load_qwen2``; ``interpolate_pos_encoding`` resamples a position grid that
    differs from the model's patch grid (bicubic, as transformers) instead of refusing it."""
    folder = Path(folder)
    state = _read_safetensors(folder)
    cfg = vision.cfg
    hf = _siglip_vision_config(checkpoint_config(folder))
    problems = _siglip_config_problems(hf, cfg)
    prefix = "vision_model." if any(k.startswith("vision_model.") for k in state) else ""
    mapped, unplaced = {}, []
    for key, value in state.items():
        if (_recomputed(key) or key.startswith(("text_model.", prefix + "head."))
                or key in ("logit_scale", "logit_bias")):
            continue
        if key.startswith(prefix):
            mapped[key[len(prefix):]] = (key, value)
        else:
            unplaced.append(key)
    skip = frozenset()
    pos = "embeddings.position_embedding.weight"
    if pos in mapped:                   # the grid, not only the number of positions
        cname, table = mapped[pos]
        side, grid = math.isqrt(table.shape[0]), vision.embeddings.grid
        if side * side != table.shape[0]:
            problems.append(f"tensor {cname} has {table.shape[0]} positions, not a square grid")
            skip = frozenset({pos})
        elif (side, side) != grid and interpolate_pos_encoding:
            mapped[pos] = (cname, _resample_grid(table, side, grid))
        elif (side, side) != grid:
            problems.append(
                f"position-embedding grid {side} x {side} (config.json image_size="
                f"{hf.get('image_size', SIGLIP_VISION_DEFAULTS['image_size'])!r}, patch_size="
                f"{hf.get('patch_size', SIGLIP_VISION_DEFAULTS['patch_size'])!r}), the model's "
                f"is {grid[0]} x {grid[1]} (ModelConfig.vision.image_height="
                f"{cfg.image_height}, image_width={cfg.image_width}, patch_size="
                f"{cfg.patch_size}); load_siglip(..., interpolate_pos_encoding=True) resamples "
                f"it as transformers does")
            skip = frozenset({pos})
    return _load(vision, mapped, unplaced, problems, lambda n: prefix + n,
                 f"SigLIP checkpoint {folder}", partial, "load_siglip", skip)


def _resample_grid(table: torch.Tensor, side: int, grid: tuple[int, int]) -> torch.Tensor:
    """(side*side, C) row-major position table -> (gh*gw, C) float32, bicubic with
    align_corners=False, as transformers' SiglipVisionEmbeddings.interpolate_pos_encoding."""
    c = table.shape[1]
    x = table.float().reshape(1, side, side, c).permute(0, 3, 1, 2)      # (1, C, side, side)
    x = F.interpolate(x, size=grid, mode="bicubic", align_corners=False)  # (1, C, gh, gw)
    return x.permute(0, 2, 3, 1).reshape(grid[0] * grid[1], c)

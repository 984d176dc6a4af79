"""Export a checkpoint to TorchScript ``models/<name>.pt`` with its metadata inside.

Extra files (torch.jit ``_extra_files``): ``metadata.json`` (format_version, name, config, input
spec, image preprocessing, path, the vehicle it plans for (``sng.vehicle.EGO``), torch version,
training data hash, validation metrics; strict JSON: a non-finite number is written as null) and
``token_table.json`` (see sng/models/tokenizer.py). A copy of the metadata is written beside the
file as ``<name>.json``. The export is checked against the eager model on fresh inputs with a
batch size other than the traced one (max abs difference must be <= 1e-5).
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import torch
from tokenizers import Tokenizer

from sng.features import preprocessing_spec
from sng.models import INPUT_NAMES, ModelConfig, build_model, camera_input, input_names, input_spec
from sng.models.tokenizer import TbtTokenizer
from sng.training.trainer import load_checkpoint
from sng.vehicle import EGO

FORMAT_VERSION = 1
PARITY_TOLERANCE = 1e-5


def example_inputs(cfg: ModelConfig, batch: int, seed: int) -> dict[str, torch.Tensor]:
    """Random inputs valid for ``cfg`` (ids below 4 + vocab, a partly masked path and text)."""
    g = torch.Generator().manual_seed(seed)
    length, n = cfg.decoder.max_text_tokens, cfg.num_path_points
    text_len = torch.randint(2, length + 1, (batch, 1), generator=g)
    tbt_mask = torch.arange(length)[None] < text_len
    path_len = torch.randint(1, n + 1, (batch, 1), generator=g)
    return {
        "tbt_ids": torch.randint(0, cfg.decoder.vocab_size, (batch, length), generator=g),
        "tbt_mask": tbt_mask,
        "path": torch.randn(batch, n, 2, generator=g) * 20.0,
        "path_mask": (torch.arange(n)[None] < path_len).float(),
        "command": torch.randint(0, 4, (batch,), generator=g),
        "image": torch.randn(batch, 3, cfg.vision.image_height, cfg.vision.image_width,
                             generator=g),
        "ego": torch.randn(batch, 4, generator=g) * 3.0,
        **{camera_input(c): torch.randn(batch, 3, cfg.vision.image_height,
                                        cfg.vision.image_width, generator=g)
           for c in cfg.cameras[1:]},
        **({"lights": _example_lights(batch, g)} if cfg.lights else {}),
    }


def _example_lights(batch: int, g: torch.Generator) -> torch.Tensor:
    """(B, 4) valid traffic-light channels: a random colour or none, ahead in [0, 1]."""
    colour = torch.randint(0, 4, (batch,), generator=g)                 # 3 = no light
    onehot = torch.nn.functional.one_hot(colour, 4)[:, :3].float()
    ahead = torch.where(colour < 3, torch.rand(batch, generator=g), torch.ones(batch))
    return torch.cat([onehot, ahead[:, None]], dim=1)


class _LightsWithoutNarrow(torch.nn.Module):
    """A planner that reads ``lights`` but not the narrow camera, with the traced file's forward
    ``(..., ego, lights)``: ``Planner.forward`` has ``image_front_narrow`` before ``lights``, and
    the runtime checks the file's argument names against its input_spec."""

    def __init__(self, model: torch.nn.Module) -> None:
        super().__init__()
        self.model = model

    def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                ego: torch.Tensor, lights: torch.Tensor) -> torch.Tensor:
        return self.model(tbt_ids, tbt_mask, path, path_mask, command, image, ego, None, lights)


def load_planner(checkpoint: str | Path, **config_overrides: object) -> tuple:
    """(eager model in eval mode, ModelConfig, checkpoint dict)."""
    ckpt = load_checkpoint(checkpoint)
    data = dict(ckpt["model_config"])
    data.update(config_overrides)
    cfg = ModelConfig.from_dict(data)
    model = build_model(cfg)
    model.load_state_dict(ckpt["model"])
    return model.eval(), cfg, ckpt


def export(checkpoint: str | Path, out: str | Path, name: str | None = None,
           **config_overrides: object) -> dict:
    """Write the TorchScript file and its ``.json`` beside it; returns the metadata with
    ``parity_max_abs_diff`` added."""
    model, cfg, ckpt = load_planner(checkpoint, **config_overrides)
    if ckpt.get("tokenizer") is None:
        raise ValueError(f"checkpoint {checkpoint}: has no tokenizer (trained on synthetic "
                         "data?); a token table cannot be exported")
    # the table the model trained with (a local HF folder's, see sng/models/hf_tokenizer.py);
    # checkpoints from before it was stored hold the project tokenizer only
    table = ckpt.get("token_table") or TbtTokenizer(
        Tokenizer.from_str(ckpt["tokenizer"]), cfg.decoder.max_text_tokens).token_table()
    name = name or cfg.name
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    trace_in = example_inputs(cfg, 2, seed=0)
    with torch.no_grad(), warnings.catch_warnings():
        # nn.MultiheadAttention's shape checks read sizes as Python values; they hold for every
        # batch size (checked below on batches 1 and 3), so the tracer's warning is noise here.
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        torch.manual_seed(0)
        args = tuple(trace_in[k] for k in input_names(cfg))
        if cfg.qa:
            traced = torch.jit.trace_module(model, qa_trace_inputs(model, cfg, args),
                                            check_trace=False)
        elif cfg.lights and "front_narrow" not in cfg.cameras:
            traced = torch.jit.trace(_LightsWithoutNarrow(model), args, check_trace=False)
        else:
            traced = torch.jit.trace(model, args, check_trace=False)
    metadata = {
        "format_version": FORMAT_VERSION,
        "name": name,
        "config": cfg.to_dict(),
        "input_spec": input_spec(cfg),
        "image_preprocessing": preprocessing_spec(cfg.vision),
        "path": {"num_points": cfg.num_path_points, "spacing_m": cfg.path_spacing_m,
                 "noise": "off at inference (SngParams defaults)"},
        "vehicle": EGO.metadata(),
        "navigation": cfg.navigation,
        "command_override": cfg.command_override,
        "torch_version": torch.__version__,
        "training_data_hash": ckpt.get("data_hash", ""),
        "training_step": ckpt.get("step", 0),
        "validation_metrics": ckpt.get("val", {}),
        "training_config": ckpt.get("config", {}),
    }
    if cfg.qa:
        metadata["qa"] = qa_metadata(cfg, table)
    torch.jit.save(traced, str(out), _extra_files={
        "metadata.json": strict_json(metadata, indent=1),
        "token_table.json": json.dumps(table)})
    # parity: reload the file and compare with eager on batch sizes other than the traced one
    loaded = torch.jit.load(str(out))
    diff = 0.0
    for batch in (1, 3):
        check = example_inputs(cfg, batch, seed=batch)
        with torch.no_grad():
            torch.manual_seed(1)
            want = model(**check)
            torch.manual_seed(1)
            got = loaded(*(check[k] for k in input_names(cfg)))
        diff = max(diff, (want - got).abs().max().item())
    if cfg.qa:
        diff = max(diff, qa_parity(model, loaded, cfg))
    metadata["parity_max_abs_diff"] = diff
    out.with_suffix(".json").write_text(strict_json(metadata, indent=1))
    if diff > PARITY_TOLERANCE:
        raise RuntimeError(f"export parity failed: max abs diff {diff:.3g} > {PARITY_TOLERANCE}")
    return metadata


def _finite_or_none(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def strict_json(value, indent: int | None = None) -> str:
    """RFC 8259 JSON of ``value``: NaN and infinities (a metric of an empty group) become null,
    which every JSON parser reads (the runtime's nlohmann-json refuses NaN)."""
    return json.dumps(_finite_or_none(value), indent=indent, allow_nan=False)


def model_cameras(path: str | Path) -> tuple[str, ...]:
    """The cameras an exported file reads: "front", then one per extra image_<camera> input of
    its metadata input_spec (files without an input_spec read the front camera only)."""
    meta, _ = read_extra_files(path)
    names = [i["name"] for i in meta.get("input_spec", {}).get("inputs", [])]
    return ("front", *(n.removeprefix("image_") for n in names[len(INPUT_NAMES):]
                       if n.startswith("image_")))


# ---- SNG-QA (cfg.qa) -------------------------------------------------------------------------
# The file then has, besides forward (the planning contract), the traced methods of the QA mode
# (sng/models/sng_vla.py): qa_prefill(prompt_ids, prompt_valid, <forward inputs>) -> (logits,
# k, v, key_valid, next_position), qa_step(token, position, k, v, key_valid) -> (logits, k, v,
# key_valid) and qa_plan(text_ids, text_valid, <forward inputs>) -> trajectory. The greedy loop
# is the caller's (sng_vla.generate_answer, the C++ runtime's explainer): the methods are traced
# like forward (one model code path, no TorchScript-only Python), and the caller owns the token
# budget and the deadline. Tracing records sizes as size ops: the methods hold for any batch,
# prompt and cache length (checked below against eager on lengths other than the traced ones).

QA_METHODS = ("qa_prefill", "qa_step", "qa_plan")


def qa_trace_inputs(model: torch.nn.Module, cfg: ModelConfig, args: tuple) -> dict:
    """Example inputs of every method traced into a QA-capable file."""
    b = args[0].shape[0]
    g = torch.Generator().manual_seed(3)
    prompt = torch.randint(4, cfg.decoder.vocab_size, (b, 5), generator=g)
    valid = torch.ones(b, 5, dtype=torch.bool)
    _, k, v, kv, pos = model.qa_prefill(prompt, valid, *args)
    token = torch.randint(4, cfg.decoder.vocab_size, (b, 1), generator=g)
    text = torch.randint(4, cfg.decoder.vocab_size, (b, 9), generator=g)
    return {"forward": args, "qa_prefill": (prompt, valid, *args),
            "qa_step": (token, pos, k, v, kv),
            "qa_plan": (text, torch.ones(b, 9, dtype=torch.bool), *args)}


def qa_metadata(cfg: ModelConfig, table: dict) -> dict:
    """metadata.json["qa"]: what a caller needs to ask a question and read the answer."""
    from sng.models.tokenizer import PRE_TOKENIZER_RULE
    from sng.qa.model_text import runtime_prompts
    from sng.qa.phrases import QUESTION_TYPES
    if table.get("pre_tokenizer") != PRE_TOKENIZER_RULE:
        raise ValueError(f"model.qa: the token table's pre_tokenizer "
                         f"{table.get('pre_tokenizer')!r} is not the text rule")
    return {"format_version": 1, "methods": list(QA_METHODS),
            "max_prompt_tokens": cfg.decoder.max_prompt_tokens,
            "max_answer_tokens": cfg.decoder.max_answer_tokens,
            "text_layout": "[bos] prompt [eos] [bos] answer [eos]; generation starts after the "
                           "answer's [bos] and ends at [eos]",
            "question_types": list(QUESTION_TYPES), "prompts": runtime_prompts()}


def qa_parity(model: torch.nn.Module, loaded: torch.jit.ScriptModule, cfg: ModelConfig) -> float:
    """Max abs difference of the QA methods, file vs eager, on batch 1 and 3 with prompt and
    cache lengths other than the traced ones (prefill logits, 6 steps' logits, qa_plan)."""
    diff = 0.0
    for batch in (1, 3):
        x = example_inputs(cfg, batch, seed=10 + batch)
        args = [x[k] for k in input_names(cfg)]
        g = torch.Generator().manual_seed(batch)
        t = 4 + 3 * batch
        prompt = torch.randint(4, cfg.decoder.vocab_size, (batch, t), generator=g)
        valid = torch.ones(batch, t, dtype=torch.bool)
        valid[-1, t - 2:] = False                        # right padding in the last row
        with torch.no_grad():
            want = list(model.qa_prefill(prompt, valid, *args))
            got = list(loaded.qa_prefill(prompt, valid, *args))
            diff = max(diff, (want[0] - got[0]).abs().max().item())
            for step in range(6):
                token = want[0].argmax(-1, keepdim=True)
                pos = want[4] + step
                want[:4] = model.qa_step(token, pos, *want[1:4])
                got[:4] = loaded.qa_step(token, pos, *got[1:4])
                diff = max(diff, (want[0] - got[0]).abs().max().item())
            diff = max(diff, (model.qa_plan(prompt, valid, *args)
                              - loaded.qa_plan(prompt, valid, *args)).abs().max().item())
    return diff


def read_extra_files(path: str | Path) -> tuple[dict, dict]:
    """(metadata, token_table) stored inside an exported file."""
    extra = {"metadata.json": "", "token_table.json": ""}
    torch.jit.load(str(path), _extra_files=extra)
    return json.loads(extra["metadata.json"]), json.loads(extra["token_table.json"])

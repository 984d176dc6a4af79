"""A reference model with the exported-model contract: it follows the navigation path.

``forward(tbt_ids, tbt_mask, path, path_mask, command, image, ego) -> (B, 8, 3)`` puts the ego at
distance ``max(vx, 0) * t`` along the polyline origin -> path points (padding ignored, stopping at
the path's end), heading along the segment, for t = 0.5..4 s, then adds a small learned-looking
correction (a few linear layers over the TBT tokens, the command, a pooled image and the ego
state; at most ``correction_m`` metres / radians, 1 mm by default so that a closed loop that
tracks the plan is not pushed around by it; the parity test raises it) so that every input
reaches the output.

It is what the runtime's tests, benchmarks and demo use when no trained model is given: a real
TorchScript module saved with the same ``metadata.json`` and ``token_table.json`` extra files as
``sng/training/export.py`` writes, so ``sng_planner`` cannot tell it from a trained one.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from torch import nn

FORMAT_VERSION = 1
NUM_POSES = 8
DT_S = 0.5
#: The pre-tokenization rule the C++ encoder implements (sng/models/tokenizer.py).
PRE_TOKENIZER_RULE = ("ascii-only; split on ASCII whitespace [ \\t\\n\\v\\f\\r]; each of the "
                      "characters ( ) , . : is a word of its own wherever it occurs; case kept")
#: Words of the TBT sentences (anything else encodes as unk).
VOCAB = ["in", "m", "s", ",", ".", ":", "(", ")", "turn", "left", "right", "go", "straight",
         "keep", "u-turn", "enter", "the", "roundabout", "take", "exit", "first", "second",
         "third", "fourth", "fifth", "sixth", "then", "and", "follow", "road", "highway", "tunnel",
         "lane", "ramp", "merge", "arrive", "destination", "at", "none", "1", "2", "3", "4", "5",
         "6", "7", "8", "9", "0"]


class PathFollower(nn.Module):
    def __init__(self, vocab_size: int, image_height: int, image_width: int,
                 correction_m: float = 0.001, seed: int = 0) -> None:
        super().__init__()
        g = torch.Generator().manual_seed(seed)
        self.correction_m = correction_m
        self.times = nn.Parameter(torch.arange(1, NUM_POSES + 1, dtype=torch.float32) * DT_S,
                                  requires_grad=False)
        self.token_embed = nn.Embedding(vocab_size, 8)
        self.command_embed = nn.Embedding(4, 8)
        self.pool = nn.AdaptiveAvgPool2d((4, 4))
        self.image_proj = nn.Linear(3 * 4 * 4, 8)
        self.ego_proj = nn.Linear(4, 8)
        self.head = nn.Linear(8, NUM_POSES * 3)
        with torch.no_grad():
            for p in self.parameters():
                if p is not self.times:
                    p.copy_(torch.randn(p.shape, generator=g) * 0.5)

    def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                ego: torch.Tensor) -> torch.Tensor:
        b = path.shape[0]
        pts = torch.cat([torch.zeros(b, 1, 2, dtype=path.dtype), path], dim=1)   # (B, N+1, 2)
        seg = pts[:, 1:] - pts[:, :-1]                                           # (B, N, 2)
        seg_len = torch.linalg.norm(seg, dim=-1) * path_mask                     # (B, N)
        cum = torch.cat([torch.zeros(b, 1, dtype=path.dtype), torch.cumsum(seg_len, 1)], 1)
        dist = torch.clamp(ego[:, 0:1], min=0.0) * self.times[None, :]           # (B, 8)
        dist = torch.minimum(dist, cum[:, -1:])
        idx = torch.searchsorted(cum[:, 1:].contiguous(), dist.contiguous())     # (B, 8)
        idx = torch.clamp(idx, 0, path.shape[1] - 1)
        start = torch.gather(cum, 1, idx)                                         # (B, 8)
        length = torch.gather(seg_len, 1, idx)
        frac = torch.where(length > 1e-9, (dist - start) / torch.clamp(length, min=1e-9),
                           torch.zeros_like(dist))
        seg_idx = idx[:, :, None].expand(b, idx.shape[1], 2)
        p0 = torch.gather(pts[:, :-1], 1, seg_idx)                                # (B, 8, 2)
        d = torch.gather(seg, 1, seg_idx)
        xy = p0 + frac[:, :, None] * d
        yaw = torch.atan2(d[:, :, 1], d[:, :, 0])
        yaw = torch.where(length > 1e-9, yaw, torch.zeros_like(yaw))
        base = torch.cat([xy, yaw[:, :, None]], dim=-1)                           # (B, 8, 3)

        m = tbt_mask.to(torch.float32)[:, :, None]
        tok = (self.token_embed(tbt_ids) * m).sum(1) / torch.clamp(m.sum(1), min=1.0)
        img = self.image_proj(self.pool(image).flatten(1))
        feat = torch.tanh(tok + self.command_embed(command) + img + self.ego_proj(ego))
        corr = torch.tanh(self.head(feat)).view(b, -1, 3) * self.correction_m
        return base + corr


def token_table(max_tokens: int = 32) -> dict:
    """A word-level table over VOCAB in the exported format (ids 0..3 = pad, unk, bos, eos)."""
    return {"max_tokens": max_tokens, "bos": 2, "eos": 3, "pad": 0, "unk": 1,
            "pre_tokenizer": PRE_TOKENIZER_RULE,
            "words": {w: [4 + i] for i, w in enumerate(VOCAB)}}


def metadata(name: str, image_width: int, image_height: int, num_points: int, spacing_m: float,
             max_tokens: int, interpolation: str) -> dict:
    inputs = [
        {"name": "tbt_ids", "dtype": "int64", "shape": ["B", max_tokens]},
        {"name": "tbt_mask", "dtype": "bool", "shape": ["B", max_tokens]},
        {"name": "path", "dtype": "float32", "shape": ["B", num_points, 2]},
        {"name": "path_mask", "dtype": "float32", "shape": ["B", num_points]},
        {"name": "command", "dtype": "int64", "shape": ["B"]},
        {"name": "image", "dtype": "float32", "shape": ["B", 3, image_height, image_width]},
        {"name": "ego", "dtype": "float32", "shape": ["B", 4]},
    ]
    return {
        "format_version": FORMAT_VERSION,
        "name": name,
        "config": {"arch": "path_follower", "num_path_points": num_points,
                   "path_spacing_m": spacing_m},
        "input_spec": {"inputs": inputs,
                       "output": {"name": "trajectory", "dtype": "float32",
                                  "shape": ["B", NUM_POSES, 3],
                                  "columns": ["x_m", "y_m", "yaw_rad"], "dt_s": DT_S}},
        "image_preprocessing": {"width": image_width, "height": image_height,
                                "channel_order": "RGB", "mean": [0.485, 0.456, 0.406],
                                "std": [0.229, 0.224, 0.225], "interpolation": interpolation,
                                "scale": 1.0 / 255.0, "layout": "CHW"},
        "path": {"num_points": num_points, "spacing_m": spacing_m},
        "torch_version": torch.__version__,
        "training_data_hash": "",
        "validation_metrics": {},
    }


def build(image_width: int = 64, image_height: int = 32, num_points: int = 4,
          spacing_m: float = 10.0, max_tokens: int = 32,
          correction_m: float = 0.001) -> tuple[PathFollower, dict, dict]:
    """(eager module, metadata, token table)."""
    table = token_table(max_tokens)
    model = PathFollower(4 + len(VOCAB), image_height, image_width, correction_m).eval()
    meta = metadata("path_follower", image_width, image_height, num_points, spacing_m,
                    max_tokens, "area")
    return model, meta, table


def save(path: str | Path, **kwargs: object) -> dict:
    """Script the model and save it with its extra files; returns the metadata."""
    model, meta, table = build(**kwargs)  # type: ignore[arg-type]
    scripted = torch.jit.script(model)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    torch.jit.save(scripted, str(path), _extra_files={"metadata.json": json.dumps(meta),
                                                       "token_table.json": json.dumps(table)})
    return meta

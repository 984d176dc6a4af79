"""Baselines in the same stack (same inputs, same outputs, same training loop).

- ``Transfuser``: a camera-only Transfuser-like planner: a strided CNN over the front image, a
  status token from [command one-hot (4), velocity (2), acceleration (2)] through one linear layer
  (as NAVSIM feeds Transfuser; docs/definitions.md section 2), 8 trajectory queries decoded against
  [image tokens, status token, navigation tokens]. With navigation "path"/"tbt"/"path_tbt" the SNG
  enters as extra key/value tokens (the paper's plug-and-play claim) and the command is zeroed.
- ``EgoMlp``: the AD-MLP-style ego-status planner: an MLP over ego state (+ command one-hot with
  navigation "command").
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from sng.models.config import EGO_CHANNELS, NUM_COMMANDS, NUM_WAYPOINTS, ModelConfig
from sng.models.planner import PathEncoder, Planner


class _QueryDecoderLayer(nn.Module):
    """Pre-norm transformer decoder layer: query self-attention, cross-attention, FFN."""

    def __init__(self, hidden: int, heads: int) -> None:
        super().__init__()
        self.norm1, self.norm2, self.norm3 = (nn.LayerNorm(hidden) for _ in range(3))
        self.self_attn = nn.MultiheadAttention(hidden, heads, batch_first=True)
        self.cross_attn = nn.MultiheadAttention(hidden, heads, batch_first=True)
        self.ffn = nn.Sequential(nn.Linear(hidden, 4 * hidden), nn.GELU(),
                                 nn.Linear(4 * hidden, hidden))

    def forward(self, q: torch.Tensor, mem: torch.Tensor, mem_pad: torch.Tensor) -> torch.Tensor:
        h = self.norm1(q)
        q = q + self.self_attn(h, h, h, need_weights=False)[0]
        h = self.norm2(q)
        q = q + self.cross_attn(h, mem, mem, key_padding_mask=mem_pad, need_weights=False)[0]
        return q + self.ffn(self.norm3(q))


class Transfuser(Planner):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__(cfg)
        hidden = cfg.baseline_hidden
        layers, c_in = [], 3
        for c in cfg.cnn_channels:
            layers += [nn.Conv2d(c_in, c, 3, stride=2, padding=1), nn.GroupNorm(8, c), nn.ReLU()]
            c_in = c
        self.cnn = nn.Sequential(*layers)
        stride = 2 ** len(cfg.cnn_channels)
        gh = -(-cfg.vision.image_height // stride)
        gw = -(-cfg.vision.image_width // stride)
        self.img_proj = nn.Linear(c_in, hidden)
        # one position embedding over the tokens of every camera (the CNN is shared)
        self.img_pos = nn.Parameter(torch.randn(1, len(cfg.cameras) * gh * gw, hidden) * 0.02)
        self.status = nn.Linear(NUM_COMMANDS + EGO_CHANNELS, hidden)
        self.path_encoder = PathEncoder(cfg.num_path_points,
                                        cfg.num_path_points * cfg.path_spacing_m, hidden)
        self.tbt_embed = nn.Embedding(cfg.decoder.vocab_size, hidden)
        self.tbt_pos = nn.Parameter(torch.randn(1, cfg.decoder.max_text_tokens, hidden) * 0.02)
        self.queries = nn.Parameter(torch.randn(1, NUM_WAYPOINTS, hidden) * 0.02)
        self.layers = nn.ModuleList(_QueryDecoderLayer(hidden, 4)
                                    for _ in range(cfg.baseline_layers))
        self.head = nn.Sequential(nn.LayerNorm(hidden), nn.Linear(hidden, hidden), nn.GELU(),
                                  nn.Linear(hidden, 3))

    def plan(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
             path_mask: torch.Tensor, command: torch.Tensor, images: list[torch.Tensor],
             ego: torch.Tensor) -> torch.Tensor:
        b = ego.shape[0]
        fmaps = [self.cnn(im).flatten(2).transpose(1, 2) for im in images]   # (B, h w, C) each
        img = self.img_proj(torch.cat(fmaps, dim=1)) + self.img_pos
        onehot = F.one_hot(command, NUM_COMMANDS).float()
        if not self.uses("command"):
            onehot = onehot * 0.0
        status = self.status(torch.cat([onehot, ego], dim=-1))[:, None]   # (B, 1, H)
        mem = [img, status]
        valid = [torch.ones(b, img.shape[1] + 1, dtype=torch.bool, device=ego.device)]
        if self.uses("path"):
            mem.append(self.path_encoder(path, path_mask))
            valid.append(path_mask > 0.5)
        if self.uses("tbt"):
            n = tbt_ids.shape[1]
            mem.append(self.tbt_embed(tbt_ids) + self.tbt_pos[:, :n])
            valid.append(tbt_mask)
        memory = torch.cat(mem, dim=1)
        pad = ~torch.cat(valid, dim=1)
        q = self.queries.expand(b, -1, -1)
        for layer in self.layers:
            q = layer(q, memory, pad)
        return self.head(q)                                            # (B, 8, 3)


class EgoMlp(Planner):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__(cfg)
        hidden = cfg.baseline_hidden
        self.mlp = nn.Sequential(nn.Linear(EGO_CHANNELS + NUM_COMMANDS, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(),
                                 nn.Linear(hidden, NUM_WAYPOINTS * 3))

    def plan(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
             path_mask: torch.Tensor, command: torch.Tensor, images: list[torch.Tensor],
             ego: torch.Tensor) -> torch.Tensor:
        onehot = F.one_hot(command, NUM_COMMANDS).float()
        if not self.uses("command"):
            onehot = onehot * 0.0
        out = self.mlp(torch.cat([ego, onehot], dim=-1))
        return out.view(-1, NUM_WAYPOINTS, 3)

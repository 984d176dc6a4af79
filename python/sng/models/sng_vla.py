"""SNG-VLA (paper section III-C): a LLaVA-style planner reading Sequential Navigation Guidance.

Sequence fed to the causal decoder, in the paper's order:
    [F_T text (L) | F_P path (N) | F_M image (N' per camera) | F_E ego (4) | Q_W queries (8)]
With navigation "command" the text segment is one start token + one command token; with "path"
or "none" it is one start token (so every position has a valid key). The 8 waypoint hidden
states then cross-attend, with a learned navigation query added, to the decoder's hidden states
of the navigation segment (text + path), and an MLP maps each to (x, y, yaw).
The cross-attention layout is this project's reading of "interact with the navigation query
through a cross-attention module" (the official code is not released).
"""

from __future__ import annotations

import torch
from torch import nn

from sng.models.config import EGO_CHANNELS, NUM_COMMANDS, NUM_WAYPOINTS, ModelConfig
from sng.models.layers import Qwen2Decoder, SiglipVision, merge_tokens
from sng.models.planner import PathEncoder, Planner


class StateDropoutEncoder(nn.Module):
    """PlanTF-style state-dropout encoder: one token per ego channel (its own Linear(1, H) plus a
    learned channel embedding); in training each channel's value is dropped with probability p
    (its token keeps only the channel embedding); one self-attention block over the 4 tokens.
    ego (B, 4) -> (B, 4, H)."""

    def __init__(self, hidden: int, heads: int, p: float) -> None:
        super().__init__()
        self.p = p
        self.value_weight = nn.Parameter(torch.randn(EGO_CHANNELS, hidden) * 0.02)
        self.value_bias = nn.Parameter(torch.zeros(EGO_CHANNELS, hidden))
        self.channel = nn.Parameter(torch.randn(EGO_CHANNELS, hidden) * 0.02)
        self.attn = nn.MultiheadAttention(hidden, heads, batch_first=True)
        self.norm1 = nn.LayerNorm(hidden)
        self.norm2 = nn.LayerNorm(hidden)
        self.ffn = nn.Sequential(nn.Linear(hidden, 2 * hidden), nn.GELU(),
                                 nn.Linear(2 * hidden, hidden))

    def forward(self, ego: torch.Tensor) -> torch.Tensor:
        values = ego[:, :, None] * self.value_weight + self.value_bias    # (B, 4, H)
        if self.training and self.p > 0:
            keep = torch.rand(ego.shape[0], EGO_CHANNELS, 1, device=ego.device) >= self.p
            values = values * keep
        x = values + self.channel[None]
        h = self.norm1(x)
        x = x + self.attn(h, h, h, need_weights=False)[0]
        return x + self.ffn(self.norm2(x))


class SngVla(Planner):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__(cfg)
        v, d = cfg.vision, cfg.decoder
        hidden = d.hidden_size
        self.vision = SiglipVision(v)
        self.grid = (v.image_height // v.patch_size, v.image_width // v.patch_size)
        # linear projector from merged vision tokens into the decoder width
        self.projector = nn.Linear(v.hidden_size * v.downsample ** 2, hidden)
        # with several cameras (one shared vision tower) each camera's tokens get its embedding
        self.camera_embed = (nn.Parameter(torch.zeros(len(cfg.cameras), 1, hidden))
                             if len(cfg.cameras) > 1 else None)
        self.decoder = Qwen2Decoder(d)
        self.start_token = nn.Parameter(torch.randn(1, 1, hidden) * 0.02)
        self.command_embed = nn.Embedding(NUM_COMMANDS, hidden)
        self.path_encoder = PathEncoder(cfg.num_path_points,
                                        cfg.num_path_points * cfg.path_spacing_m, hidden)
        self.ego_encoder = StateDropoutEncoder(hidden, cfg.sde_heads, cfg.state_dropout)
        self.waypoint_queries = nn.Parameter(torch.randn(1, NUM_WAYPOINTS, hidden) * 0.02)
        self.nav_query = nn.Parameter(torch.randn(1, NUM_WAYPOINTS, hidden) * 0.02)
        self.nav_norm = nn.LayerNorm(hidden)
        self.nav_attn = nn.MultiheadAttention(hidden, cfg.nav_heads, batch_first=True)
        self.head = nn.Sequential(nn.LayerNorm(hidden), nn.Linear(hidden, hidden), nn.GELU(),
                                  nn.Linear(hidden, 3))

    def image_tokens(self, image: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) normalised image -> (B, N', hidden) projected, downsampled tokens."""
        feats = self.vision(image)                                           # (B, gh*gw, C)
        feats = merge_tokens(feats, self.grid, self.cfg.vision.downsample)   # (B, N', C*f*f)
        return self.projector(feats)

    def plan(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
             path_mask: torch.Tensor, command: torch.Tensor, images: list[torch.Tensor],
             ego: torch.Tensor) -> torch.Tensor:
        b = ego.shape[0]
        ones = torch.ones(b, 1, dtype=torch.bool, device=ego.device)
        # navigation segment: text (or start [+ command]) then path
        if self.uses("tbt"):
            nav = [self.decoder.embed_tokens(tbt_ids)]                       # (B, L, H)
            nav_valid = [tbt_mask]
        else:
            nav = [self.start_token.expand(b, -1, -1)]
            nav_valid = [ones]
            if self.uses("command"):
                nav.append(self.command_embed(command)[:, None])             # (B, 1, H)
                nav_valid.append(ones)
        if self.uses("path"):
            nav.append(self.path_encoder(path, path_mask))                   # (B, N, H)
            nav_valid.append(path_mask > 0.5)
        nav_x = torch.cat(nav, dim=1)
        nav_ok = torch.cat(nav_valid, dim=1)
        img = [self.image_tokens(im) for im in images]                       # (B, N', H) each
        if self.camera_embed is not None:
            img = [t + self.camera_embed[i] for i, t in enumerate(img)]
        img = torch.cat(img, dim=1)                                          # (B, C N', H)
        ego_x = self.ego_encoder(ego)                                        # (B, 4, H)
        queries = self.waypoint_queries.expand(b, -1, -1)                    # (B, 8, H)
        seq = torch.cat([nav_x, img, ego_x, queries], dim=1)                 # (B, S, H)
        rest = torch.ones(b, seq.shape[1] - nav_x.shape[1], dtype=torch.bool, device=ego.device)
        hidden = self.decoder(seq, torch.cat([nav_ok, rest], dim=1))         # (B, S, H)
        wp = hidden[:, -NUM_WAYPOINTS:]                                      # (B, 8, H)
        # waypoint states + navigation query attend to the navigation segment and themselves
        kv = self.nav_norm(torch.cat([hidden[:, :nav_x.shape[1]], wp], dim=1))
        kv_ok = torch.cat([nav_ok, torch.ones(b, NUM_WAYPOINTS, dtype=torch.bool,
                                              device=ego.device)], dim=1)
        q = self.nav_norm(wp + self.nav_query)
        wp = wp + self.nav_attn(q, kv, kv, key_padding_mask=~kv_ok, need_weights=False)[0]
        return self.head(wp)                                                 # (B, 8, 3)

"""SNG-VLA (paper section III-C): a LLaVA-style planner reading Sequential Navigation Guidance.

Sequence fed to the causal decoder, in the paper's order:
    [F_T text (L) | F_P path (N) | F_M image (N' per camera) | F_E ego (4) [| F_L light (1)]
     | Q_W queries (8)]
With navigation "command" the text segment is one start token + one command token; with "path"
or "none" it is one start token (so every position has a valid key). The 8 waypoint hidden
states then cross-attend, with a learned navigation query added, to the decoder's hidden states
of the navigation segment (text + path), and an MLP maps each to (x, y, yaw).
The cross-attention layout is this project's reading of "interact with the navigation query
through a cross-attention module" (the official code is not released).
F_L (``cfg.lights``, not in the paper): one token from the traffic-light input (config.
LIGHT_CHANNELS) by an MLP whose last layer starts at zero, so a model warm-started from one
without it plans as before until training moves it.
"""

from __future__ import annotations

import torch
from torch import nn

from sng.models.config import EGO_CHANNELS, LIGHT_CHANNELS, NUM_COMMANDS, NUM_WAYPOINTS, ModelConfig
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
        if cfg.qa:
            # tied LM head: N(0, 1/H) embeddings give logits of unit scale at start (the default
            # N(0, 1) gives a logit std of sqrt(H) ~ 14 and a first answer cross-entropy ~ 190)
            nn.init.normal_(self.decoder.embed_tokens.weight, std=hidden ** -0.5)
        self.start_token = nn.Parameter(torch.randn(1, 1, hidden) * 0.02)
        self.command_embed = nn.Embedding(NUM_COMMANDS, hidden)
        self.path_encoder = PathEncoder(cfg.num_path_points,
                                        cfg.num_path_points * cfg.path_spacing_m, hidden)
        self.ego_encoder = StateDropoutEncoder(hidden, cfg.sde_heads, cfg.state_dropout)
        if cfg.lights:
            self.light_encoder = nn.Sequential(nn.Linear(LIGHT_CHANNELS, hidden), nn.GELU(),
                                               nn.Linear(hidden, hidden))
            nn.init.zeros_(self.light_encoder[2].weight)
            nn.init.zeros_(self.light_encoder[2].bias)
            self.light_token = nn.Parameter(torch.randn(1, 1, hidden) * 0.02)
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

    def prefix(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
               path_mask: torch.Tensor, command: torch.Tensor, images: list[torch.Tensor],
               ego: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, int]:
        """The decoder input before the queries, ``[F_T | F_P | F_M | F_E]`` (B, P, H), its key
        validity (B, P) and the length of the navigation segment (text + path)."""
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
        ego_x = self.ego_encoder(ego[:, :EGO_CHANNELS])                      # (B, 4, H)
        parts = [nav_x, img, ego_x]
        if self.cfg.lights:                  # prepare() appended the light channels to ego
            parts.append(self.light_token + self.light_encoder(ego[:, EGO_CHANNELS:])[:, None])
        seq = torch.cat(parts, dim=1)                                        # (B, P, H)
        rest = torch.ones(b, seq.shape[1] - nav_x.shape[1], dtype=torch.bool, device=ego.device)
        return seq, torch.cat([nav_ok, rest], dim=1), nav_x.shape[1]

    def readout(self, nav_hidden: torch.Tensor, nav_ok: torch.Tensor,
                wp: torch.Tensor) -> torch.Tensor:
        """Waypoint states (B, 8, H) + navigation query attend to the navigation segment's
        states (B, Nn, H) and themselves -> (B, 8, 3) unscaled."""
        b = wp.shape[0]
        kv = self.nav_norm(torch.cat([nav_hidden, wp], dim=1))
        kv_ok = torch.cat([nav_ok, torch.ones(b, NUM_WAYPOINTS, dtype=torch.bool,
                                              device=wp.device)], dim=1)
        q = self.nav_norm(wp + self.nav_query)
        wp = wp + self.nav_attn(q, kv, kv, key_padding_mask=~kv_ok, need_weights=False)[0]
        return self.head(wp)                                                 # (B, 8, 3)

    def plan(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
             path_mask: torch.Tensor, command: torch.Tensor, images: list[torch.Tensor],
             ego: torch.Tensor) -> torch.Tensor:
        b = ego.shape[0]
        seq, ok, n_nav = self.prefix(tbt_ids, tbt_mask, path, path_mask, command, images, ego)
        queries = self.waypoint_queries.expand(b, -1, -1)                    # (B, 8, H)
        q_ok = torch.ones(b, NUM_WAYPOINTS, dtype=torch.bool, device=ego.device)
        hidden = self.decoder(torch.cat([seq, queries], dim=1),
                              torch.cat([ok, q_ok], dim=1))                  # (B, P + 8, H)
        return self.readout(hidden[:, :n_nav], ok[:, :n_nav], hidden[:, -NUM_WAYPOINTS:])

    # ---- SNG-QA mode (cfg.qa): the answer first, then the waypoint queries read it ---------
    # Positions (RoPE): the prefix 0..P-1 as in the planning forward (TBT padding included);
    # text token j of a row at P + (valid text tokens before it); the queries after the row's
    # last valid text token. Padding of the text segment is thus invisible (masked as keys, not
    # counted as positions): a row without text plans exactly as the trajectory-only forward.

    def _check_text(self, name: str, ids: torch.Tensor, valid: torch.Tensor | None,
                    batch: int) -> None:
        if torch.jit.is_tracing():
            return
        if ids.dtype != torch.int64 or ids.dim() != 2 or ids.shape[0] != batch:
            raise ValueError(f"input {name}: expected int64 (B={batch}, T), got {ids.dtype} "
                             f"{tuple(ids.shape)}")
        if bool(((ids < 0) | (ids >= self.cfg.decoder.vocab_size)).any()):
            raise ValueError(f"input {name}: ids outside [0, {self.cfg.decoder.vocab_size})")
        if valid is not None and (valid.dtype != torch.bool or valid.shape != ids.shape):
            raise ValueError(f"input {name} validity: expected bool {tuple(ids.shape)}, got "
                             f"{valid.dtype} {tuple(valid.shape)}")

    def qa_forward(self, text_ids: torch.Tensor, text_valid: torch.Tensor,
                   tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                   path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                   ego: torch.Tensor, image_front_narrow: torch.Tensor | None = None
                   ) -> tuple[torch.Tensor, torch.Tensor]:
        """Teacher-forced pass over ``[prefix | text | queries]``: text_ids (B, T) int64 (the
        question then the answer, each [bos] .. [eos]), text_valid (B, T) bool (False = padding;
        a row of all False plans without text). Returns the trajectory (B, 8, 3) scaled, read
        after the text, and the LM logits at the text positions (B, T, vocab): logits[:, t]
        predicts text_ids[:, t + 1]."""
        args = self.prepare(tbt_ids, tbt_mask, path, path_mask, command, image, ego,
                            image_front_narrow)
        self._check_text("text_ids", text_ids, text_valid, ego.shape[0])
        seq, ok, n_nav = self.prefix(*args)
        b, p = seq.shape[0], seq.shape[1]
        t = text_ids.shape[1]
        text_x = self.decoder.embed_tokens(text_ids)                         # (B, T, H)
        queries = self.waypoint_queries.expand(b, -1, -1)                    # (B, 8, H)
        q_ok = torch.ones(b, NUM_WAYPOINTS, dtype=torch.bool, device=ego.device)
        n_text = text_valid.long().cumsum(1)                                 # (B, T)
        pos_prefix = torch.arange(p, device=ego.device)[None].expand(b, -1)  # (B, P)
        pos_text = p + n_text - 1
        pos_q = (p + n_text[:, -1:]) + torch.arange(NUM_WAYPOINTS, device=ego.device)[None]
        positions = torch.cat([pos_prefix, pos_text, pos_q], dim=1)          # (B, P + T + 8)
        hidden = self.decoder(torch.cat([seq, text_x, queries], dim=1),
                              torch.cat([ok, text_valid, q_ok], dim=1), positions)
        logits = self.decoder.lm_logits(hidden[:, p:p + t])                  # (B, T, V)
        traj = self.readout(hidden[:, :n_nav], ok[:, :n_nav], hidden[:, -NUM_WAYPOINTS:])
        return traj * self.output_scale, logits

    def qa_plan(self, text_ids: torch.Tensor, text_valid: torch.Tensor,
                tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                ego: torch.Tensor, image_front_narrow: torch.Tensor | None = None
                ) -> torch.Tensor:
        """The waypoint pass after an answer (question + generated answer as text): (B, 8, 3)."""
        return self.qa_forward(text_ids, text_valid, tbt_ids, tbt_mask, path, path_mask,
                               command, image, ego, image_front_narrow)[0]

    def qa_prefill(self, prompt_ids: torch.Tensor, prompt_valid: torch.Tensor,
                   tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                   path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                   ego: torch.Tensor, image_front_narrow: torch.Tensor | None = None
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor,
                              torch.Tensor]:
        """Start of greedy generation: ``[prefix | prompt]`` with prompt_ids (B, T) = the
        question ([bos] .. [eos]) + the answer's [bos], prompt_valid (B, T) bool (right padding
        allowed). Returns the logits of each row's next token (B, vocab), the key/value caches
        (layers, B, h_kv, S, D), the key validity (B, S) and each row's next position (B, 1)."""
        args = self.prepare(tbt_ids, tbt_mask, path, path_mask, command, image, ego,
                            image_front_narrow)
        self._check_text("prompt_ids", prompt_ids, prompt_valid, ego.shape[0])
        seq, ok, _ = self.prefix(*args)
        b, p = seq.shape[0], seq.shape[1]
        n_text = prompt_valid.long().cumsum(1)                               # (B, T)
        positions = torch.cat([torch.arange(p, device=ego.device)[None].expand(b, -1),
                               p + n_text - 1], dim=1)
        valid = torch.cat([ok, prompt_valid], dim=1)                         # (B, S)
        hidden, k, v = self.decoder.forward_cached(
            torch.cat([seq, self.decoder.embed_tokens(prompt_ids)], dim=1), valid, positions,
            None, None)
        # each row's last valid prompt position (P + T - 1 without padding): the first index
        # where the running count of valid tokens reaches its end value
        last = p + n_text.argmax(1, keepdim=True)                            # (B, 1)
        h_last = hidden.gather(1, last[:, :, None].expand(-1, -1, hidden.shape[2]))
        logits = self.decoder.lm_logits(h_last)[:, 0]                        # (B, V)
        return logits, k, v, valid, p + n_text[:, -1:]

    def qa_step(self, token: torch.Tensor, position: torch.Tensor, k: torch.Tensor,
                v: torch.Tensor, valid: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """One greedy step: token (B, 1) int64 at position (B, 1) int64 after the caches of
        ``qa_prefill`` / an earlier step. Returns the next logits (B, vocab) and the caches and
        validity with the token appended."""
        valid = torch.cat([valid, torch.ones_like(token, dtype=torch.bool)], dim=1)
        hidden, k, v = self.decoder.forward_cached(self.decoder.embed_tokens(token), valid,
                                                   position, k, v)
        return self.decoder.lm_logits(hidden)[:, 0], k, v, valid


@torch.no_grad()
def generate_answer(model: torch.nn.Module, prompt_ids: torch.Tensor,
                    prompt_valid: torch.Tensor, inputs: list[torch.Tensor], eos: int, pad: int,
                    max_new_tokens: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Greedy answers of an SNG-VLA in QA mode (eager, or a TorchScript file exported by
    ``sng.training.export``: the same ``qa_prefill`` / ``qa_step`` methods, the loop the C++
    runtime runs). ``inputs``: the forward inputs in order. Returns the generated ids (B, n)
    (each row up to and including its [eos], then ``pad``) and the lengths (B,) without eos;
    a row that reaches ``max_new_tokens`` without eos is cut there."""
    logits, k, v, valid, pos = model.qa_prefill(prompt_ids, prompt_valid, *inputs)
    b = prompt_ids.shape[0]
    out = torch.full((b, max_new_tokens), pad, dtype=torch.int64)
    done = torch.zeros(b, dtype=torch.bool)
    lengths = torch.full((b,), max_new_tokens, dtype=torch.int64)
    for t in range(max_new_tokens):
        token = logits.argmax(-1)                                            # (B,)
        token = torch.where(done, torch.full_like(token, pad), token)
        out[:, t] = token
        ended = (token == eos) & ~done
        lengths[ended] = t
        done = done | ended
        if bool(done.all()) or t + 1 == max_new_tokens:
            break
        logits, k, v, valid = model.qa_step(token[:, None], pos + t, k, v, valid)
    n = int(min(max_new_tokens, int(lengths.max()) + 1))
    return out[:, :n], lengths

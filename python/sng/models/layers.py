"""Transformer building blocks laid out like HF Qwen2 (decoder) and SigLIP (vision tower).

Parameter names match the Hugging Face checkpoints (``model.*`` of Qwen2ForCausalLM,
``vision_model.*`` of SiglipModel) so that pretrained weights load by a plain prefix mapping
(see pretrained.py). Tensor shapes in comments: B batch, S sequence, H width, h heads, D head dim.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from sng.models.config import DecoderConfig, VisionConfig


class RMSNorm(nn.Module):
    """Qwen2's RMSNorm: x / rms(x) in float32, then times a learned gain."""

    def __init__(self, hidden: int, eps: float) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.ones(hidden))
        self.eps = eps

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        dtype = x.dtype
        x32 = x.float()
        x32 = x32 * torch.rsqrt(x32.pow(2).mean(-1, keepdim=True) + self.eps)
        return self.weight * x32.to(dtype)


def rope_cos_sin(positions: torch.Tensor, head_dim: int, theta: float,
                 dtype: torch.dtype) -> tuple[torch.Tensor, torch.Tensor]:
    """cos, sin of rotary embeddings for integer positions (S,) -> each (S, D), or per batch
    row (B, S) -> each (B, 1, S, D) (broadcast over heads)."""
    inv_freq = 1.0 / (theta ** (torch.arange(0, head_dim, 2, dtype=torch.int64,
                                             device=positions.device).float() / head_dim))
    freqs = positions.float()[..., None] * inv_freq          # (..., S, D/2)
    emb = torch.cat((freqs, freqs), dim=-1)                  # (..., S, D)
    if emb.dim() == 3:
        emb = emb[:, None]                                   # (B, 1, S, D)
    return emb.cos().to(dtype), emb.sin().to(dtype)


def _rotate_half(x: torch.Tensor) -> torch.Tensor:
    half = x.shape[-1] // 2
    return torch.cat((-x[..., half:], x[..., :half]), dim=-1)


def _attend(q: torch.Tensor, k: torch.Tensor, v: torch.Tensor,
            mask: torch.Tensor | None, head_dim: int) -> torch.Tensor:
    """Scaled dot-product attention; mask (B or 1, 1, Sq, Sk) bool, True = may attend.
    Softmax in float32 as HF's eager path does. (B, h, Sq, D) -> (B, h, Sq, D)."""
    scores = torch.matmul(q, k.transpose(-1, -2)) / math.sqrt(head_dim)
    if mask is not None:
        scores = scores.masked_fill(~mask, torch.finfo(scores.dtype).min)
    probs = torch.softmax(scores.float(), dim=-1).to(q.dtype)
    return torch.matmul(probs, v)


class Qwen2Attention(nn.Module):
    """Grouped-query self-attention with q/k/v bias and RoPE."""

    def __init__(self, cfg: DecoderConfig) -> None:
        super().__init__()
        self.num_heads = cfg.num_heads
        self.num_kv_heads = cfg.num_kv_heads
        self.head_dim = cfg.hidden_size // cfg.num_heads
        self.q_proj = nn.Linear(cfg.hidden_size, cfg.num_heads * self.head_dim, bias=True)
        self.k_proj = nn.Linear(cfg.hidden_size, cfg.num_kv_heads * self.head_dim, bias=True)
        self.v_proj = nn.Linear(cfg.hidden_size, cfg.num_kv_heads * self.head_dim, bias=True)
        self.o_proj = nn.Linear(cfg.num_heads * self.head_dim, cfg.hidden_size, bias=False)

    def forward(self, x: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor,
                mask: torch.Tensor | None) -> torch.Tensor:
        return self.forward_kv(x, cos, sin, mask, None, None)[0]

    def forward_kv(self, x: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor,
                   mask: torch.Tensor | None, past_k: torch.Tensor | None,
                   past_v: torch.Tensor | None
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """With a key/value cache: ``past_k``/``past_v`` (B, h_kv, S_past, D) of the earlier
        positions (or None); ``mask`` (B or 1, 1, S, S_past + S). Returns the output and the
        keys/values of all S_past + S positions (RoPE applied, before the GQA repeat)."""
        b, s, _ = x.shape
        q = self.q_proj(x).view(b, s, self.num_heads, self.head_dim).transpose(1, 2)
        k = self.k_proj(x).view(b, s, self.num_kv_heads, self.head_dim).transpose(1, 2)
        v = self.v_proj(x).view(b, s, self.num_kv_heads, self.head_dim).transpose(1, 2)
        q = q * cos + _rotate_half(q) * sin                    # (B, h, S, D)
        k = k * cos + _rotate_half(k) * sin                    # (B, h_kv, S, D)
        if past_k is not None and past_v is not None:
            k = torch.cat([past_k, k], dim=2)                  # (B, h_kv, S_past + S, D)
            v = torch.cat([past_v, v], dim=2)
        groups = self.num_heads // self.num_kv_heads
        out = _attend(q, k.repeat_interleave(groups, dim=1), v.repeat_interleave(groups, dim=1),
                      mask, self.head_dim)                                  # (B, h, S, D)
        out = self.o_proj(out.transpose(1, 2).reshape(b, s, self.num_heads * self.head_dim))
        return out, k, v


class Qwen2Mlp(nn.Module):
    """SwiGLU: down(silu(gate(x)) * up(x))."""

    def __init__(self, cfg: DecoderConfig) -> None:
        super().__init__()
        self.gate_proj = nn.Linear(cfg.hidden_size, cfg.intermediate_size, bias=False)
        self.up_proj = nn.Linear(cfg.hidden_size, cfg.intermediate_size, bias=False)
        self.down_proj = nn.Linear(cfg.intermediate_size, cfg.hidden_size, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.down_proj(F.silu(self.gate_proj(x)) * self.up_proj(x))


class Qwen2Layer(nn.Module):
    def __init__(self, cfg: DecoderConfig) -> None:
        super().__init__()
        self.self_attn = Qwen2Attention(cfg)
        self.mlp = Qwen2Mlp(cfg)
        self.input_layernorm = RMSNorm(cfg.hidden_size, cfg.rms_norm_eps)
        self.post_attention_layernorm = RMSNorm(cfg.hidden_size, cfg.rms_norm_eps)

    def forward(self, x: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor,
                mask: torch.Tensor | None) -> torch.Tensor:
        x = x + self.self_attn(self.input_layernorm(x), cos, sin, mask)
        return x + self.mlp(self.post_attention_layernorm(x))

    def forward_kv(self, x: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor,
                   mask: torch.Tensor | None, past_k: torch.Tensor | None,
                   past_v: torch.Tensor | None
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        h, k, v = self.self_attn.forward_kv(self.input_layernorm(x), cos, sin, mask, past_k,
                                            past_v)
        x = x + h
        return x + self.mlp(self.post_attention_layernorm(x)), k, v


class Qwen2Decoder(nn.Module):
    """Causal decoder over input embeddings; ``lm_logits`` is the LM head, tied to the embeddings
    or its own ``lm_head`` (``cfg.tie_word_embeddings``), kept so that text generation, the
    SNG-QA mode, is a mode of this model."""

    def __init__(self, cfg: DecoderConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.embed_tokens = nn.Embedding(cfg.vocab_size, cfg.hidden_size)
        self.layers = nn.ModuleList(Qwen2Layer(cfg) for _ in range(cfg.num_layers))
        self.norm = RMSNorm(cfg.hidden_size, cfg.rms_norm_eps)
        self.lm_head = (None if cfg.tie_word_embeddings
                        else nn.Linear(cfg.hidden_size, cfg.vocab_size, bias=False))

    def forward(self, embeds: torch.Tensor, key_valid: torch.Tensor | None = None,
                positions: torch.Tensor | None = None) -> torch.Tensor:
        """embeds (B, S, H), key_valid (B, S) bool or None, positions (S,) or (B, S) int64
        (RoPE positions; None = 0..S-1) -> final hidden states (B, S, H)."""
        s = embeds.shape[1]
        if positions is None:
            positions = torch.arange(s, device=embeds.device)
        cos, sin = rope_cos_sin(positions, self.cfg.hidden_size // self.cfg.num_heads,
                                self.cfg.rope_theta, embeds.dtype)
        mask = torch.ones(s, s, dtype=torch.bool, device=embeds.device).tril()[None, None]
        if key_valid is not None:
            mask = mask & key_valid[:, None, None, :]          # (B, 1, S, S)
        x = embeds
        for layer in self.layers:
            x = layer(x, cos, sin, mask)
        return self.norm(x)

    def forward_cached(self, embeds: torch.Tensor, key_valid: torch.Tensor,
                       positions: torch.Tensor, past_k: torch.Tensor | None,
                       past_v: torch.Tensor | None
                       ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Incremental decoding. ``embeds`` (B, S, H) of the new positions, ``key_valid``
        (B, S_past + S) bool over every key so far, ``positions`` (B, S) int64 of the new ones,
        ``past_k``/``past_v`` (layers, B, h_kv, S_past, D) or None. The new positions attend to
        every valid past key and causally among themselves. Returns the final hidden states of
        the new positions (B, S, H) and the caches of all S_past + S positions."""
        s = embeds.shape[1]
        total = key_valid.shape[1]
        cos, sin = rope_cos_sin(positions, self.cfg.hidden_size // self.cfg.num_heads,
                                self.cfg.rope_theta, embeds.dtype)
        # query i (absolute total - s + i) may see key j <= total - s + i
        causal = torch.ones(s, total, dtype=torch.bool, device=embeds.device).tril(total - s)
        mask = causal[None, None] & key_valid[:, None, None, :]      # (B, 1, S, S_total)
        x = embeds
        ks, vs = [], []
        for i, layer in enumerate(self.layers):
            x, k, v = layer.forward_kv(x, cos, sin, mask,
                                       None if past_k is None else past_k[i],
                                       None if past_v is None else past_v[i])
            ks.append(k)
            vs.append(v)
        return self.norm(x), torch.stack(ks), torch.stack(vs)

    def lm_logits(self, hidden: torch.Tensor) -> torch.Tensor:
        """(B, S, H) -> (B, S, vocab) with the tied embedding matrix or the own lm_head."""
        if self.lm_head is None:
            return F.linear(hidden, self.embed_tokens.weight)
        return self.lm_head(hidden)


class SiglipEmbeddings(nn.Module):
    def __init__(self, cfg: VisionConfig) -> None:
        super().__init__()
        self.patch_embedding = nn.Conv2d(3, cfg.hidden_size, kernel_size=cfg.patch_size,
                                         stride=cfg.patch_size)
        self.grid = (cfg.image_height // cfg.patch_size, cfg.image_width // cfg.patch_size)
        self.position_embedding = nn.Embedding(self.grid[0] * self.grid[1], cfg.hidden_size)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        x = self.patch_embedding(image).flatten(2).transpose(1, 2)   # (B, gh*gw, C), row-major
        return x + self.position_embedding.weight[None]


class SiglipAttention(nn.Module):
    def __init__(self, cfg: VisionConfig) -> None:
        super().__init__()
        self.num_heads = cfg.num_heads
        self.head_dim = cfg.hidden_size // cfg.num_heads
        self.q_proj = nn.Linear(cfg.hidden_size, cfg.hidden_size)
        self.k_proj = nn.Linear(cfg.hidden_size, cfg.hidden_size)
        self.v_proj = nn.Linear(cfg.hidden_size, cfg.hidden_size)
        self.out_proj = nn.Linear(cfg.hidden_size, cfg.hidden_size)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, s, c = x.shape
        q, k, v = (p(x).view(b, s, self.num_heads, self.head_dim).transpose(1, 2)
                   for p in (self.q_proj, self.k_proj, self.v_proj))
        out = _attend(q, k, v, None, self.head_dim)
        return self.out_proj(out.transpose(1, 2).reshape(b, s, c))


class SiglipMlp(nn.Module):
    def __init__(self, cfg: VisionConfig) -> None:
        super().__init__()
        self.fc1 = nn.Linear(cfg.hidden_size, cfg.intermediate_size)
        self.fc2 = nn.Linear(cfg.intermediate_size, cfg.hidden_size)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(F.gelu(self.fc1(x), approximate="tanh"))


class SiglipLayer(nn.Module):
    def __init__(self, cfg: VisionConfig) -> None:
        super().__init__()
        self.layer_norm1 = nn.LayerNorm(cfg.hidden_size, eps=cfg.layer_norm_eps)
        self.self_attn = SiglipAttention(cfg)
        self.layer_norm2 = nn.LayerNorm(cfg.hidden_size, eps=cfg.layer_norm_eps)
        self.mlp = SiglipMlp(cfg)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x + self.self_attn(self.layer_norm1(x))
        return x + self.mlp(self.layer_norm2(x))


class SiglipEncoder(nn.Module):
    def __init__(self, cfg: VisionConfig) -> None:
        super().__init__()
        self.layers = nn.ModuleList(SiglipLayer(cfg) for _ in range(cfg.num_layers))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for layer in self.layers:
            x = layer(x)
        return x


class SiglipVision(nn.Module):
    """SigLIP vision tower without the pooling head: image (B, 3, Hpx, Wpx) -> (B, gh*gw, C)."""

    def __init__(self, cfg: VisionConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.embeddings = SiglipEmbeddings(cfg)
        self.encoder = SiglipEncoder(cfg)
        self.post_layernorm = nn.LayerNorm(cfg.hidden_size, eps=cfg.layer_norm_eps)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.post_layernorm(self.encoder(self.embeddings(image)))


def merge_tokens(x: torch.Tensor, grid: tuple[int, int], factor: int) -> torch.Tensor:
    """Token downsampling: concatenate each factor x factor block of the patch grid (zero-padding
    odd edges), (B, gh*gw, C) -> (B, ceil(gh/f)*ceil(gw/f), C*f*f)."""
    if factor == 1:
        return x
    b, _, c = x.shape
    gh, gw = grid
    x = x.view(b, gh, gw, c)
    ph, pw = (-gh) % factor, (-gw) % factor
    if ph or pw:
        x = F.pad(x, (0, 0, 0, pw, 0, ph))
    h2, w2 = (gh + ph) // factor, (gw + pw) // factor
    x = x.view(b, h2, factor, w2, factor, c).permute(0, 1, 3, 2, 4, 5)
    return x.reshape(b, h2 * w2, factor * factor * c)

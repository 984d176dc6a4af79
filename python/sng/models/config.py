"""Model configuration: one dataclass per part, presets by name, range checks on load.

Every ablation of the paper is a value of these fields, not a new model: ``arch`` picks the
planner family, ``navigation`` picks which navigation inputs it reads, ``command_override``
replaces the NAVSIM command at evaluation (the SNG-VLA paper's command ablation).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

ARCHS = ("sng_vla", "transfuser", "ego_mlp")
# none: no navigation; command: NAVSIM one-hot command; tbt: turn-by-turn text only;
# path: navigation path only; path_tbt: the full SNG (path + TBT), the paper's best setting.
NAVIGATIONS = ("none", "command", "tbt", "path", "path_tbt")
# as_given: the command fed in; random: uniform over left/forward/right; left/forward/right:
# that command for every sample. Only read when navigation == "command".
COMMAND_OVERRIDES = ("as_given", "random", "left", "forward", "right")
NUM_WAYPOINTS = 8      # [-] future poses (x, y, yaw) at 0.5 s, as NAVSIM
EGO_CHANNELS = 4       # [-] vx, vy [m/s], ax, ay [m/s^2]
NUM_COMMANDS = 4       # [-] left, forward, right, unknown (sng_t.COMMAND_*)
# Cameras a model may read (sng.world.camera names). "front" (the 90 deg camera) is always the
# first and is the forward input ``image``; "front_narrow" (30 deg, what lies at stopping
# distance) adds the input ``image_front_narrow``, preprocessed like ``image``.
CAMERAS = ("front", "front_narrow")
# The traffic-light input (ModelConfig.lights; cpp/features/light_features.h): the nearest light
# on the route ahead as a car's perception reports it, [red, yellow, green, ahead_m / range_m]
# (none -> [0, 0, 0, 1]); the object-level light state PlanT (Renz et al. 2022) plans from.
LIGHT_CHANNELS = 4


@dataclass
class VisionConfig:
    """A ViT laid out like SigLIP's vision tower (HF SiglipVisionModel parameter names)."""
    image_width: int = 128      # [px] model input width (the camera is resized to this)
    image_height: int = 64      # [px] model input height
    patch_size: int = 16        # [px] square patches; grid = floor(size / patch), as SigLIP
    hidden_size: int = 128      # ViT width
    num_layers: int = 3         # encoder blocks
    num_heads: int = 4          # attention heads (hidden_size must divide evenly)
    intermediate_size: int = 384  # MLP width (gelu-tanh)
    layer_norm_eps: float = 1e-6  # SigLIP's LayerNorm eps
    downsample: int = 2         # token merge factor per axis after the encoder (2 -> 4x fewer)
    mean: tuple[float, float, float] = (0.5, 0.5, 0.5)  # SigLIP normalisation, RGB
    std: tuple[float, float, float] = (0.5, 0.5, 0.5)
    interpolation: str = "area"  # cv2 resize interpolation of the preprocessing: area | linear
    decode: str = "reduced"     # JPEG decode: full | reduced (DCT-scaled, sng.models.preprocess)


@dataclass
class DecoderConfig:
    """A causal decoder laid out like Qwen2 (HF Qwen2Model parameter names)."""
    vocab_size: int = 256       # token embeddings (>= the tokenizer's vocabulary)
    hidden_size: int = 192      # H, the width every input is projected to
    num_layers: int = 4
    num_heads: int = 6          # query heads
    num_kv_heads: int = 2       # grouped-query attention: key/value heads
    intermediate_size: int = 512  # SwiGLU width
    rope_theta: float = 1e6     # RoPE base, as Qwen2.5
    rms_norm_eps: float = 1e-6
    max_text_tokens: int = 32   # L, TBT tokens incl. BOS/EOS, padded
    tie_word_embeddings: bool = True  # LM head = embedding matrix (Qwen2.5-0.5B); False: own
                                      # lm_head.weight (larger Qwen2.5 checkpoints)
    # SNG-QA text (ModelConfig.qa): the question and the answer have lengths of their own, not
    # the TBT segment's max_text_tokens (the plan answer of sng.qa runs up to ~123 tokens)
    max_prompt_tokens: int = 48   # question incl. BOS/EOS (sng.qa questions: <= ~30)
    max_answer_tokens: int = 160  # answer incl. BOS/EOS; longer training answers are left out


@dataclass
class ModelConfig:
    name: str = "sng_vla_tiny"
    arch: str = "sng_vla"                 # one of ARCHS
    navigation: str = "path_tbt"          # one of NAVIGATIONS
    command_override: str = "as_given"    # one of COMMAND_OVERRIDES (evaluation ablation)
    num_path_points: int = 4              # N, navigation path points (paper's best: 4 x 10 m)
    path_spacing_m: float = 10.0          # [m] arc-length spacing of the path points
    state_dropout: float = 0.5            # [-] per-channel ego dropout in training (paper)
    cameras: tuple[str, ...] = ("front",)  # cameras read, "front" first (one of CAMERAS each)
    lights: bool = False                  # reads the traffic-light input (LIGHT_CHANNELS), the
                                          # forward's last input ``lights``; arch sng_vla only
    sde_heads: int = 4                    # attention heads of the state-dropout encoder
    nav_heads: int = 4                    # heads of the waypoint / navigation cross-attention
    output_scale: tuple[float, float, float] = (10.0, 2.0, 0.3)  # [m, m, rad] head output scale
    # SNG-QA mode (SimLingo-style): the decoder also answers a question about the scene, the
    # answer text first, then the waypoint queries read it; the trajectory-only forward stays
    # the planning contract. Needs arch sng_vla and a vocabulary holding the QA words.
    qa: bool = False
    vision: VisionConfig = field(default_factory=VisionConfig)
    decoder: DecoderConfig = field(default_factory=DecoderConfig)
    # Transfuser-like / ego-MLP baselines
    cnn_channels: tuple[int, ...] = (32, 64, 96, 128)  # stride-2 conv stages of the camera CNN
    baseline_hidden: int = 128            # width of the baselines' transformer / MLP
    baseline_layers: int = 2              # transformer decoder layers of the Transfuser-like model

    def validate(self) -> ModelConfig:
        """Range-check every field; raises ValueError naming the field and value."""
        def need(ok: bool, name: str, value: Any, why: str) -> None:
            if not ok:
                raise ValueError(f"ModelConfig.{name}={value!r}: {why}")
        need(self.arch in ARCHS, "arch", self.arch, f"expected one of {ARCHS}")
        need(self.navigation in NAVIGATIONS, "navigation", self.navigation,
             f"expected one of {NAVIGATIONS}")
        need(self.arch != "ego_mlp" or self.navigation in ("none", "command"), "navigation",
             self.navigation, "the ego-status MLP reads none | command")
        need(self.command_override in COMMAND_OVERRIDES, "command_override",
             self.command_override, f"expected one of {COMMAND_OVERRIDES}")
        need(1 <= self.num_path_points <= 64, "num_path_points", self.num_path_points, "1..64")
        need(0 < self.path_spacing_m <= 100, "path_spacing_m", self.path_spacing_m, "(0, 100] m")
        need(0 <= self.state_dropout < 1, "state_dropout", self.state_dropout, "[0, 1)")
        need(len(self.cameras) >= 1 and self.cameras[0] == "front"
             and len(set(self.cameras)) == len(self.cameras)
             and all(c in CAMERAS for c in self.cameras), "cameras", self.cameras,
             f"\"front\" first, then distinct names from {CAMERAS}")
        need(len(self.output_scale) == 3 and all(s > 0 for s in self.output_scale),
             "output_scale", self.output_scale, "three positive numbers")
        v, d = self.vision, self.decoder
        for fname in ("image_width", "image_height"):
            val = getattr(v, fname)
            need(val >= v.patch_size, f"vision.{fname}", val,
                 f"at least patch_size {v.patch_size} (the patch grid floors, as SigLIP's)")
        need(v.hidden_size % v.num_heads == 0, "vision.hidden_size", v.hidden_size,
             f"must divide by num_heads {v.num_heads}")
        need(v.downsample >= 1, "vision.downsample", v.downsample, ">= 1")
        need(v.interpolation in ("area", "linear"), "vision.interpolation", v.interpolation,
             "area | linear")
        need(v.decode in ("full", "reduced"), "vision.decode", v.decode, "full | reduced")
        need(len(v.mean) == 3 and len(v.std) == 3 and all(s > 0 for s in v.std), "vision.std",
             v.std, "three positive numbers (and three means)")
        need(d.hidden_size % d.num_heads == 0, "decoder.hidden_size", d.hidden_size,
             f"must divide by num_heads {d.num_heads}")
        need((d.hidden_size // d.num_heads) % 2 == 0, "decoder.hidden_size", d.hidden_size,
             "head dim must be even for RoPE")
        need(d.num_heads % d.num_kv_heads == 0, "decoder.num_kv_heads", d.num_kv_heads,
             f"must divide num_heads {d.num_heads}")
        need(d.hidden_size % self.sde_heads == 0, "sde_heads", self.sde_heads,
             "must divide decoder.hidden_size")
        need(d.hidden_size % self.nav_heads == 0, "nav_heads", self.nav_heads,
             "must divide decoder.hidden_size")
        need(d.max_text_tokens >= 2, "decoder.max_text_tokens", d.max_text_tokens, ">= 2")
        need(d.vocab_size >= 8, "decoder.vocab_size", d.vocab_size, ">= 8")
        need(d.max_prompt_tokens >= 2, "decoder.max_prompt_tokens", d.max_prompt_tokens, ">= 2")
        need(d.max_answer_tokens >= 2, "decoder.max_answer_tokens", d.max_answer_tokens, ">= 2")
        need(isinstance(self.qa, bool), "qa", self.qa, "true | false")
        need(isinstance(self.lights, bool), "lights", self.lights, "true | false")
        need(not self.lights or self.arch == "sng_vla", "lights", self.lights,
             f"the traffic-light input is SNG-VLA's (arch={self.arch!r})")
        need(not (self.lights and self.qa), "lights", self.lights,
             "not with qa: the QA methods are traced with the camera inputs only")
        need(not self.qa or self.arch == "sng_vla", "qa", self.qa,
             f"the QA mode is SNG-VLA's (arch={self.arch!r})")
        need(isinstance(d.tie_word_embeddings, bool), "decoder.tie_word_embeddings",
             d.tie_word_embeddings, "true | false")
        need(len(self.cnn_channels) >= 1, "cnn_channels", self.cnn_channels, "at least one stage")
        return self

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @staticmethod
    def from_dict(data: dict) -> ModelConfig:
        """Build from a (possibly partial) dict; unknown keys raise ValueError."""
        data = dict(data)
        vision = _sub(VisionConfig, data.pop("vision", {}), "vision")
        decoder = _sub(DecoderConfig, data.pop("decoder", {}), "decoder")
        known = {f.name for f in dataclasses.fields(ModelConfig)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"ModelConfig: unknown fields {sorted(unknown)}")
        for key in ("output_scale", "cnn_channels", "cameras"):
            if key in data:
                data[key] = tuple(data[key])
        return ModelConfig(vision=vision, decoder=decoder, **data).validate()


def _sub(cls: type, data: dict, name: str) -> Any:
    data = dict(data or {})
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"ModelConfig.{name}: unknown fields {sorted(unknown)}")
    for key in ("mean", "std"):
        if key in data:
            data[key] = tuple(data[key])
    return cls(**data)


def preset(preset_name: str, **overrides: Any) -> ModelConfig:
    """A named preset. ``tiny``: trainable on a 2-core CPU (~3M parameters). ``paper``:
    Qwen2.5-0.5B + SigLIP-So400M/14 at 384 px dimensions (the SNG-VLA paper; docs/definitions.md
    section 6)."""
    if preset_name == "tiny":
        cfg = ModelConfig()
    elif preset_name == "paper":
        cfg = ModelConfig(
            name="sng_vla_paper",
            vision=VisionConfig(image_width=384, image_height=384, patch_size=14,
                                hidden_size=1152, num_layers=27, num_heads=16,
                                intermediate_size=4304, downsample=2),
            decoder=DecoderConfig(vocab_size=151936, hidden_size=896, num_layers=24,
                                  num_heads=14, num_kv_heads=2, intermediate_size=4864,
                                  rope_theta=1e6, rms_norm_eps=1e-6, max_text_tokens=64),
            sde_heads=4, nav_heads=7)
    else:
        raise ValueError(f"preset: unknown name {preset_name!r}; known: tiny, paper")
    if overrides:
        merged = cfg.to_dict()
        _deep_update(merged, overrides)
        return ModelConfig.from_dict(merged)
    return cfg.validate()


def _deep_update(base: dict, upd: dict) -> None:
    for key, value in upd.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            _deep_update(base[key], value)
        else:
            base[key] = value

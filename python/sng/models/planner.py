"""What every planner variant shares: the input contract and its checks, the command switch.

forward(tbt_ids int64 (B, L), tbt_mask bool (B, L), path float32 (B, N, 2), path_mask float32
(B, N), command int64 (B,), image float32 (B, 3, H, W), ego float32 (B, 4)
[, image_front_narrow float32 (B, 3, H, W)] [, lights float32 (B, 4)]) -> float32 (B, 8, 3):
x [m], y [m], yaw [rad] in the ego frame at t = 0.5..4 s. Every variant takes all inputs and uses
those its ``navigation`` switch selects; the camera inputs after ``ego`` exist when
``cfg.cameras`` names them, ``lights`` (the traffic-light channels, config.LIGHT_CHANNELS) last
when ``cfg.lights`` (``input_names(cfg)`` lists a model's inputs in order).
"""

from __future__ import annotations

import torch
from torch import nn

from sng.models.config import EGO_CHANNELS, LIGHT_CHANNELS, NUM_COMMANDS, NUM_WAYPOINTS, ModelConfig

INPUT_NAMES = ("tbt_ids", "tbt_mask", "path", "path_mask", "command", "image", "ego")
# ego channels are divided by this before any layer: vx, vy [m/s], ax, ay [m/s^2]
EGO_SCALE = (10.0, 1.0, 2.0, 2.0)
_FIXED_COMMAND = {"left": 0, "forward": 1, "right": 2}


def camera_input(camera: str) -> str:
    """The forward input that carries ``camera``'s image ("front" -> "image")."""
    return "image" if camera == "front" else f"image_{camera}"


def input_names(cfg: ModelConfig) -> tuple[str, ...]:
    """A model's forward inputs in order: INPUT_NAMES, one per extra camera, then ``lights``
    when the model reads the traffic-light input."""
    return (INPUT_NAMES + tuple(camera_input(c) for c in cfg.cameras[1:])
            + (("lights",) if cfg.lights else ()))


def input_spec(cfg: ModelConfig) -> dict:
    """Names, dtypes and shapes (None = any batch) of the forward inputs and the output."""
    v, d = cfg.vision, cfg.decoder
    extra = [{"name": camera_input(c), "dtype": "float32", "camera": c,
              "shape": ["B", 3, v.image_height, v.image_width]} for c in cfg.cameras[1:]]
    if cfg.lights:
        extra.append({"name": "lights", "dtype": "float32", "shape": ["B", LIGHT_CHANNELS],
                      "columns": ["red", "yellow", "green", "ahead_frac"]})
    return {
        "inputs": [
            {"name": "tbt_ids", "dtype": "int64", "shape": ["B", d.max_text_tokens]},
            {"name": "tbt_mask", "dtype": "bool", "shape": ["B", d.max_text_tokens]},
            {"name": "path", "dtype": "float32", "shape": ["B", cfg.num_path_points, 2]},
            {"name": "path_mask", "dtype": "float32", "shape": ["B", cfg.num_path_points]},
            {"name": "command", "dtype": "int64", "shape": ["B"]},
            {"name": "image", "dtype": "float32",
             "shape": ["B", 3, v.image_height, v.image_width]},
            {"name": "ego", "dtype": "float32", "shape": ["B", EGO_CHANNELS]},
            *extra,
        ],
        "output": {"name": "trajectory", "dtype": "float32", "shape": ["B", NUM_WAYPOINTS, 3],
                   "columns": ["x_m", "y_m", "yaw_rad"], "dt_s": 0.5},
    }


def check_inputs(cfg: ModelConfig, inputs: dict[str, torch.Tensor]) -> None:
    """Raise ValueError naming the input on a wrong type, dtype, shape, range or NaN."""
    spec = {item["name"]: item for item in input_spec(cfg)["inputs"]}
    batch = None
    for name in input_names(cfg):
        t = inputs.get(name)
        if not isinstance(t, torch.Tensor):
            raise ValueError(f"input {name}: expected a torch.Tensor, got {type(t).__name__}")
        want = spec[name]["shape"]
        if t.dim() != len(want):
            raise ValueError(f"input {name}: expected {len(want)} dims {want}, got shape "
                             f"{tuple(t.shape)}")
        if batch is None:
            batch = t.shape[0]
        if t.shape[0] != batch or batch == 0:
            raise ValueError(f"input {name}: batch {t.shape[0]} differs from {batch} or is 0")
        for axis, (size, w) in enumerate(zip(t.shape, want)):
            if isinstance(w, int) and size != w and not (name.startswith("tbt") and axis == 1):
                raise ValueError(f"input {name}: expected shape {want}, got {tuple(t.shape)}")
        if name.startswith("tbt") and not 1 <= t.shape[1] <= cfg.decoder.max_text_tokens:
            raise ValueError(f"input {name}: length {t.shape[1]} outside 1.."
                             f"{cfg.decoder.max_text_tokens}")
        kind = spec[name]["dtype"]
        if kind == "int64" and t.dtype != torch.int64:
            raise ValueError(f"input {name}: expected int64, got {t.dtype}")
        if kind == "bool" and t.dtype != torch.bool:
            raise ValueError(f"input {name}: expected bool, got {t.dtype}")
        if kind == "float32":
            if not t.is_floating_point():
                raise ValueError(f"input {name}: expected float32, got {t.dtype}")
            if not bool(torch.isfinite(t).all()):
                raise ValueError(f"input {name}: contains NaN or inf")
            if name == "lights" and bool(((t < 0) | (t > 1)).any()):
                raise ValueError("input lights: values outside [0, 1] (one-hot colour, "
                                 "ahead_m / range_m)")
    if inputs["tbt_ids"].shape != inputs["tbt_mask"].shape:
        raise ValueError(f"input tbt_mask: shape {tuple(inputs['tbt_mask'].shape)} differs from "
                         f"tbt_ids {tuple(inputs['tbt_ids'].shape)}")
    ids = inputs["tbt_ids"]
    if bool(((ids < 0) | (ids >= cfg.decoder.vocab_size)).any()):
        raise ValueError(f"input tbt_ids: ids outside [0, {cfg.decoder.vocab_size})")
    cmd = inputs["command"]
    if bool(((cmd < 0) | (cmd >= NUM_COMMANDS)).any()):
        raise ValueError(f"input command: values outside [0, {NUM_COMMANDS})")


class Planner(nn.Module):
    """Base of every variant: checks inputs (eager only), applies the command override."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg.validate()
        self.register_buffer("ego_scale", torch.tensor(EGO_SCALE), persistent=False)
        self.register_buffer("output_scale", torch.tensor(cfg.output_scale), persistent=False)

    def forward(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                ego: torch.Tensor, image_front_narrow: torch.Tensor | None = None,
                lights: torch.Tensor | None = None) -> torch.Tensor:
        args = self.prepare(tbt_ids, tbt_mask, path, path_mask, command, image, ego,
                            image_front_narrow, lights)
        return self.plan(*args) * self.output_scale    # (B, 8, 3) unscaled -> scaled

    def prepare(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
                path_mask: torch.Tensor, command: torch.Tensor, image: torch.Tensor,
                ego: torch.Tensor, image_front_narrow: torch.Tensor | None = None,
                lights: torch.Tensor | None = None
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor,
                           list[torch.Tensor], torch.Tensor]:
        """The forward inputs as ``plan`` takes them: checked (eager only), the command
        override applied, the images as a list per camera, the ego channels scaled (with the
        traffic-light channels appended as is when ``cfg.lights``: ego (B, 4 + 4))."""
        narrow = "front_narrow" in self.cfg.cameras
        if narrow != (image_front_narrow is not None):
            raise ValueError("input image_front_narrow: " + (
                "missing: cfg.cameras reads front_narrow" if narrow else
                f"given, but cfg.cameras={self.cfg.cameras} does not read it"))
        if self.cfg.lights != (lights is not None):
            raise ValueError("input lights: " + (
                "missing: cfg.lights reads the traffic-light input" if self.cfg.lights else
                "given, but cfg.lights is false"))
        if not torch.jit.is_tracing():
            given = dict(tbt_ids=tbt_ids, tbt_mask=tbt_mask, path=path, path_mask=path_mask,
                         command=command, image=image, ego=ego)
            if narrow:
                given["image_front_narrow"] = image_front_narrow
            if lights is not None:
                given["lights"] = lights
            check_inputs(self.cfg, given)
        over = self.cfg.command_override
        if over == "random":
            command = torch.randint(0, 3, command.shape, device=command.device)
        elif over in _FIXED_COMMAND:
            command = torch.full_like(command, _FIXED_COMMAND[over])
        images = [image.float()]                                        # one per cfg.cameras
        if image_front_narrow is not None:
            images.append(image_front_narrow.float())
        ego = ego.float() / self.ego_scale
        if lights is not None:
            ego = torch.cat([ego, lights.float()], dim=1)               # (B, 4 + 4)
        return (tbt_ids, tbt_mask, path.float(), path_mask.float(), command, images, ego)

    def plan(self, tbt_ids: torch.Tensor, tbt_mask: torch.Tensor, path: torch.Tensor,
             path_mask: torch.Tensor, command: torch.Tensor, images: list[torch.Tensor],
             ego: torch.Tensor) -> torch.Tensor:
        """``images``: (B, 3, H, W) per camera of ``cfg.cameras``, in that order."""
        raise NotImplementedError(f"{type(self).__name__} must implement plan()")

    def uses(self, part: str) -> bool:
        """Whether the navigation switch selects ``part`` (command | tbt | path)."""
        nav = self.cfg.navigation
        return {"command": nav == "command", "tbt": nav in ("tbt", "path_tbt"),
                "path": nav in ("path", "path_tbt")}[part]


class PathEncoder(nn.Module):
    """Path (B, N, 2) + mask (B, N) -> (B, N, H): per-point MLP + point-index embedding."""

    def __init__(self, num_points: int, extent_m: float, hidden: int) -> None:
        super().__init__()
        self.extent_m = extent_m
        self.mlp = nn.Sequential(nn.Linear(3, hidden), nn.GELU(), nn.Linear(hidden, hidden))
        self.index = nn.Parameter(torch.zeros(num_points, hidden))

    def forward(self, path: torch.Tensor, path_mask: torch.Tensor) -> torch.Tensor:
        feats = torch.cat([path / self.extent_m, path_mask[..., None]], dim=-1)  # (B, N, 3)
        return self.mlp(feats) + self.index[None]

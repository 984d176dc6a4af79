"""The model's inputs, built once in C++ (``cpp/features``, bound as ``sng._features``).

Training (``sng.training.world_data.FeatureTransform``), evaluation
(``sng.eval.model_planner.TorchScriptPlanner``) and the C++ runtime (``Plan()``) all call the same
feature builder, so a model sees the same inputs wherever it runs (``cpp/features/README.md``):

    builder = FeatureBuilder.from_metadata(metadata, token_table)       # a model file's blocks
    f = builder.build(route, ego_pose, ego_state, s_hint=None, image=jpeg_bytes, noise_seed=0)
    f["tbt_ids"], f["tbt_mask"], f["path"], f["path_mask"], f["command"], f["ego"], f["image"]
    cf = builder.build(..., counterfactual="mirror")   # the navigation mirrored (metric input)
    f = builder.build(..., lights=np.array([[x, y, 1.0]]))  # f["lights"]: the light channels

The light channels (``light_channels``, ``cpp/features/light_features.h``): float32 (4,)
[red, yellow, green, ahead_m / range_m] of the nearest red, yellow or green light ahead on the
route; [0, 0, 0, 1] when there is none.

Image preprocessing in two stages (what a training cache stores is the first):

    rgb = decode_resize(jpeg_bytes, spec)    # uint8 (H, W, 3) RGB at the model resolution
    chw = normalize(rgb, spec)               # float32 (3, H, W)

``spec`` is the ``image_preprocessing`` block of metadata.json (a dict, as
``preprocessing_spec`` below writes it) or an ``ImageSpec`` parsed from one
(``image_spec(d)``; parse once when calling per sample). Bad input raises ValueError naming the
field.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from sng import _features
from sng._features import COUNTERFACTUALS, ImageSpec, MirrorTbt, TokenEncoder  # noqa: F401

#: [-] channels of the light input: red, yellow, green, ahead_m / range_m.
LIGHT_CHANNELS: int = _features.kLightChannels
#: Colour codes of a light list's third column (lcm traffic_light_t.STATE_*).
LIGHT_UNKNOWN, LIGHT_RED, LIGHT_YELLOW, LIGHT_GREEN = 0, 1, 2, 3
#: The metadata.json blocks the builder reads.
_BLOCKS = ("path", "image_preprocessing", "input_spec", "lights")

#: The ``mean``/``std``/``channel_order`` values a spec without them (a decode-only caller) gets.
_DEFAULT_SPEC = {"channel_order": "RGB", "mean": [0.0, 0.0, 0.0], "std": [1.0, 1.0, 1.0],
                 "interpolation": "area"}


def image_spec(spec: dict | ImageSpec) -> ImageSpec:
    """An ``image_preprocessing`` dict (or an ImageSpec, returned as is) as an ImageSpec."""
    if isinstance(spec, ImageSpec):
        return spec
    if not isinstance(spec, dict):
        raise ValueError(f"image_preprocessing: expected a dict, got {type(spec).__name__}")
    return ImageSpec.FromJson(json.dumps(spec))


def decode_resize(data: bytes, spec: dict | ImageSpec) -> np.ndarray:
    """JPEG/PNG bytes -> uint8 (height, width, 3) RGB at the model resolution (the reduced JPEG
    decode when the spec says ``decode: reduced``)."""
    return _features.DecodeResize(data, image_spec(spec))


def normalize(rgb: np.ndarray, spec: dict | ImageSpec) -> np.ndarray:
    """uint8 (height, width, 3) RGB at the model resolution -> float32 (3, height, width):
    (x / 255 - mean) / std per channel."""
    return _features.Normalize(rgb, image_spec(spec))


def resize(rgb: np.ndarray, spec: dict | ImageSpec) -> np.ndarray:
    """uint8 (h, w, 3) RGB of any size -> uint8 (height, width, 3) with the spec's interpolation
    (a copy when already at the model resolution)."""
    return _features.ResizeRgb(rgb, image_spec(spec))


def decode_rgb(data: bytes, spec: dict | ImageSpec | None = None) -> np.ndarray:
    """JPEG/PNG bytes -> uint8 (h, w, 3) RGB at the decode scale: the file's size, or 1/k of it
    for a JPEG with ``decode: reduced`` (only width, height and decode of ``spec`` matter)."""
    if spec is None:
        spec = {"width": 1, "height": 1, "decode": "full"}
    if isinstance(spec, dict):
        spec = image_spec({**_DEFAULT_SPEC, **{k: spec[k] for k in ("width", "height", "decode")
                                               if k in spec}})
    return _features.DecodeRgb(data, spec)


def preprocessing_spec(vision: Any) -> dict:
    """The ``image_preprocessing`` block of metadata.json for a
    ``sng.models.config.VisionConfig`` (its image size, mean, std, interpolation, decode)."""
    return {"width": vision.image_width, "height": vision.image_height, "channel_order": "RGB",
            "mean": list(vision.mean), "std": list(vision.std),
            "interpolation": vision.interpolation, "decode": vision.decode,
            "scale": 1.0 / 255.0, "layout": "CHW"}


def model_metadata(cfg: Any) -> dict:
    """The metadata blocks the builder reads (``path``, ``image_preprocessing``) for a
    ``sng.models.config.ModelConfig``, as the export writes them."""
    return {"path": {"num_points": cfg.num_path_points, "spacing_m": cfg.path_spacing_m},
            "image_preprocessing": preprocessing_spec(cfg.vision)}


def light_channels(route: Any, s_ego: float, lights: np.ndarray, range_m: float = 80.0,
                   lateral_m: float = 2.0, nose_offset_m: float | None = None) -> np.ndarray:
    """float32 (4,) [red, yellow, green, ahead_m / range_m] of the nearest red, yellow or green
    light whose stop-line centre projects onto ``route`` (a ``sng.core.Route``) within
    ``lateral_m`` [m] of the centerline, 0 < ahead_m <= ``range_m`` [m] past the nose (``s_ego``
    [m], the rear axle's arc length, + ``nose_offset_m``, default the ego's axle-to-front
    bumper); [0, 0, 0, 1] when none. ``lights`` (n, 3) [x, y, colour code] world frame [m],
    codes ``LIGHT_*`` (unknown and non-finite lights are skipped; the light's yaw is not used).
    ValueError on a bad shape, code or parameter."""
    kw = {} if nose_offset_m is None else {"nose_offset_m": float(nose_offset_m)}
    return _features.LightChannels(route, float(s_ego), lights, float(range_m), float(lateral_m),
                                   **kw)


PLAN_SMOOTHING_MAX_DEVIATION_M: float = 0.5   # the node's smooth_max_deviation_m default


def smooth_plan(plan: np.ndarray, ego_state: np.ndarray,
                max_deviation_m: float = PLAN_SMOOTHING_MAX_DEVIATION_M,
                dt_s: float = 0.5) -> tuple[np.ndarray, bool]:
    """The model's (n, 3) plan (poses at dt_s, 2 dt_s, ...) smoothed as the node smooths it
    (``cpp/features/plan_smoothing.h``: a degree-4 polynomial in time per axis from the ego's
    velocity ``ego_state[:2]`` = (vx, vy), headings from its velocity), and whether it was; the
    plan unchanged when the fit would move a pose farther than ``max_deviation_m`` [m] or step
    backwards. ValueError on a bad shape or value."""
    plan = np.asarray(plan, dtype=np.float64)
    n = plan.shape[0] if plan.ndim else 0
    ego = np.asarray(ego_state, dtype=np.float64).reshape(-1)
    if ego.size < 2:
        raise ValueError(f"smooth_plan: ego_state has {ego.size} values, expected vx, vy first")
    out = _features.SmoothPlan(plan, [dt_s * (k + 1) for k in range(n)], float(ego[0]),
                               float(ego[1]), max_deviation_m=float(max_deviation_m))
    return out["poses"], bool(out["smoothed"])


class FeatureBuilder:
    """The model inputs of one sample (``sng._features.FeatureBuilder``)."""

    def __init__(self, metadata: dict, token_table: dict, path_noise: bool = False) -> None:
        self.metadata = {k: metadata[k] for k in _BLOCKS if k in metadata}
        self.token_table = token_table
        self.path_noise = bool(path_noise)
        self._cpp = _features.FeatureBuilder(json.dumps(self.metadata), json.dumps(token_table),
                                             self.path_noise)

    @staticmethod
    def from_metadata(metadata: dict, token_table: dict, path_noise: bool = False
                      ) -> FeatureBuilder:
        """From a model file's metadata.json and token_table.json (as dicts)."""
        return FeatureBuilder(metadata, token_table, path_noise)

    @staticmethod
    def from_model_config(cfg: Any, token_table: dict, path_noise: bool = False
                          ) -> FeatureBuilder:
        """From a ``ModelConfig`` (training, before any file is exported)."""
        return FeatureBuilder(model_metadata(cfg), token_table, path_noise)

    # pickled for DataLoader workers: the C++ object is rebuilt from its JSON
    def __getstate__(self) -> dict:
        return {"metadata": self.metadata, "token_table": self.token_table,
                "path_noise": self.path_noise}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["metadata"], state["token_table"], state["path_noise"])

    @property
    def num_points(self) -> int:
        return self._cpp.num_points

    @property
    def spacing_m(self) -> float:
        return self._cpp.spacing_m

    @property
    def image_spec(self) -> ImageSpec:
        return self._cpp.image_spec

    @property
    def reads_lights(self) -> bool:
        """The model reads the light channels (its input_spec lists ``lights``)."""
        return self._cpp.reads_lights

    @property
    def light_params(self) -> dict:
        """range_m, lateral_m, nose_offset_m [m]: the metadata's ``lights`` block or defaults."""
        return self._cpp.light_params

    def build(self, route: Any, ego_pose: np.ndarray, ego_state: np.ndarray,
              s_hint: float | None = None, image: bytes | np.ndarray | None = None,
              noise_seed: int = 0, counterfactual: str = "none",
              lights: np.ndarray | None = None) -> dict:
        """Inputs for one pose on ``route`` (a ``sng.core.Route``).

        ego_pose (3,) [x, y, yaw] world frame; ego_state (4,) [vx, vy, ax, ay] ego frame;
        s_hint the previous arc length (localisation window) or None; image JPEG/PNG bytes or a
        (H, W, 3) uint8 RGB array (any size; resized) or None (no ``image`` key); noise_seed the
        path-noise seed (used only by a builder made with path_noise=True); counterfactual one
        of ``COUNTERFACTUALS`` (cpp/features/counterfactual.h): "mirror" = path y -> -y, the TBT
        mirrored (turn / keep left <-> right, left <-> right turn lane; a roundabout's entry and
        exit number kept) and re-rendered, command left <-> right; "mirror_path" /
        "mirror_text" / "swap_command" only that part. ``text``, ``sng`` and the tensors are
        then the counterfactual's (localisation unchanged). lights: None (no light information)
        or an (n, 3) array [x, y, colour code ``LIGHT_*``] (see ``light_channels``; ValueError
        on another shape or a code outside 0..3).

        Returns tbt_ids int64 (L,), tbt_mask bool (L,), path float32 (N, 2), path_mask float32
        (N,), command int, ego float32 (4,), image float32 (3, H, W), lights float32 (4,)
        (``light_channels`` at the localisation's s with ``light_params``; present when
        ``lights`` is given or the model reads lights, [0, 0, 0, 1] for None), text str, sng
        core.Sng.
        """
        return self._cpp.Build(route, ego_pose, ego_state, s_hint, image, int(noise_seed),
                               counterfactual, lights)

    def image(self, image: bytes | np.ndarray) -> np.ndarray:
        """One camera's image preprocessed as the model's ``image_preprocessing`` says (every
        camera of a model shares it): JPEG/PNG bytes or uint8 (H, W, 3) RGB of any size ->
        float32 (3, height, width); what ``build`` puts under ``image``."""
        if isinstance(image, (bytes, bytearray, memoryview)):
            rgb = decode_resize(bytes(image), self.image_spec)
        else:
            rgb = resize(np.ascontiguousarray(image, dtype=np.uint8), self.image_spec)
        return normalize(rgb, self.image_spec)


#: What ``drop_navigation`` can remove: training's navigation dropout and the responsiveness
#: metric's "text alone" / "path alone" variants (sng.eval.counterfactual) use the same rule.
DROPS = ("none", "path", "text")


def drop_navigation(f: dict, drop: str, token_table: dict) -> dict:
    """A copy of built inputs ``f`` with one navigation part removed: "path" -> path and path
    mask all zero (no valid path point); "text" -> the TBT text empty (ids of "": bos, eos,
    padding; ``text`` becomes ""); "none" -> unchanged. ``token_table`` is the model's."""
    if drop not in DROPS:
        raise ValueError(f"drop: {drop!r} is not one of {DROPS}")
    f = dict(f)
    if drop == "path":
        f["path"] = np.zeros_like(f["path"])
        f["path_mask"] = np.zeros_like(f["path_mask"])
    elif drop == "text":
        ids, mask = _empty_text(json.dumps(token_table, sort_keys=True))
        f["tbt_ids"], f["tbt_mask"], f["text"] = ids.copy(), mask.copy(), ""
    return f


_EMPTY_TEXT: dict[str, tuple[np.ndarray, np.ndarray]] = {}


def _empty_text(table_json: str) -> tuple[np.ndarray, np.ndarray]:
    if table_json not in _EMPTY_TEXT:
        table = json.loads(table_json)
        enc = TokenEncoder.FromJson(json.dumps(
            {**table, "pre_tokenizer": table.get("pre_tokenizer", TokenEncoder.TextRule())}))
        ids, mask = enc.Encode("")
        _EMPTY_TEXT[table_json] = (np.asarray(ids, np.int64), np.asarray(mask, bool))
    return _EMPTY_TEXT[table_json]


def tbt_speed_mps(ego_state: np.ndarray) -> float:
    """[m/s] the speed the TBT time uses: hypot(vx, vy) (cpp/features/feature_builder.h)."""
    return _features.FeatureBuilder.TbtSpeedMps(ego_state)

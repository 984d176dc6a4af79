"""Image preprocessing: the one function training and the exported metadata describe.

decode to RGB -> cv2.resize to (width, height) with the named interpolation -> float /255 ->
(x - mean) / std per channel -> CHW float32. The runtime implements exactly this from
``metadata.json["image_preprocessing"]``.
"""

from __future__ import annotations

import cv2
import numpy as np

from sng.models.config import VisionConfig

_INTERPOLATION = {"area": cv2.INTER_AREA, "linear": cv2.INTER_LINEAR}


def preprocessing_spec(vision: VisionConfig) -> dict:
    """The ``image_preprocessing`` block of metadata.json."""
    return {"width": vision.image_width, "height": vision.image_height, "channel_order": "RGB",
            "mean": list(vision.mean), "std": list(vision.std),
            "interpolation": vision.interpolation, "scale": 1.0 / 255.0, "layout": "CHW"}


def decode_jpeg_rgb(data: bytes) -> np.ndarray:
    """JPEG/PNG bytes -> (H, W, 3) uint8 RGB. ValueError if the bytes do not decode."""
    if not isinstance(data, (bytes, bytearray, memoryview)) or len(data) == 0:
        raise ValueError("image: expected non-empty encoded image bytes")
    bgr = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"image: {len(data)} bytes do not decode as an image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def preprocess_image(rgb: np.ndarray, spec: dict) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (3, height, width) float32 normalised, per ``spec``."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"image: expected (H, W, 3) uint8 RGB, got {rgb.shape} {rgb.dtype}")
    if spec["interpolation"] not in _INTERPOLATION:
        raise ValueError(f"image_preprocessing.interpolation: {spec['interpolation']!r} is not "
                         f"one of {sorted(_INTERPOLATION)}")
    resized = cv2.resize(rgb, (spec["width"], spec["height"]),
                         interpolation=_INTERPOLATION[spec["interpolation"]])
    x = resized.astype(np.float32) / 255.0
    x = (x - np.asarray(spec["mean"], np.float32)) / np.asarray(spec["std"], np.float32)
    return np.ascontiguousarray(x.transpose(2, 0, 1))

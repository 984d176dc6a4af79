"""Image preprocessing: the one function training and the exported metadata describe.

decode to RGB -> cv2.resize to (width, height) with the named interpolation -> float /255 ->
(x - mean) / std per channel -> CHW float32. The runtime implements exactly this from
``metadata.json["image_preprocessing"]``.

Decoding (``"decode"`` in the spec): ``"full"`` decodes every pixel; ``"reduced"`` decodes a JPEG
with libjpeg's DCT-domain scaling (OpenCV's ``IMREAD_REDUCED_COLOR_k``) at the largest factor
1/k, k in {2, 4, 8}, whose output, ceil(W / k) x ceil(H / k), is still at least the model input in
both axes, and then resizes as above. For a 512x256 camera and a 128x64 model that is k = 4 and no
resize: about a third of the full decode's time. PNG and raw pixels are always decoded in full.
Metadata written before the field existed means ``"full"``.
"""

from __future__ import annotations

import cv2
import numpy as np

from sng.models.config import VisionConfig

_INTERPOLATION = {"area": cv2.INTER_AREA, "linear": cv2.INTER_LINEAR}
DECODES = ("full", "reduced")
_REDUCED_FLAG = {2: cv2.IMREAD_REDUCED_COLOR_2, 4: cv2.IMREAD_REDUCED_COLOR_4,
                 8: cv2.IMREAD_REDUCED_COLOR_8}
# JPEG start-of-frame markers (baseline, extended, progressive, lossless, ...): not DHT (C4),
# JPG (C8) or DAC (CC).
_SOF_MARKERS = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}


def preprocessing_spec(vision: VisionConfig) -> dict:
    """The ``image_preprocessing`` block of metadata.json."""
    return {"width": vision.image_width, "height": vision.image_height, "channel_order": "RGB",
            "mean": list(vision.mean), "std": list(vision.std),
            "interpolation": vision.interpolation, "decode": vision.decode,
            "scale": 1.0 / 255.0, "layout": "CHW"}


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a JPEG's start-of-frame header; None when `data` is not a JPEG."""
    b = bytes(data[:65536]) if len(data) > 65536 else bytes(data)
    if len(b) < 4 or b[0] != 0xFF or b[1] != 0xD8:
        return None
    i = 2
    while i + 4 <= len(b):
        if b[i] != 0xFF:
            return None
        marker = b[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        length = (b[i + 2] << 8) | b[i + 3]
        if marker in _SOF_MARKERS:
            if i + 9 > len(b):
                return None
            return (b[i + 7] << 8) | b[i + 8], (b[i + 5] << 8) | b[i + 6]
        i += 2 + length
    return None


def reduced_decode_factor(width: int, height: int, out_width: int, out_height: int) -> int:
    """The largest k in {1, 2, 4, 8} with ceil(width / k) >= out_width and ceil(height / k) >=
    out_height: the JPEG decode scale of the ``"reduced"`` decode."""
    k = 1
    for cand in (2, 4, 8):
        if -(-width // cand) >= out_width and -(-height // cand) >= out_height:
            k = cand
    return k


def decode_jpeg_rgb(data: bytes, spec: dict | None = None) -> np.ndarray:
    """JPEG/PNG bytes -> (H, W, 3) uint8 RGB. ValueError if the bytes do not decode.

    With a preprocessing `spec` whose ``decode`` is ``"reduced"``, a JPEG is decoded at the
    reduced scale the module docstring defines (the result is then smaller than the file)."""
    if not isinstance(data, (bytes, bytearray, memoryview)) or len(data) == 0:
        raise ValueError("image: expected non-empty encoded image bytes")
    flag = cv2.IMREAD_COLOR
    decode = "full" if spec is None else spec.get("decode", "full")
    if decode not in DECODES:
        raise ValueError(f"image_preprocessing.decode: {decode!r} is not one of {DECODES}")
    if decode == "reduced":
        size = jpeg_size(data)
        if size is not None:
            k = reduced_decode_factor(size[0], size[1], spec["width"], spec["height"])
            flag = _REDUCED_FLAG.get(k, cv2.IMREAD_COLOR)
    bgr = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), flag)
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

"""Image preprocessing: the one function training and the exported metadata describe.

decode to RGB -> cv2.resize to (width, height) with the named interpolation -> float /255 ->
(x - mean) / std per channel -> CHW float32. The implementation is the C++ feature library's
(``cpp/features/image_preprocess.h``, bound as ``sng._features``), the same code the runtime runs
from ``metadata.json["image_preprocessing"]``; the functions here keep their names for callers
(``sng.features`` has the two-stage ``decode_resize`` / ``normalize``).

Decoding (``"decode"`` in the spec): ``"full"`` decodes every pixel; ``"reduced"`` decodes a JPEG
with libjpeg's DCT-domain scaling (OpenCV's ``IMREAD_REDUCED_COLOR_k``) at the largest factor
1/k, k in {2, 4, 8}, whose output, ceil(W / k) x ceil(H / k), is still at least the model input in
both axes, and then resizes as above. For a 512x256 camera and a 128x64 model that is k = 4 and no
resize: about a third of the full decode's time. PNG and raw pixels are always decoded in full.
Metadata written before the field existed means ``"full"``. Encoded images must be JPEG or PNG.
"""

from __future__ import annotations

import numpy as np

from sng import _features, features

DECODES = ("full", "reduced")


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a JPEG's start-of-frame header (searched in the first 64 KiB); None
    when `data` is not a JPEG."""
    return _features.JpegSize(bytes(data))


def reduced_decode_factor(width: int, height: int, out_width: int, out_height: int) -> int:
    """The largest k in {1, 2, 4, 8} with ceil(width / k) >= out_width and ceil(height / k) >=
    out_height: the JPEG decode scale of the ``"reduced"`` decode."""
    return _features.ReducedDecodeFactor(width, height, out_width, out_height)


def decode_jpeg_rgb(data: bytes, spec: dict | None = None) -> np.ndarray:
    """JPEG/PNG bytes -> (H, W, 3) uint8 RGB. ValueError if the bytes do not decode.

    With a preprocessing `spec` whose ``decode`` is ``"reduced"``, a JPEG is decoded at the
    reduced scale the module docstring defines (the result is then smaller than the file)."""
    if not isinstance(data, (bytes, bytearray, memoryview)) or len(data) == 0:
        raise ValueError("image: expected non-empty encoded image bytes")
    decode = "full" if spec is None else spec.get("decode", "full")
    if decode not in DECODES:
        raise ValueError(f"image_preprocessing.decode: {decode!r} is not one of {DECODES}")
    return features.decode_rgb(bytes(data), spec)


def preprocess_image(rgb: np.ndarray, spec: dict) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (3, height, width) float32 normalised, per ``spec``."""
    if not isinstance(rgb, np.ndarray) or rgb.ndim != 3 or rgb.shape[2] != 3 \
            or rgb.dtype != np.uint8:
        got = (rgb.shape, rgb.dtype) if isinstance(rgb, np.ndarray) else type(rgb).__name__
        raise ValueError(f"image: expected (H, W, 3) uint8 RGB, got {got}")
    s = features.image_spec(spec)
    return features.normalize(features.resize(rgb, s), s)

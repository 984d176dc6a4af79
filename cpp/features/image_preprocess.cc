#include "features/image_preprocess.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace sng {
namespace features {

namespace {

constexpr int kMaxSidePx = 16384;
constexpr size_t kHeaderScanBytes = 65536;  // [B] where a JPEG's start-of-frame is looked for

// JPEG start-of-frame markers (baseline, extended, progressive, lossless, ...): 0xC0..0xCF
// without DHT (C4), JPG (C8) and DAC (CC).
bool IsSofMarker(uint8_t m) {
  return m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
}

void CheckSide(int v, const char* field) {
  if (v <= 0 || v > kMaxSidePx) {
    throw std::invalid_argument(std::string(field) + ": expected 1.." + std::to_string(kMaxSidePx) +
                                ", got " + std::to_string(v));
  }
}

// Decoded 3-channel 8-bit pixels at the decode scale, without the channel swap: *is_bgr tells
// whether they are BGR (OpenCV's decode order) or already RGB. For raw pixels the Mat wraps the
// image's buffer (no copy): it must not outlive `image`.
cv::Mat DecodeMat(const RawImage& image, const ImageSpec& spec, bool* is_bgr) {
  ValidateRawImage(image);
  // const_cast: cv::Mat wraps the buffer without copying; it is only read.
  uint8_t* bytes = const_cast<uint8_t*>(image.data.data());
  if (image.encoding == ImageEncoding::kRgb8 || image.encoding == ImageEncoding::kBgr8) {
    *is_bgr = image.encoding == ImageEncoding::kBgr8;
    return cv::Mat(image.height, image.width, CV_8UC3, bytes);
  }
  *is_bgr = true;
  const cv::Mat buf(1, static_cast<int>(image.data.size()), CV_8UC1, bytes);
  int k = 1;
  if (image.encoding == ImageEncoding::kJpeg && spec.decode == Decode::kReduced) {
    k = ReducedDecodeFactor(image.width, image.height, spec.width, spec.height);
  }
  const int flag = k == 8   ? cv::IMREAD_REDUCED_COLOR_8
                   : k == 4 ? cv::IMREAD_REDUCED_COLOR_4
                   : k == 2 ? cv::IMREAD_REDUCED_COLOR_2
                            : cv::IMREAD_COLOR;
  cv::Mat decoded = cv::imdecode(buf, flag);
  if (decoded.empty()) {
    throw std::invalid_argument(std::string("image.data: cannot decode ") +
                                (image.encoding == ImageEncoding::kJpeg ? "JPEG" : "PNG") + " (" +
                                std::to_string(image.data.size()) + " bytes)");
  }
  if (decoded.cols != (image.width + k - 1) / k || decoded.rows != (image.height + k - 1) / k) {
    throw std::invalid_argument("image.width/height: declared " + std::to_string(image.width) +
                                "x" + std::to_string(image.height) + ", decoded " +
                                std::to_string(decoded.cols) + "x" + std::to_string(decoded.rows) +
                                (k > 1 ? " at 1/" + std::to_string(k) + " scale" : ""));
  }
  return decoded;
}

cv::Mat Resized(const cv::Mat& in, const ImageSpec& spec) {
  cv::Mat out;
  if (in.cols == spec.width && in.rows == spec.height) {
    out = in.clone();
  } else {
    cv::resize(in, out, cv::Size(spec.width, spec.height), 0, 0,
               spec.interpolation == Interpolation::kArea ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  if (!out.isContinuous()) out = out.clone();
  return out;
}

std::vector<uint8_t> Bytes(const cv::Mat& m) {
  return std::vector<uint8_t>(m.data, m.data + m.total() * 3);
}

}  // namespace

Interpolation ParseInterpolation(const std::string& name) {
  if (name == "area") return Interpolation::kArea;
  if (name == "linear") return Interpolation::kLinear;
  throw std::invalid_argument("image interpolation: expected 'area' or 'linear', got '" + name +
                              "'");
}

std::string InterpolationName(Interpolation interpolation) {
  return interpolation == Interpolation::kArea ? "area" : "linear";
}

Decode ParseDecode(const std::string& name) {
  if (name == "full") return Decode::kFull;
  if (name == "reduced") return Decode::kReduced;
  throw std::invalid_argument("image decode: expected 'full' or 'reduced', got '" + name + "'");
}

std::string DecodeName(Decode decode) { return decode == Decode::kFull ? "full" : "reduced"; }

int ReducedDecodeFactor(int width, int height, int out_width, int out_height) {
  int k = 1;
  for (int cand : {2, 4, 8}) {
    if ((width + cand - 1) / cand >= out_width && (height + cand - 1) / cand >= out_height) {
      k = cand;
    }
  }
  return k;
}

std::optional<std::pair<int, int>> JpegSize(const uint8_t* b, size_t size) {
  const size_t n = std::min(size, kHeaderScanBytes);
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
  size_t i = 2;
  while (i + 4 <= n) {
    if (b[i] != 0xFF) return std::nullopt;
    const uint8_t marker = b[i + 1];
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    const size_t length = (static_cast<size_t>(b[i + 2]) << 8) | b[i + 3];
    if (IsSofMarker(marker)) {
      if (i + 9 > n) return std::nullopt;
      return std::make_pair((b[i + 7] << 8) | b[i + 8], (b[i + 5] << 8) | b[i + 6]);
    }
    i += 2 + length;
  }
  return std::nullopt;
}

std::optional<std::pair<int, int>> PngSize(const uint8_t* b, size_t size) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (size < 24) return std::nullopt;
  for (int i = 0; i < 8; ++i) {
    if (b[i] != kSignature[i]) return std::nullopt;
  }
  if (b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') return std::nullopt;
  auto be32 = [b](size_t o) {
    return (static_cast<uint32_t>(b[o]) << 24) | (static_cast<uint32_t>(b[o + 1]) << 16) |
           (static_cast<uint32_t>(b[o + 2]) << 8) | static_cast<uint32_t>(b[o + 3]);
  };
  const uint32_t w = be32(16), h = be32(20);
  if (w > static_cast<uint32_t>(kMaxSidePx) || h > static_cast<uint32_t>(kMaxSidePx)) {
    return std::make_pair(kMaxSidePx + 1, kMaxSidePx + 1);  // rejected by ValidateRawImage
  }
  return std::make_pair(static_cast<int>(w), static_cast<int>(h));
}

RawImage EncodedImage(std::vector<uint8_t> data) {
  if (data.empty()) throw std::invalid_argument("image: expected non-empty encoded image bytes");
  RawImage im;
  if (auto s = JpegSize(data.data(), data.size())) {
    im.encoding = ImageEncoding::kJpeg;
    std::tie(im.width, im.height) = *s;
  } else if (auto p = PngSize(data.data(), data.size())) {
    im.encoding = ImageEncoding::kPng;
    std::tie(im.width, im.height) = *p;
  } else {
    throw std::invalid_argument("image: " + std::to_string(data.size()) +
                                " bytes are neither a JPEG with a start-of-frame header in its "
                                "first 64 KiB nor a PNG");
  }
  im.data = std::move(data);
  return im;
}

void ValidateRawImage(const RawImage& image) {
  CheckSide(image.width, "image.width");
  CheckSide(image.height, "image.height");
  switch (image.encoding) {
    case ImageEncoding::kRgb8:
    case ImageEncoding::kBgr8: {
      const size_t want = static_cast<size_t>(image.width) * image.height * 3;
      if (image.data.size() != want) {
        throw std::invalid_argument("image.size: " + std::to_string(image.width) + "x" +
                                    std::to_string(image.height) + " raw 8-bit RGB needs " +
                                    std::to_string(want) + " bytes, got " +
                                    std::to_string(image.data.size()));
      }
      return;
    }
    case ImageEncoding::kJpeg:
    case ImageEncoding::kPng:
      if (image.data.empty()) throw std::invalid_argument("image.size: compressed image is empty");
      return;
    case ImageEncoding::kUnknown: break;
  }
  throw std::invalid_argument("image.encoding: unknown encoding " +
                              std::to_string(static_cast<int>(image.encoding)) +
                              " (expected RGB8=1, BGR8=2, JPEG=3, PNG=4)");
}

void ValidateImageSpec(const ImageSpec& spec) {
  CheckSide(spec.width, "image spec.width");
  CheckSide(spec.height, "image spec.height");
  for (size_t c = 0; c < 3; ++c) {
    if (!std::isfinite(spec.mean[c])) {
      throw std::invalid_argument("image spec.mean[" + std::to_string(c) +
                                  "]: " + std::to_string(spec.mean[c]) + " is not finite");
    }
    if (!(std::isfinite(spec.std[c]) && spec.std[c] > 0.0f)) {
      throw std::invalid_argument("image spec.std[" + std::to_string(c) +
                                  "]: " + std::to_string(spec.std[c]) + " must be finite and > 0");
    }
  }
}

RgbImage DecodeRgb(const RawImage& image, const ImageSpec& spec) {
  CheckSide(spec.width, "image spec.width");
  CheckSide(spec.height, "image spec.height");
  bool is_bgr = true;
  const cv::Mat decoded = DecodeMat(image, spec, &is_bgr);
  cv::Mat rgb;
  if (is_bgr) {
    cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
  } else {
    rgb = decoded.clone();
  }
  if (!rgb.isContinuous()) rgb = rgb.clone();
  return RgbImage{rgb.cols, rgb.rows, Bytes(rgb)};
}

RgbImage ResizeRgb(const RgbImage& rgb, const ImageSpec& spec) {
  CheckSide(spec.width, "image spec.width");
  CheckSide(spec.height, "image spec.height");
  CheckSide(rgb.width, "image.width");
  CheckSide(rgb.height, "image.height");
  const size_t want = static_cast<size_t>(rgb.width) * rgb.height * 3;
  if (rgb.data.size() != want) {
    throw std::invalid_argument("image.size: " + std::to_string(rgb.width) + "x" +
                                std::to_string(rgb.height) + " RGB needs " + std::to_string(want) +
                                " bytes, got " + std::to_string(rgb.data.size()));
  }
  // const_cast: cv::Mat wraps the buffer without copying; it is only read.
  const cv::Mat in(rgb.height, rgb.width, CV_8UC3, const_cast<uint8_t*>(rgb.data.data()));
  return RgbImage{spec.width, spec.height, Bytes(Resized(in, spec))};
}

std::vector<uint8_t> DecodeAndResize(const RawImage& image, const ImageSpec& spec) {
  CheckSide(spec.width, "image spec.width");
  CheckSide(spec.height, "image spec.height");
  bool is_bgr = true;
  const cv::Mat decoded = DecodeMat(image, spec, &is_bgr);
  cv::Mat resized = Resized(decoded, spec);
  if (is_bgr) cv::cvtColor(resized, resized, cv::COLOR_BGR2RGB);
  return Bytes(resized);
}

std::vector<float> Normalize(const RgbImage& rgb, const ImageSpec& spec) {
  ValidateImageSpec(spec);
  if (rgb.width != spec.width || rgb.height != spec.height) {
    throw std::invalid_argument("image: normalize expects the model resolution " +
                                std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                ", got " + std::to_string(rgb.width) + "x" +
                                std::to_string(rgb.height) + " (resize it first)");
  }
  const size_t plane = static_cast<size_t>(spec.width) * spec.height;
  if (rgb.data.size() != plane * 3) {
    throw std::invalid_argument("image.size: " + std::to_string(rgb.width) + "x" +
                                std::to_string(rgb.height) + " RGB needs " +
                                std::to_string(plane * 3) + " bytes, got " +
                                std::to_string(rgb.data.size()));
  }
  std::vector<float> chw(plane * 3);
  for (int c = 0; c < 3; ++c) {
    const float mean = spec.mean[static_cast<size_t>(c)];
    const float sd = spec.std[static_cast<size_t>(c)];
    float* out = chw.data() + plane * static_cast<size_t>(c);
    for (size_t i = 0; i < plane; ++i) {
      const float v = static_cast<float>(rgb.data[i * 3 + static_cast<size_t>(c)]) / 255.0f;
      out[i] = (v - mean) / sd;
    }
  }
  return chw;
}

std::vector<float> PreprocessImage(const RawImage& image, const ImageSpec& spec) {
  ValidateImageSpec(spec);
  return Normalize(RgbImage{spec.width, spec.height, DecodeAndResize(image, spec)}, spec);
}

}  // namespace features
}  // namespace sng

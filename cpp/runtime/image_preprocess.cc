#include "runtime/image_preprocess.h"

#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace sng {
namespace runtime {

namespace {
constexpr int kMaxSidePx = 16384;
}

Interpolation ParseInterpolation(const std::string& name) {
  if (name == "area") return Interpolation::kArea;
  if (name == "linear") return Interpolation::kLinear;
  throw std::invalid_argument("image interpolation: expected 'area' or 'linear', got '" + name +
                              "'");
}

Decode ParseDecode(const std::string& name) {
  if (name == "full") return Decode::kFull;
  if (name == "reduced") return Decode::kReduced;
  throw std::invalid_argument("image decode: expected 'full' or 'reduced', got '" + name + "'");
}

int ReducedDecodeFactor(int width, int height, int out_width, int out_height) {
  int k = 1;
  for (int cand : {2, 4, 8}) {
    if ((width + cand - 1) / cand >= out_width && (height + cand - 1) / cand >= out_height) {
      k = cand;
    }
  }
  return k;
}

void ValidateRawImage(const RawImage& image) {
  if (image.width <= 0 || image.width > kMaxSidePx) {
    throw std::invalid_argument("image.width: expected 1.." + std::to_string(kMaxSidePx) +
                                ", got " + std::to_string(image.width));
  }
  if (image.height <= 0 || image.height > kMaxSidePx) {
    throw std::invalid_argument("image.height: expected 1.." + std::to_string(kMaxSidePx) +
                                ", got " + std::to_string(image.height));
  }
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
    case ImageEncoding::kUnknown:
      break;
  }
  throw std::invalid_argument("image.encoding: unknown encoding " +
                              std::to_string(static_cast<int>(image.encoding)) +
                              " (expected RGB8=1, BGR8=2, JPEG=3, PNG=4)");
}

std::vector<uint8_t> DecodeAndResize(const RawImage& image, const ImageSpec& spec) {
  ValidateRawImage(image);
  if (spec.width <= 0 || spec.height <= 0) {
    throw std::invalid_argument("image spec: model input size must be positive, got " +
                                std::to_string(spec.width) + "x" + std::to_string(spec.height));
  }
  // Decode to 3-channel 8-bit, resize, then swap B and R where needed: a per-pixel channel
  // permutation commutes with cv::resize (channels are resized independently), so this equals
  // converting first, on fewer pixels.
  cv::Mat decoded;
  bool is_bgr = true;
  // const_cast: cv::Mat wraps the buffer without copying; it is only read.
  uint8_t* bytes = const_cast<uint8_t*>(image.data.data());
  if (image.encoding == ImageEncoding::kRgb8 || image.encoding == ImageEncoding::kBgr8) {
    decoded = cv::Mat(image.height, image.width, CV_8UC3, bytes);
    is_bgr = image.encoding == ImageEncoding::kBgr8;
  } else {
    const cv::Mat buf(1, static_cast<int>(image.data.size()), CV_8UC1, bytes);
    int k = 1;
    if (image.encoding == ImageEncoding::kJpeg && spec.decode == Decode::kReduced) {
      k = ReducedDecodeFactor(image.width, image.height, spec.width, spec.height);
    }
    const int flag = k == 8   ? cv::IMREAD_REDUCED_COLOR_8
                     : k == 4 ? cv::IMREAD_REDUCED_COLOR_4
                     : k == 2 ? cv::IMREAD_REDUCED_COLOR_2
                              : cv::IMREAD_COLOR;
    decoded = cv::imdecode(buf, flag);
    if (decoded.empty()) {
      throw std::invalid_argument(std::string("image.data: cannot decode ") +
                                  (image.encoding == ImageEncoding::kJpeg ? "JPEG" : "PNG") +
                                  " (" + std::to_string(image.data.size()) + " bytes)");
    }
    if (decoded.cols != (image.width + k - 1) / k || decoded.rows != (image.height + k - 1) / k) {
      throw std::invalid_argument("image.width/height: declared " + std::to_string(image.width) +
                                  "x" + std::to_string(image.height) + ", decoded " +
                                  std::to_string(decoded.cols) + "x" +
                                  std::to_string(decoded.rows) +
                                  (k > 1 ? " at 1/" + std::to_string(k) + " scale" : ""));
    }
  }
  cv::Mat resized;
  if (decoded.cols == spec.width && decoded.rows == spec.height) {
    resized = decoded.clone();
  } else {
    cv::resize(decoded, resized, cv::Size(spec.width, spec.height), 0, 0,
               spec.interpolation == Interpolation::kArea ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  if (is_bgr) cv::cvtColor(resized, resized, cv::COLOR_BGR2RGB);
  if (!resized.isContinuous()) resized = resized.clone();
  return std::vector<uint8_t>(resized.data, resized.data + resized.total() * 3);
}

std::vector<float> PreprocessImage(const RawImage& image, const ImageSpec& spec) {
  const std::vector<uint8_t> hwc = DecodeAndResize(image, spec);
  const size_t plane = static_cast<size_t>(spec.width) * spec.height;
  std::vector<float> chw(plane * 3);
  for (int c = 0; c < 3; ++c) {
    const float mean = spec.mean[static_cast<size_t>(c)];
    const float sd = spec.std[static_cast<size_t>(c)];
    float* out = chw.data() + plane * static_cast<size_t>(c);
    for (size_t i = 0; i < plane; ++i) {
      const float v = static_cast<float>(hwc[i * 3 + static_cast<size_t>(c)]) / 255.0f;
      out[i] = (v - mean) / sd;
    }
  }
  return chw;
}

}  // namespace runtime
}  // namespace sng

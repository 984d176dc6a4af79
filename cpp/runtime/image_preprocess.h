// The model's image preprocessing, the C++ side of the one documented function (the Python side
// lives with the model, python/sng/models/preprocess.py): decode to RGB, cv::resize to (width,
// height) with the named interpolation, float / 255, (x - mean) / std per channel, CHW float32.
// Decode::kReduced decodes a JPEG with libjpeg's DCT scaling (cv::IMREAD_REDUCED_COLOR_k) at the
// largest k in {2, 4, 8} that keeps ceil(W / k) x ceil(H / k) at least the model input size.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sng {
namespace runtime {

// image_t.ENCODING_* values.
enum class ImageEncoding : int8_t { kUnknown = 0, kRgb8 = 1, kBgr8 = 2, kJpeg = 3, kPng = 4 };

struct RawImage {
  int64_t utime = 0;         // [us]
  std::string camera_name;   //
  int width = 0;             // [px] declared width
  int height = 0;            // [px] declared height
  ImageEncoding encoding = ImageEncoding::kUnknown;
  std::vector<uint8_t> data;  // raw pixels or compressed file bytes
};

enum class Interpolation { kArea, kLinear };
enum class Decode { kFull, kReduced };

struct ImageSpec {
  int width = 0;                         // [px] model input width
  int height = 0;                        // [px] model input height
  std::array<float, 3> mean{};           // [-] per RGB channel, after / 255
  std::array<float, 3> std{{1, 1, 1}};   // [-] per RGB channel, > 0
  Interpolation interpolation = Interpolation::kArea;
  Decode decode = Decode::kFull;          // JPEG only; PNG and raw pixels are always full
};

// "area" | "linear"; throws std::invalid_argument naming the value.
Interpolation ParseInterpolation(const std::string& name);

// "full" | "reduced"; throws std::invalid_argument naming the value.
Decode ParseDecode(const std::string& name);

// The largest k in {1, 2, 4, 8} with ceil(width / k) >= out_width and ceil(height / k) >=
// out_height: the JPEG decode scale of Decode::kReduced.
int ReducedDecodeFactor(int width, int height, int out_width, int out_height);

// Checks declared sizes and encoding without decoding; throws std::invalid_argument naming the
// field and the value (image.width, image.encoding, image.size ...).
void ValidateRawImage(const RawImage& image);

// Decoded, resized RGB (uint8, HWC, spec.height x spec.width x 3); throws std::invalid_argument on
// bad declared sizes, unknown encodings, undecodable data, or decoded sizes that differ from the
// declared ones.
std::vector<uint8_t> DecodeAndResize(const RawImage& image, const ImageSpec& spec);

// The full preprocessing: CHW float32 of 3 x spec.height x spec.width.
std::vector<float> PreprocessImage(const RawImage& image, const ImageSpec& spec);

}  // namespace runtime
}  // namespace sng

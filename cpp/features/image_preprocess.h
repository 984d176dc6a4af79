// The model's image preprocessing, the one implementation (bound to Python as sng._features and
// wrapped by python/sng/models/preprocess.py): decode to RGB, cv::resize to (width, height) with
// the named interpolation, float / 255, (x - mean) / std per channel, CHW float32.
// Decode::kReduced decodes a JPEG with libjpeg's DCT scaling (cv::IMREAD_REDUCED_COLOR_k) at the
// largest k in {2, 4, 8} that keeps ceil(W / k) x ceil(H / k) at least the model input size.
//
// Two stages, so a training cache can store the first: DecodeAndResize (-> uint8 HWC RGB at the
// model resolution) and Normalize (-> float32 CHW); PreprocessImage is their composition.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sng {
namespace features {

// image_t.ENCODING_* values.
enum class ImageEncoding : int8_t { kUnknown = 0, kRgb8 = 1, kBgr8 = 2, kJpeg = 3, kPng = 4 };

struct RawImage {
  int64_t utime = 0;        // [us]
  std::string camera_name;  //
  int width = 0;            // [px] declared width
  int height = 0;           // [px] declared height
  ImageEncoding encoding = ImageEncoding::kUnknown;
  std::vector<uint8_t> data;  // raw pixels or compressed file bytes
};

// Decoded 8-bit RGB, row-major HWC.
struct RgbImage {
  int width = 0;              // [px]
  int height = 0;             // [px]
  std::vector<uint8_t> data;  // [height * width * 3] R, G, B
};

enum class Interpolation { kArea, kLinear };
enum class Decode { kFull, kReduced };

struct ImageSpec {
  int width = 0;                        // [px] model input width
  int height = 0;                       // [px] model input height
  std::array<float, 3> mean{};          // [-] per RGB channel, after / 255
  std::array<float, 3> std{{1, 1, 1}};  // [-] per RGB channel, > 0
  Interpolation interpolation = Interpolation::kArea;
  Decode decode = Decode::kFull;  // JPEG only; PNG and raw pixels are always full
};

// "area" | "linear"; throws std::invalid_argument naming the value.
Interpolation ParseInterpolation(const std::string& name);
std::string InterpolationName(Interpolation interpolation);

// "full" | "reduced"; throws std::invalid_argument naming the value.
Decode ParseDecode(const std::string& name);
std::string DecodeName(Decode decode);

// The largest k in {1, 2, 4, 8} with ceil(width / k) >= out_width and ceil(height / k) >=
// out_height: the JPEG decode scale of Decode::kReduced.
int ReducedDecodeFactor(int width, int height, int out_width, int out_height);

// (width, height) from a JPEG's start-of-frame header, or from a PNG's IHDR; nullopt when the
// bytes are not that format (or the header is cut short).
std::optional<std::pair<int, int>> JpegSize(const uint8_t* data, size_t size);
std::optional<std::pair<int, int>> PngSize(const uint8_t* data, size_t size);

// Compressed bytes of unknown size (a JPEG or PNG file, as a dataset stores it) as a RawImage:
// encoding and declared size read from the file's header. Throws std::invalid_argument
// ("image: ...") when the bytes are empty or neither a JPEG nor a PNG with a readable header.
RawImage EncodedImage(std::vector<uint8_t> data);

// Checks declared sizes and encoding without decoding; throws std::invalid_argument naming the
// field and the value (image.width, image.encoding, image.size ...).
void ValidateRawImage(const RawImage& image);

// Checks the model input size and the normalisation; throws std::invalid_argument naming the
// field ("image spec: ...").
void ValidateImageSpec(const ImageSpec& spec);

// Decoded RGB at the decode scale (the file's size, or 1/k of it for Decode::kReduced on a
// JPEG), not resized. Throws std::invalid_argument on bad declared sizes, unknown encodings,
// undecodable data, or decoded sizes that differ from the declared ones.
RgbImage DecodeRgb(const RawImage& image, const ImageSpec& spec);

// cv::resize to spec.width x spec.height with spec.interpolation (a copy when the size is the
// model's already). Throws std::invalid_argument on an empty or inconsistent image.
RgbImage ResizeRgb(const RgbImage& rgb, const ImageSpec& spec);

// Decoded, resized RGB (uint8, HWC, spec.height x spec.width x 3): ResizeRgb(DecodeRgb(...)),
// computed with the channel swap after the resize (a per-pixel permutation commutes with
// cv::resize, which resizes channels independently), so equal to it byte for byte.
std::vector<uint8_t> DecodeAndResize(const RawImage& image, const ImageSpec& spec);

// uint8 HWC RGB at the model resolution -> CHW float32 of 3 x spec.height x spec.width:
// (x / 255 - mean) / std in float. Throws std::invalid_argument when the size is not the
// spec's.
std::vector<float> Normalize(const RgbImage& rgb, const ImageSpec& spec);

// The full preprocessing: Normalize(DecodeAndResize(image, spec)).
std::vector<float> PreprocessImage(const RawImage& image, const ImageSpec& spec);

}  // namespace features
}  // namespace sng

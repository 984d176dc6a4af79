// The runtime's names for the model's image preprocessing, whose one implementation lives in the
// feature library (features/image_preprocess.h).
#pragma once

#include "features/image_preprocess.h"

namespace sng {
namespace runtime {

using features::Decode;
using features::DecodeAndResize;
using features::ImageEncoding;
using features::ImageSpec;
using features::Interpolation;
using features::ParseDecode;
using features::ParseInterpolation;
using features::PreprocessImage;
using features::RawImage;
using features::ReducedDecodeFactor;
using features::ValidateRawImage;

}  // namespace runtime
}  // namespace sng

// The runtime's names for the TBT token encoder, whose one implementation lives in the feature
// library (features/token_encoder.h).
#pragma once

#include "features/token_encoder.h"

namespace sng {
namespace runtime {

using features::EncodedTbt;
using features::TokenEncoder;

}  // namespace runtime
}  // namespace sng

#include "sng/pose2.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sng/check.h"

namespace sng {

void CheckPose(const Pose2& pose, std::string_view field) {
  const double values[] = {pose.x, pose.y, pose.yaw};
  const char* const names[] = {".x", ".y", ".yaw"};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(values[i])) {
      throw std::invalid_argument(std::string(field) + names[i] + ": " + FormatDouble(values[i]) +
                                  " is not finite");
    }
  }
}

}  // namespace sng

#include "sng/pose2.h"

#include "sng/check.h"

namespace sng {

void CheckPose(const Pose2& pose, const std::string& field) {
  CheckFinite(pose.x, field + ".x");
  CheckFinite(pose.y, field + ".y");
  CheckFinite(pose.yaw, field + ".yaw");
}

}  // namespace sng

#include "sng/command.h"

#include <algorithm>

#include "sng/check.h"

namespace sng {

Command DrivingCommand(const Route& route, const Pose2& ego, double s) {
  CheckPose(ego, "ego");
  CheckFinite(s, "s");
  if (s >= route.length() - kCommandEndToleranceM) return Command::kUnknown;
  const Eigen::Vector2d world = route.PointAt(std::min(s + kCommandLookaheadM, route.length()));
  const double y = (WorldFromEgo(ego).inverse() * world).y();
  if (y >= kCommandLateralM) return Command::kLeft;
  if (y <= -kCommandLateralM) return Command::kRight;
  return Command::kForward;
}

}  // namespace sng

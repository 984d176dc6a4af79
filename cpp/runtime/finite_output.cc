#include "runtime/finite_output.h"

#include <cmath>
#include <sstream>

namespace sng {
namespace runtime {

namespace {

std::string Bad(const std::string& field, double v) {
  std::ostringstream os;
  os << field << " = " << v;
  return os.str();
}

}  // namespace

std::string FirstNonFinitePlan(const PlannerOutput& out) {
  const std::pair<const char*, double> origin[] = {
      {"origin_x", out.origin_x}, {"origin_y", out.origin_y}, {"origin_yaw", out.origin_yaw}};
  for (const auto& [name, v] : origin) {
    if (!std::isfinite(v)) return Bad(name, v);
  }
  for (size_t k = 0; k < out.poses.size(); ++k) {
    const TimedPose& p = out.poses[k];
    const std::pair<const char*, double> fields[] = {
        {"x", p.x}, {"y", p.y}, {"yaw", p.yaw}, {"t", p.t}};
    for (const auto& [name, v] : fields) {
      if (!std::isfinite(v)) return Bad("poses[" + std::to_string(k) + "]." + name, v);
    }
  }
  return "";
}

std::string FirstNonFiniteSng(const PlannerOutput& out) {
  if (!out.sng_valid) return "";
  const Sng& s = out.sng;
  const std::pair<const char*, double> fields[] = {
      {"sng.route_s", s.localization.s},
      {"sng.lateral_offset", s.localization.lateral_offset},
      {"sng.heading_error", s.localization.heading_error},
      {"sng.spacing", s.path.spacing_m},
      {"sng.current_distance", s.tbt.distance_m},
      {"sng.current_time", s.tbt.time_s}};
  for (const auto& [name, v] : fields) {
    if (!std::isfinite(v)) return Bad(name, v);
  }
  for (size_t i = 0; i < s.path.points.size(); ++i) {
    const auto& p = s.path.points[i];
    if (!std::isfinite(p.x())) return Bad("sng.path[" + std::to_string(i) + "].x", p.x());
    if (!std::isfinite(p.y())) return Bad("sng.path[" + std::to_string(i) + "].y", p.y());
  }
  return "";
}

bool MakeOutputFinite(PlannerOutput* out) {
  const std::string sng_bad = FirstNonFiniteSng(*out);
  const std::string plan_bad = FirstNonFinitePlan(*out);
  if (sng_bad.empty() && plan_bad.empty()) return false;
  std::string why;
  if (!sng_bad.empty()) {
    out->sng_valid = false;
    why = "SNG not finite (" + sng_bad + "): published invalid";
  }
  if (!plan_bad.empty() || out->valid) {
    // A plan made from a non-finite SNG is not trusted either.
    if (out->valid) out->status = PlanStatus::kModelError;
    out->valid = false;
    out->poses.clear();
    out->origin_x = out->origin_y = out->origin_yaw = 0.0;
    why += std::string(why.empty() ? "" : "; ") + "plan not finite (" +
           (plan_bad.empty() ? sng_bad : plan_bad) + "): published empty";
  }
  out->reason += (out->reason.empty() ? "" : "; ") + why;
  return true;
}

}  // namespace runtime
}  // namespace sng

#include "features/light_features.h"

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "sng/check.h"
#include "sng/localization.h"

namespace sng {
namespace features {

namespace {

// [m] a projection this close to the route's first or last point is clamped to it (the
// cumulative arc length of the last point and segment start + length may differ by rounding).
constexpr double kEndToleranceM = 1e-6;

void CheckRange(double value, double lo, bool lo_open, double hi, const char* field) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) && value <= hi;
  if (!ok) {
    throw std::invalid_argument(std::string("light_params.") + field + ": " + FormatDouble(value) +
                                " is not in " + (lo_open ? "(" : "[") + FormatDouble(lo) + ", " +
                                FormatDouble(hi) + "]");
  }
}

}  // namespace

void LightFeatureParams::Validate() const {
  CheckRange(range_m, 0.0, true, 1000.0, "range_m");
  CheckRange(lateral_m, 0.0, true, 20.0, "lateral_m");
  CheckRange(nose_offset_m, 0.0, false, 20.0, "nose_offset_m");
}

std::array<float, kLightChannels> NoLightChannels() { return {0.0f, 0.0f, 0.0f, 1.0f}; }

std::array<float, kLightChannels> LightChannels(const Route& route, double s_ego,
                                                const std::vector<LightObservation>& lights,
                                                const LightFeatureParams& p) {
  p.Validate();
  CheckFinite(s_ego, "s_ego");
  if (lights.empty() || route.points().size() < 2) return NoLightChannels();
  const double s_nose = s_ego + p.nose_offset_m;
  // The SNG core's projection, restricted to the route from the nose to range_m past it: no
  // heading term, no global search (the off-route fallback never triggers).
  SngParams proj;
  proj.heading_weight_m_per_rad = 0.0;
  proj.search_back_m = 0.0;
  proj.search_ahead_m = p.range_m;
  proj.off_route_threshold_m = std::numeric_limits<double>::max();
  std::optional<size_t> best;
  double best_ahead_m = 0.0;
  for (size_t i = 0; i < lights.size(); ++i) {
    const LightObservation& l = lights[i];
    const bool colored = l.color == LightColor::kRed || l.color == LightColor::kYellow ||
                         l.color == LightColor::kGreen;
    if (!colored || !std::isfinite(l.x) || !std::isfinite(l.y)) continue;
    const Localization at = Localize(route, Pose2{l.x, l.y, 0.0}, s_nose, proj);
    // clamped to the route's first or last point: the light lies before or past the route
    if (at.s <= kEndToleranceM || at.s >= route.length() - kEndToleranceM) continue;
    const double ahead_m = at.s - s_nose;
    if (!(ahead_m > 0.0 && ahead_m <= p.range_m)) continue;
    if (!(std::fabs(at.lateral_offset) <= p.lateral_m)) continue;
    if (!best || ahead_m < best_ahead_m) {
      best = i;
      best_ahead_m = ahead_m;
    }
  }
  if (!best) return NoLightChannels();
  std::array<float, kLightChannels> out{0.0f, 0.0f, 0.0f, 0.0f};
  out[static_cast<size_t>(lights[*best].color) - 1] = 1.0f;  // red 1, yellow 2, green 3
  out[3] = static_cast<float>(best_ahead_m / p.range_m);
  return out;
}

}  // namespace features
}  // namespace sng

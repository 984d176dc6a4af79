#include "runtime/guard.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pdm/idm.h"
#include "pdm/polyline.h"
#include "runtime/fallback.h"
#include "sng/route.h"

namespace sng {
namespace runtime {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kIdmDtS = 0.1;              // [s] IDM rollout step (the PDM score's 10 Hz)
constexpr int kCurvatureHalfBase = 2;        // samples each side of a curvature estimate (4 m)
constexpr double kMinCurvaturePerM = 1e-4;   // [1/m] straighter than this: no curve cap
constexpr double kMinDesiredSpeedMps = 1.0;  // [m/s] the desired speed never drops below
constexpr double kReachExtraM = 40.0;        // [m] centerline beyond 4 s at the larger speed
constexpr double kObjectFarM = 30.0;         // [m] objects this far beyond the reach are skipped
constexpr double kCrossingCos = 0.7071;      // cos 45 deg: heading more across the route: crossing

double WrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

void RequireFinite(double v, const char* what) {
  if (!std::isfinite(v)) {
    throw std::invalid_argument(std::string("guard: ") + what + " must be finite, got " +
                                std::to_string(v));
  }
}

pdm::Points2 Polyline(const RouteWindow& w) {
  pdm::Points2 p(static_cast<Eigen::Index>(w.x.size()), 2);
  for (size_t i = 0; i < w.x.size(); ++i) {
    p(static_cast<Eigen::Index>(i), 0) = w.x[i];
    p(static_cast<Eigen::Index>(i), 1) = w.y[i];
  }
  return p;
}

struct WindowPoint {
  double x, y, yaw;
};

// The window's centerline at arc length `s_window` [m] from points[0] (clamped to its ends).
WindowPoint At(const RouteWindow& w, double s_window) {
  const size_t n = w.x.size();
  const double u = std::clamp(s_window / RouteWindow::kStepM, 0.0, static_cast<double>(n - 1));
  const size_t i = std::min(static_cast<size_t>(u), n - 2);
  const double f = u - static_cast<double>(i);
  return {w.x[i] + f * (w.x[i + 1] - w.x[i]), w.y[i] + f * (w.y[i + 1] - w.y[i]),
          w.yaw[i] + f * WrapAngle(w.yaw[i + 1] - w.yaw[i])};
}

// [m/s] IDM desired speed: guard_max_speed_mps, capped by every curve ahead at
// sqrt(a_lat / curvature) reached at guard_curve_decel_mps2 from here.
double DesiredSpeed(const RouteWindow& w, const PlannerParams& p) {
  double v0 = p.guard_max_speed_mps;
  const int n = static_cast<int>(w.x.size());
  const double i_ego = (w.s_ego - w.s_first) / RouteWindow::kStepM;
  for (int i = kCurvatureHalfBase; i + kCurvatureHalfBase < n; ++i) {
    const double ahead_m = (static_cast<double>(i) - i_ego) * RouteWindow::kStepM;
    if (ahead_m < -RouteWindow::kStepM * kCurvatureHalfBase) continue;  // behind the ego
    const double kappa =
        std::fabs(WrapAngle(w.yaw[i + kCurvatureHalfBase] - w.yaw[i - kCurvatureHalfBase])) /
        (2.0 * kCurvatureHalfBase * RouteWindow::kStepM);
    if (kappa < kMinCurvaturePerM) continue;
    const double v_curve = std::sqrt(p.guard_max_lateral_accel_mps2 / kappa);
    v0 = std::min(
        v0, std::sqrt(v_curve * v_curve + 2.0 * p.guard_curve_decel_mps2 * std::max(0.0, ahead_m)));
  }
  return std::max(v0, kMinDesiredSpeedMps);
}

// [m] arc length within which the guard's path returns from the ego's offset to the centerline.
double ReturnLengthM(const EgoState& ego, const PlannerParams& p) {
  return std::max(p.guard_return_min_m, p.guard_return_time_s * std::max(0.0, ego.vx));
}

// [m] the guard path's lateral offset `d_m` [m] of arc length ahead of the ego, starting from
// the ego's `offset_m` and back to 0 at `return_m` (smoothstep; the full offset behind the ego).
double ReturnOffsetM(double offset_m, double d_m, double return_m) {
  const double u = std::clamp(d_m / return_m, 0.0, 1.0);
  return offset_m * (1.0 - u * u * (3.0 - 2.0 * u));
}

// [m] how far the model's chord of the centerline passes from the centerline at the window arc
// length `s` [m], on the side of `lateral_m` (Localize's sign, left positive); 0 when on the
// other side. The model's navigation path has a point every `chord_m` of arc length from the
// ego's arc length `s_ego` [m] (SampleRouteAhead): the chord containing s is
// [s_ego + k chord_m, s_ego + (k + 1) chord_m], k = floor((s - s_ego) / chord_m), continued
// past the path's last point, cut at the window's ends. On an arc it is at most the chord
// sagitta (ChordSagittaM, at the chord's middle); it also covers a corner (a turn shorter than
// a chord) and the S of a lane change.
double ChordAllowanceM(const RouteWindow& w, double s, double lateral_m, double chord_m,
                       double s_ego, double window_len) {
  if (!(chord_m > 0) || !std::isfinite(s) || !(std::fabs(lateral_m) > 0)) return 0.0;
  const double k = std::floor((s - s_ego) / chord_m);
  const double s_a = std::max(0.0, s_ego + k * chord_m);
  const double s_b = std::min(window_len, s_ego + (k + 1.0) * chord_m);
  const WindowPoint p = At(w, s), a = At(w, s_a), b = At(w, s_b);
  const double ux = b.x - a.x, uy = b.y - a.y, len = std::hypot(ux, uy);
  if (!(len > 0)) return 0.0;
  // the centerline point's signed distance from the chord (left of a->b positive): the chord
  // lies on the other side of the centerline, by as much
  const double d = (ux * (p.y - a.y) - uy * (p.x - a.x)) / len;
  return -d * lateral_m > 0 ? std::fabs(d) : 0.0;
}

// Half extents [m] of an object's box along and across a route whose tangent is `tangent`
// [rad]: the box's projections onto the tangent and its normal.
struct HalfExtent {
  double along = 0, across = 0;
};
HalfExtent HalfExtentOn(const ObjectState& o, double tangent) {
  const double rel = o.yaw - tangent;
  const double ca = std::fabs(std::cos(rel)), sa = std::fabs(std::sin(rel));
  return {0.5 * (o.length * ca + o.width * sa), 0.5 * (o.length * sa + o.width * ca)};
}

// Ego frame of `ego` from world (x, y, yaw).
TimedPose ToEgo(const EgoState& ego, double x, double y, double yaw) {
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  const double dx = x - ego.x, dy = y - ego.y;
  return TimedPose{c * dx + s * dy, -s * dx + c * dy, WrapAngle(yaw - ego.yaw), 0.0};
}

}  // namespace

double RouteWindow::ahead_m() const {
  if (x.empty()) return 0.0;
  return std::max(0.0, s_first + RouteWindow::kStepM * static_cast<double>(x.size() - 1) - s_ego);
}

RouteWindow MakeRouteWindow(const Route& route, double s_ego, double ahead_m, double behind_m) {
  RequireFinite(s_ego, "s_ego");
  if (!(ahead_m > 0) || !std::isfinite(ahead_m)) {
    throw std::invalid_argument("guard: ahead_m must be finite and > 0, got " +
                                std::to_string(ahead_m));
  }
  if (!(behind_m >= 0) || !std::isfinite(behind_m)) {
    throw std::invalid_argument("guard: behind_m must be finite and >= 0, got " +
                                std::to_string(behind_m));
  }
  RouteWindow w;
  w.s_ego = std::clamp(s_ego, 0.0, route.length());
  w.s_first = std::max(0.0, w.s_ego - behind_m);
  const double s_last = std::min(route.length(), w.s_ego + ahead_m);
  // Whole steps from s_first (the last sample may stop short of s_last), at least 2 samples.
  const int n =
      std::max(2, 1 + static_cast<int>(std::floor((s_last - w.s_first) / RouteWindow::kStepM)));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = route.PointAt(w.s_first + RouteWindow::kStepM * i);
    w.x.push_back(p.x());
    w.y.push_back(p.y());
  }
  // Tangents by central differences of the samples (the route's own segment yaws step at every
  // vertex; these turn smoothly through a curve drawn every 1-2 m).
  w.yaw.resize(w.x.size());
  for (size_t i = 0; i < w.x.size(); ++i) {
    const size_t a = i == 0 ? 0 : i - 1;
    const size_t b = std::min(i + 1, w.x.size() - 1);
    const double dx = w.x[b] - w.x[a], dy = w.y[b] - w.y[a];
    w.yaw[i] = (dx == 0 && dy == 0) ? route.YawAt(w.s_first + RouteWindow::kStepM * i)
                                    : std::atan2(dy, dx);
  }
  return w;
}

double GuardReachM(double speed_mps, const PlannerParams& params, double horizon_s) {
  return horizon_s * std::max(std::max(0.0, speed_mps), params.guard_max_speed_mps) + kReachExtraM;
}

double ChordSagittaM(double curvature_per_m, double chord_m) {
  const double k = std::fabs(curvature_per_m);
  if (!(chord_m > 0) || !(k > 0)) return 0.0;
  const double half_angle = std::min(0.5 * k * chord_m, M_PI);  // [rad] half the arc's turn
  if (half_angle < 1e-4) return k * chord_m * chord_m / 8.0;    // the series: no cancellation
  return (1.0 - std::cos(half_angle)) / k;
}

CorridorCheck CheckCorridor(const std::vector<TimedPose>& poses, const EgoState& ego,
                            const RouteWindow& window, const PlannerParams& params, double chord_m,
                            double ego_offset_m) {
  CorridorCheck out;
  if (poses.empty()) return out;
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  pdm::Points2 pts(static_cast<Eigen::Index>(poses.size()), 2);
  for (size_t k = 0; k < poses.size(); ++k) {
    pts(static_cast<Eigen::Index>(k), 0) = ego.x + c * poses[k].x - s * poses[k].y;
    pts(static_cast<Eigen::Index>(k), 1) = ego.y + s * poses[k].x + c * poses[k].y;
  }
  const pdm::Projection proj = pdm::ProjectPoints(pts, Polyline(window));
  const double window_len = RouteWindow::kStepM * static_cast<double>(window.x.size() - 1);
  const double ego_in_window = window.s_ego - window.s_first;
  const double return_m = ReturnLengthM(ego, params);
  const double ego_offset = std::isfinite(ego_offset_m) ? ego_offset_m : 0.0;
  double worst_excess = -kInf;
  for (size_t k = 0; k < poses.size(); ++k) {
    const auto e = static_cast<Eigen::Index>(k);
    const double lateral = proj.lateral(e);
    const double off = std::fabs(lateral);
    // on the ego's side, as far off as the guard's own path back from the ego's offset
    const double back =
        lateral * ego_offset > 0
            ? std::fabs(ReturnOffsetM(ego_offset, proj.s(e) - ego_in_window, return_m))
            : 0.0;
    const double allowed =
        params.guard_corridor_m +
        std::max(ChordAllowanceM(window, proj.s(e), lateral, chord_m, ego_in_window, window_len),
                 back);
    if (out.pose < 0 || off > out.max_offset_m || std::isnan(off)) out.max_offset_m = off;
    const double excess = off - allowed;
    if (out.pose < 0 || excess > worst_excess || std::isnan(off)) {
      worst_excess = std::isnan(off) ? kInf : excess;
      out.pose = static_cast<int>(k);
      out.offset_m = off;
      out.allowed_m = allowed;
      if (std::isnan(off)) break;
    }
  }
  out.leaves = !(worst_excess <= 0.0);  // NaN leaves
  return out;
}

std::optional<LightStop> FirstLightStop(const RouteWindow& window, const TrafficLightList& lights,
                                        double speed_mps, const PlannerParams& p) {
  std::optional<LightStop> best;
  if (window.x.size() < 2 || lights.lights.empty()) return best;
  std::vector<size_t> cand;
  for (size_t i = 0; i < lights.lights.size(); ++i) {
    const TrafficLight& l = lights.lights[i];
    const bool stops = l.state == LightState::kRed || l.state == LightState::kYellow;
    if (stops && std::isfinite(l.x) && std::isfinite(l.y) && std::isfinite(l.yaw) &&
        std::isfinite(l.width)) {
      cand.push_back(i);
    }
  }
  if (cand.empty()) return best;
  pdm::Points2 pts(static_cast<Eigen::Index>(cand.size()), 2);
  for (size_t k = 0; k < cand.size(); ++k) {
    pts(static_cast<Eigen::Index>(k), 0) = lights.lights[cand[k]].x;
    pts(static_cast<Eigen::Index>(k), 1) = lights.lights[cand[k]].y;
  }
  const pdm::Projection proj = pdm::ProjectPoints(pts, Polyline(window));
  const double window_len = RouteWindow::kStepM * static_cast<double>(window.x.size() - 1);
  const double nose_w = window.s_ego - window.s_first + p.ego_rear_axle_to_center_m +
                        0.5 * p.ego_length_m;  // the ego's nose, window arc length
  const double v = std::max(0.0, std::isfinite(speed_mps) ? speed_mps : 0.0);
  for (size_t k = 0; k < cand.size(); ++k) {
    const TrafficLight& l = lights.lights[cand[k]];
    const auto e = static_cast<Eigen::Index>(k);
    const double s_w = proj.s(e);
    if (!(s_w > 0.0 && s_w < window_len)) continue;  // the projection is an end: not this road
    if (!(std::fabs(proj.lateral(e)) <= 0.5 * l.width + p.guard_light_lateral_margin_m)) continue;
    if (!(std::fabs(WrapAngle(l.yaw - At(window, s_w).yaw)) <= p.guard_light_max_heading_rad)) {
      continue;
    }
    const double ahead = s_w - nose_w;
    if (!(ahead > 0.0)) continue;  // the nose is past the line: in the junction, clear it
    if (l.state == LightState::kYellow &&
        v * v / (2.0 * p.guard_yellow_stop_decel_mps2) > ahead - p.guard_stop_margin_m) {
      continue;  // too close to stop comfortably: go on through the yellow
    }
    if (!best || ahead < best->ahead_m) {
      best = LightStop{l.id, l.state, window.s_first + s_w, ahead};
    }
  }
  return best;
}

TrafficLightList HoldMissedLights(const TrafficLightList& fresh, int64_t fresh_utime,
                                  const std::vector<HeldLight>& held, int64_t now_utime,
                                  double hold_ms, std::vector<HeldLight>* next) {
  TrafficLightList out = fresh;
  std::vector<HeldLight> keep;
  auto stops = [](LightState s) { return s == LightState::kRed || s == LightState::kYellow; };
  for (const TrafficLight& l : fresh.lights) {
    if (stops(l.state)) keep.push_back(HeldLight{l, fresh_utime});
  }
  if (hold_ms > 0) {
    for (const HeldLight& h : held) {
      const bool listed = std::any_of(fresh.lights.begin(), fresh.lights.end(),
                                      [&h](const TrafficLight& l) { return l.id == h.light.id; });
      // |age|: a late list (older than the one that last had the light) holds it too; a clock
      // that jumped back by more than hold_ms (a restarted log) drops it
      const double age_ms = static_cast<double>(now_utime - h.seen_utime) * 1e-3;
      if (listed || !stops(h.light.state) || !(std::abs(age_ms) <= hold_ms)) continue;
      out.lights.push_back(h.light);
      keep.push_back(h);
    }
  }
  if (next != nullptr) *next = std::move(keep);
  return out;
}

bool PlanPassesStopLine(const std::vector<TimedPose>& poses, const EgoState& ego,
                        const RouteWindow& window, double s, const PlannerParams& p) {
  if (poses.empty() || window.x.size() < 2) return false;
  const double front_m = RearAxleToNoseM(p);
  const double c = std::cos(ego.yaw), sn = std::sin(ego.yaw);
  pdm::Points2 pts(static_cast<Eigen::Index>(poses.size()), 2);
  for (size_t k = 0; k < poses.size(); ++k) {
    const TimedPose& q = poses[k];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.yaw)) return true;
    const double nx = q.x + front_m * std::cos(q.yaw), ny = q.y + front_m * std::sin(q.yaw);
    pts(static_cast<Eigen::Index>(k), 0) = ego.x + c * nx - sn * ny;
    pts(static_cast<Eigen::Index>(k), 1) = ego.y + sn * nx + c * ny;
  }
  const pdm::Projection proj = pdm::ProjectPoints(pts, Polyline(window));
  for (Eigen::Index k = 0; k < proj.s.size(); ++k) {
    if (window.s_first + proj.s(k) > s) return true;
  }
  return false;
}

std::vector<double> PathProgress(const std::vector<TimedPose>& poses) {
  std::vector<double> out;
  out.reserve(poses.size());
  double d = 0.0, x = 0.0, y = 0.0;
  for (const TimedPose& q : poses) {
    d += std::hypot(q.x - x, q.y - y);
    x = q.x;
    y = q.y;
    out.push_back(d);
  }
  return out;
}

GuardPlan PlanGuard(const RouteWindow& window, double lateral_offset_m, double destination_s,
                    const EgoState& ego, const ObjectList& objects, const PlannerParams& p,
                    const std::vector<double>& times, const std::vector<double>& max_distance_m,
                    const PassProfile* pass) {
  if (!max_distance_m.empty() && max_distance_m.size() != times.size()) {
    throw std::invalid_argument("guard: " + std::to_string(max_distance_m.size()) +
                                " max distances for " + std::to_string(times.size()) + " times");
  }
  for (const auto& [v, what] : {std::pair{lateral_offset_m, "lateral_offset_m"},
                                {ego.x, "ego.x"},
                                {ego.y, "ego.y"},
                                {ego.yaw, "ego.yaw"},
                                {ego.vx, "ego.vx"}}) {
    RequireFinite(v, what);
  }
  if (std::isnan(destination_s)) throw std::invalid_argument("guard: destination_s is NaN");
  if (window.x.size() < 2 || window.y.size() != window.x.size() ||
      window.yaw.size() != window.x.size()) {
    throw std::invalid_argument("guard: the route window needs >= 2 samples, got " +
                                std::to_string(window.x.size()));
  }
  GuardPlan out;
  if (times.empty()) return out;
  const double horizon_s = *std::max_element(times.begin(), times.end());
  RequireFinite(horizon_s, "times");
  const int num_steps = std::max(1, static_cast<int>(std::ceil(horizon_s / kIdmDtS - 1e-9)));
  const Eigen::Index n1 = num_steps + 1;
  const double v_ego = std::max(0.0, ego.vx);
  const double front_m = RearAxleToNoseM(p);
  const double window_len = RouteWindow::kStepM * static_cast<double>(window.x.size() - 1);
  const double ego_in_window = window.s_ego - window.s_first;

  // ---- objects along the centerline at every step (constant velocity, as the collision check)
  const double max_dt = p.max_objects_age_ms * 1e-3;
  const double dt0 =
      std::clamp(static_cast<double>(ego.utime - objects.utime) * 1e-6, -max_dt, max_dt);
  std::vector<size_t> near;
  const double far_m = window.ahead_m() + RouteWindow::kBehindM + kObjectFarM;
  for (size_t i = 0; i < objects.objects.size(); ++i) {
    const ObjectState& o = objects.objects[i];
    const double t1 = dt0 + horizon_s;
    const double d0 = std::hypot(o.x + o.vx * dt0 - ego.x, o.y + o.vy * dt0 - ego.y);
    const double d1 = std::hypot(o.x + o.vx * t1 - ego.x, o.y + o.vy * t1 - ego.y);
    if (std::min(d0, d1) - 0.5 * std::hypot(o.length, o.width) <= far_m) near.push_back(i);
  }
  const Eigen::Index num_obj = static_cast<Eigen::Index>(near.size());
  pdm::IdmObjects idm_obj{
      pdm::RowMatrix::Constant(num_obj, n1, -kInf), pdm::RowMatrix::Constant(num_obj, n1, -kInf),
      pdm::RowMatrix::Zero(num_obj, n1), pdm::RowMatrix::Constant(num_obj, n1, kInf),
      pdm::RowMatrix::Zero(num_obj, n1)};
  if (num_obj > 0) {
    pdm::Points2 pts(num_obj * n1, 2);
    for (Eigen::Index k = 0; k < num_obj; ++k) {
      const ObjectState& o = objects.objects[near[static_cast<size_t>(k)]];
      for (Eigen::Index t = 0; t < n1; ++t) {
        const double dt = dt0 + kIdmDtS * static_cast<double>(t);
        pts(k * n1 + t, 0) = o.x + o.vx * dt;
        pts(k * n1 + t, 1) = o.y + o.vy * dt;
      }
    }
    const pdm::Projection proj = pdm::ProjectPoints(pts, Polyline(window));
    for (Eigen::Index k = 0; k < num_obj; ++k) {
      const ObjectState& o = objects.objects[near[static_cast<size_t>(k)]];
      for (Eigen::Index t = 0; t < n1; ++t) {
        const double s_w = proj.s(k * n1 + t);
        // Beyond either end of the window the projection is the end point: not on this road.
        if (!(s_w > 0.0 && s_w < window_len)) continue;
        const double tangent = At(window, s_w).yaw;
        const HalfExtent half = HalfExtentOn(o, tangent);
        const double half_along = half.along, half_across = half.across;
        const double s_rel = s_w - ego_in_window;
        idm_obj.rear_s(k, t) = s_rel - half_along;
        idm_obj.front_s(k, t) = s_rel + half_along;
        idm_obj.speed(k, t) = o.vx * std::cos(tangent) + o.vy * std::sin(tangent);
        // with a pass, the corridor is around the pass's offset there
        const double target = pass ? pass->At(window.s_first + s_w) : 0.0;
        idm_obj.lateral_m(k, t) = proj.lateral(k * n1 + t) - target;
        idm_obj.half_width_m(k, t) = 0.5 * p.ego_width_m + half_across + p.guard_lead_margin_m;
      }
    }
    // The lead at step 0, as the rollout picks it (nearest rear among those ahead of the nose).
    out.lead_gap_m = kInf;
    for (Eigen::Index k = 0; k < num_obj; ++k) {
      const bool in_corridor = std::fabs(idm_obj.lateral_m(k, 0)) < idm_obj.half_width_m(k, 0);
      if (!in_corridor || !(idm_obj.front_s(k, 0) > front_m)) continue;
      const double gap = std::max(idm_obj.rear_s(k, 0) - front_m, 0.0);
      if (gap < out.lead_gap_m) {
        out.lead_gap_m = gap;
        out.lead_object_id = objects.objects[near[static_cast<size_t>(k)]].id;
      }
    }
    if (!out.lead_object_id) out.lead_gap_m = 0;
  }

  // ---- speed profile: the C++ IDM of the PDM reference, one proposal on the centerline
  out.desired_speed_mps = DesiredSpeed(window, p);
  if (pass) out.desired_speed_mps = std::min(out.desired_speed_mps, p.guard_pass_speed_mps);
  out.stop_ahead_m = kInf;
  if (std::isfinite(destination_s)) {
    out.stop_ahead_m = destination_s - window.s_ego - p.guard_stop_margin_m - front_m;
  }
  pdm::IdmParams idm;
  idm.min_gap_m = p.guard_idm_min_gap_m;
  idm.time_headway_s = p.guard_idm_time_headway_s;
  idm.max_accel_mps2 = p.guard_idm_max_accel_mps2;
  idm.comfort_decel_mps2 = p.guard_idm_comfort_decel_mps2;
  idm.exponent = p.guard_idm_exponent;
  idm.max_decel_mps2 = p.emergency_decel_mps2;  // what the car can brake: beyond it, it collides
  const pdm::RowMatrix s_hist = pdm::IdmRollout(
      v_ego, Eigen::VectorXd::Constant(1, out.desired_speed_mps), Eigen::VectorXd::Zero(1), idm_obj,
      out.stop_ahead_m + front_m, front_m, kIdmDtS, num_steps, idm);

  // ---- path: from the ego's lateral offset back to the centerline (a pass: to its offset),
  // then along it
  const double return_m = ReturnLengthM(ego, p);
  const double path_len = std::max(RouteWindow::kStepM, window_len - ego_in_window);
  const double target0 = pass ? pass->At(window.s_ego) : 0.0;
  std::vector<WindowPoint> world;
  for (double d = 0.0; d <= path_len + 1e-9; d += RouteWindow::kStepM) {
    const WindowPoint c = At(window, ego_in_window + d);
    const double offset = ReturnOffsetM(lateral_offset_m - target0, d, return_m) +
                          (pass ? pass->At(window.s_ego + d) : 0.0);
    world.push_back({c.x - offset * std::sin(c.yaw), c.y + offset * std::cos(c.yaw), c.yaw});
  }
  std::vector<TimedPose> path;  // ego frame, from 1 m ahead (the origin is implicit)
  for (size_t j = 1; j < world.size(); ++j) {
    const size_t a = j - 1, b = std::min(j + 1, world.size() - 1);
    const double dx = world[b].x - world[a].x, dy = world[b].y - world[a].y;
    const double yaw = (dx == 0 && dy == 0) ? world[j].yaw : std::atan2(dy, dx);
    path.push_back(ToEgo(ego, world[j].x, world[j].y, yaw));
  }
  std::vector<double> dist;
  dist.reserve(times.size());
  for (size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    RequireFinite(t, "times");
    const auto step = std::clamp<Eigen::Index>(std::llround(std::max(0.0, t) / kIdmDtS), 0, n1 - 1);
    double d = std::max(0.0, s_hist(0, step));
    if (!max_distance_m.empty()) {
      RequireFinite(max_distance_m[k], "max_distance_m");
      d = std::max(std::min(d, max_distance_m[k]),
                   BrakingDistance(v_ego, p.emergency_decel_mps2, t));
    }
    dist.push_back(d);
  }
  for (size_t k = 1; k < dist.size(); ++k) dist[k] = std::max(dist[k], dist[k - 1]);
  out.poses = PosesAlongPath(path, dist, times);
  return out;
}

std::optional<ObjectAhead> FirstObjectAhead(const RouteWindow& window, const ObjectList& objects,
                                            const EgoState& ego, const PlannerParams& p,
                                            double range_m) {
  std::optional<ObjectAhead> best;
  if (window.x.size() < 2 || objects.objects.empty()) return best;
  const double max_dt = p.max_objects_age_ms * 1e-3;
  const double dt0 =
      std::clamp(static_cast<double>(ego.utime - objects.utime) * 1e-6, -max_dt, max_dt);
  pdm::Points2 pts(static_cast<Eigen::Index>(objects.objects.size()), 2);
  for (size_t i = 0; i < objects.objects.size(); ++i) {
    const ObjectState& o = objects.objects[i];
    pts(static_cast<Eigen::Index>(i), 0) = o.x + o.vx * dt0;
    pts(static_cast<Eigen::Index>(i), 1) = o.y + o.vy * dt0;
  }
  const pdm::Projection proj = pdm::ProjectPoints(pts, Polyline(window));
  const double window_len = RouteWindow::kStepM * static_cast<double>(window.x.size() - 1);
  const double nose_w = window.s_ego - window.s_first + p.ego_rear_axle_to_center_m +
                        0.5 * p.ego_length_m;  // the ego's nose, window arc length
  for (size_t i = 0; i < objects.objects.size(); ++i) {
    const ObjectState& o = objects.objects[i];
    const auto e = static_cast<Eigen::Index>(i);
    const double s_w = proj.s(e);
    if (!(s_w > 0.0 && s_w < window_len)) continue;  // the projection is an end: not this road
    const double tangent = At(window, s_w).yaw;
    const HalfExtent half = HalfExtentOn(o, tangent);
    const double half_along = half.along, half_across = half.across;
    if (!(std::fabs(proj.lateral(e)) < 0.5 * p.ego_width_m + half_across + p.guard_lead_margin_m)) {
      continue;
    }
    if (!(s_w + half_along > nose_w)) continue;  // not ahead of the nose
    const double gap = std::max(0.0, s_w - half_along - nose_w);
    if (!(gap <= range_m)) continue;
    if (!best || gap < best->gap_m) {
      best = ObjectAhead{o.id,
                         i,
                         window.s_first + s_w - half_along,
                         window.s_first + s_w + half_along,
                         o.vx * std::cos(tangent) + o.vy * std::sin(tangent),
                         gap};
    }
  }
  return best;
}

double LeftLaneAlong(const RouteLanes& lanes, double s_a, double s_b) {
  double covered = s_a, offset = kInf;
  for (const RouteLanePiece& piece : lanes.pieces) {
    if (piece.s1 <= covered) continue;
    if (piece.s0 > covered || !(piece.left_offset_m > 0)) return 0.0;  // a gap, or no lane
    offset = std::min(offset, piece.left_offset_m);
    covered = piece.s1;
    if (covered >= s_b) return offset;
  }
  return 0.0;
}

PassProfile MakePassProfile(const ObjectAhead& ahead, double s_ego, double offset_m,
                            int64_t route_id, const PlannerParams& p) {
  const double front_m = RearAxleToNoseM(p);
  const double rear_m = 0.5 * p.ego_length_m - p.ego_rear_axle_to_center_m;  // axle -> tail
  PassProfile out;
  out.route_id = route_id;
  out.object_id = ahead.id;
  out.offset_m = offset_m;
  out.a1 = ahead.s_rear - p.guard_pass_clearance_m - front_m;
  out.a0 = std::max(std::min(s_ego, out.a1 - 1.0), out.a1 - p.guard_pass_shift_m);
  out.b0 = std::max(out.a1, ahead.s_front + p.guard_pass_clearance_m + rear_m);
  out.b1 = out.b0 + p.guard_pass_shift_m;
  return out;
}

bool PassLaneFree(const RouteWindow& window, const ObjectList& objects, const EgoState& ego,
                  const PassProfile& pass, int64_t except_id, const PlannerParams& p,
                  double horizon_s) {
  if (window.x.size() < 2) return false;
  const double max_dt = p.max_objects_age_ms * 1e-3;
  const double dt0 =
      std::clamp(static_cast<double>(ego.utime - objects.utime) * 1e-6, -max_dt, max_dt);
  const double window_len = RouteWindow::kStepM * static_cast<double>(window.x.size() - 1);
  const double s_from = window.s_ego - p.guard_pass_clear_behind_m;
  const int steps = std::max(0, static_cast<int>(std::floor(horizon_s / 0.5 + 1e-9)));
  for (const ObjectState& o : objects.objects) {
    if (o.id == except_id) continue;
    pdm::Points2 pts(steps + 1, 2);
    for (int t = 0; t <= steps; ++t) {
      pts(t, 0) = o.x + o.vx * (dt0 + 0.5 * t);
      pts(t, 1) = o.y + o.vy * (dt0 + 0.5 * t);
    }
    const pdm::Projection proj = pdm::ProjectPoints(pts, Polyline(window));
    for (int t = 0; t <= steps; ++t) {
      const double s_w = proj.s(t);
      if (!(s_w > 0.0 && s_w < window_len)) continue;
      const double s = window.s_first + s_w;
      if (s < s_from || s > pass.b1) continue;
      const double tangent = At(window, s_w).yaw;
      // a car crossing the route behind the ego (at a junction it has passed) is not in the lane
      if (s < window.s_ego && std::fabs(std::cos(o.yaw - tangent)) < kCrossingCos) continue;
      const double half_across = HalfExtentOn(o, tangent).across;
      if (std::fabs(proj.lateral(t) - pass.offset_m) <
          0.5 * p.ego_width_m + half_across + p.guard_lead_margin_m) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace runtime
}  // namespace sng

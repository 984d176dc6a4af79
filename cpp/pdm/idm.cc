#include "pdm/idm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace sng::pdm {
namespace {

void Require(bool ok, const std::string& what, double value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << what << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

template <typename M>
void CheckShape(const M& m, const std::string& name, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) {
    std::ostringstream s;
    s << name << " must have shape (" << rows << ", " << cols << "), got (" << m.rows() << ", "
      << m.cols() << ")";
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

void ValidateIdmParams(const IdmParams& p) {
  Require(std::isfinite(p.min_gap_m) && p.min_gap_m >= 0.0, "IdmParams.min_gap_m", p.min_gap_m,
          "finite and >= 0");
  Require(std::isfinite(p.time_headway_s) && p.time_headway_s >= 0.0, "IdmParams.time_headway_s",
          p.time_headway_s, "finite and >= 0");
  Require(std::isfinite(p.max_accel_mps2) && p.max_accel_mps2 > 0.0, "IdmParams.max_accel_mps2",
          p.max_accel_mps2, "finite and > 0");
  Require(std::isfinite(p.comfort_decel_mps2) && p.comfort_decel_mps2 > 0.0,
          "IdmParams.comfort_decel_mps2", p.comfort_decel_mps2, "finite and > 0");
  Require(std::isfinite(p.exponent) && p.exponent > 0.0, "IdmParams.exponent", p.exponent,
          "finite and > 0");
  Require(p.max_decel_mps2 > 0.0, "IdmParams.max_decel_mps2", p.max_decel_mps2,
          "> 0 (+inf: no limit)");
}

double IdmAccel(double v, double v0, double gap, double dv, const IdmParams& p) {
  const double s_star =
      p.min_gap_m +
      std::max(0.0, v * p.time_headway_s +
                        v * dv / (2.0 * std::sqrt(p.max_accel_mps2 * p.comfort_decel_mps2)));
  const double free_road = 1.0 - std::pow(v / std::max(v0, 0.1), p.exponent);
  const double ratio = s_star / std::max(gap, 0.1);
  const double interact = std::isfinite(gap) ? ratio * ratio : 0.0;
  return p.max_accel_mps2 * (free_road - interact);
}

RowMatrix IdmRollout(double speed_mps, const Eigen::VectorXd& desired_speed_mps,
                     const Eigen::VectorXd& lateral_offsets_m, const IdmObjects& objects,
                     double stop_s, double front_m, double dt_s, int num_steps,
                     const IdmParams& params) {
  ValidateIdmParams(params);
  Require(std::isfinite(speed_mps), "speed_mps", speed_mps, "finite");
  Require(std::isfinite(dt_s) && dt_s > 0.0, "dt_s", dt_s, "finite and > 0");
  Require(std::isfinite(front_m), "front_m", front_m, "finite");
  Require(!std::isnan(stop_s), "stop_s", stop_s, "a number (+inf: no stop line)");
  Require(num_steps >= 0, "num_steps", num_steps, ">= 0");
  const Eigen::Index num_props = desired_speed_mps.size();
  for (Eigen::Index p = 0; p < num_props; ++p) {
    Require(std::isfinite(desired_speed_mps(p)), "desired_speed_mps[" + std::to_string(p) + "]",
            desired_speed_mps(p), "finite");
  }
  if (lateral_offsets_m.size() != num_props) {
    throw std::invalid_argument("lateral_offsets_m must have " + std::to_string(num_props) +
                                " entries like desired_speed_mps, got " +
                                std::to_string(lateral_offsets_m.size()));
  }
  const Eigen::Index num_obj = objects.rear_s.rows();
  const Eigen::Index n = num_steps + 1;
  if (num_obj > 0) {
    CheckShape(objects.rear_s, "objects.rear_s", num_obj, n);
    CheckShape(objects.front_s, "objects.front_s", num_obj, n);
    CheckShape(objects.speed, "objects.speed", num_obj, n);
    CheckShape(objects.lateral_m, "objects.lateral_m", num_obj, n);
    CheckShape(objects.half_width_m, "objects.half_width_m", num_obj, n);
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  RowMatrix s_hist = RowMatrix::Zero(num_props, n);
  for (Eigen::Index p = 0; p < num_props; ++p) {
    double s = 0.0, v = speed_mps;
    const double v0 = desired_speed_mps(p);
    const double offset = lateral_offsets_m(p);
    for (Eigen::Index t = 0; t + 1 < n; ++t) {
      double gap = kInf, dv = 0.0;
      const double nose = s + front_m;
      if (num_obj > 0) {
        Eigen::Index lead = 0;  // the first object of the smallest gap, as numpy's argmin
        for (Eigen::Index o = 0; o < num_obj; ++o) {
          const bool on_path =
              std::abs(objects.lateral_m(o, t) - offset) < objects.half_width_m(o, t);
          if (!on_path || !(objects.front_s(o, t) > nose)) continue;
          const double g = std::max(objects.rear_s(o, t) - nose, 0.0);
          if (g < gap) gap = g, lead = o;
        }
        if (std::isfinite(gap)) dv = v - objects.speed(lead, t);
      }
      const double line_gap = stop_s - nose;
      if (line_gap < gap) gap = line_gap, dv = v;
      const double a =
          std::max(std::max(IdmAccel(v, v0, gap, dv, params), -params.max_decel_mps2), -v / dt_s);
      s = s + v * dt_s + 0.5 * a * dt_s * dt_s;
      v = v + a * dt_s;
      s_hist(p, t + 1) = s;
    }
  }
  return s_hist;
}

}  // namespace sng::pdm

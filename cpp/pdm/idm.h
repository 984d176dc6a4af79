// The reference planner's longitudinal rollout: the Intelligent Driver Model along each proposal
// path, following the nearest lead object in the proposal's corridor or stopping at a stop line.
// The one implementation behind python/sng/eval/reference.py (ReferencePlanner.proposals).
#pragma once

#include <Eigen/Core>

#include <limits>

#include "pdm/tracker.h"

namespace sng::pdm {

struct IdmParams {
  double min_gap_m = 1.0;           // [m] IDM s0, >= 0
  double time_headway_s = 1.5;      // [s] IDM T, >= 0
  double max_accel_mps2 = 1.5;      // [m/s^2] IDM a, > 0
  double comfort_decel_mps2 = 3.0;  // [m/s^2] IDM b, > 0
  double exponent = 4.0;            // [-] IDM delta, > 0
  // [m/s^2] the rollout's deceleration limit, > 0 (+inf: none, as the PDM reference; the runtime
  // guard limits it to what the car can brake, cpp/runtime/guard.h)
  double max_decel_mps2 = std::numeric_limits<double>::infinity();
};

// Throws std::invalid_argument naming the field and its value when a parameter is out of range.
void ValidateIdmParams(const IdmParams& params);

// IDM acceleration [m/s^2] at speed v towards desired speed v0 (floored at 0.1 m/s), with a lead
// `gap` [m] ahead (infinite: free road) closing at dv = v - v_lead [m/s].
double IdmAccel(double v, double v0, double gap, double dv, const IdmParams& params);

// Objects along the centerline, per object and step (O, N), arc lengths from the ego's
// projection: rear and front [m] (-inf when absent), speed [m/s], signed lateral offset [m] from
// the centerline (inf when absent) and corridor half width [m] (an object is in proposal p's
// corridor when |lateral - offset_p| < half width).
struct IdmObjects {
  RowMatrix rear_s, front_s, speed, lateral_m, half_width_m;
};

// Arc length (P, N) of each proposal's rear axle from 0 at step 0, N = num_steps + 1, starting
// at speed_mps and aiming at desired_speed_mps(p) on the path offset by lateral_offsets_m(p).
// front_m: rear axle to nose [m]; stop_s: arc length of the nearest stop line (+inf: none). A
// lead is an object in the corridor whose front is beyond the nose; the nearest rear (gap floored
// at 0, first object among equals) wins, a nearer stop line replaces it. Never reverses.
// Throws std::invalid_argument on inconsistent shapes, non-finite speeds or dt_s <= 0.
RowMatrix IdmRollout(double speed_mps, const Eigen::VectorXd& desired_speed_mps,
                     const Eigen::VectorXd& lateral_offsets_m, const IdmObjects& objects,
                     double stop_s, double front_m, double dt_s, int num_steps,
                     const IdmParams& params);

}  // namespace sng::pdm

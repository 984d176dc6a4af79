#include "runtime/planner_params.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace sng {
namespace runtime {

namespace {

// One entry per field: how to read it from text and how to write it back.
struct Field {
  std::function<void(PlannerParams*, const std::string&, const std::string&)> set;
  std::function<std::string(const PlannerParams&)> get;
};

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

double ParseDouble(const std::string& key, const std::string& v) {
  size_t used = 0;
  double d = 0;
  try {
    d = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty()) {
    throw std::invalid_argument(key + ": expected a number, got '" + v + "'");
  }
  return d;
}

std::string FormatDouble(double d) {
  std::ostringstream os;
  os.precision(17);
  os << d;
  return os.str();
}

template <typename T>
Field Member(T PlannerParams::*member) {
  Field f;
  f.set = [member](PlannerParams* p, const std::string& key, const std::string& v) {
    if constexpr (std::is_same_v<T, std::string>) {
      p->*member = v;
    } else if constexpr (std::is_same_v<T, bool>) {
      if (v == "true" || v == "1") {
        p->*member = true;
      } else if (v == "false" || v == "0") {
        p->*member = false;
      } else {
        throw std::invalid_argument(key + ": expected true or false, got '" + v + "'");
      }
    } else if constexpr (std::is_same_v<T, int>) {
      const double d = ParseDouble(key, v);
      if (std::floor(d) != d || std::fabs(d) > 1e9) {
        throw std::invalid_argument(key + ": expected an integer, got '" + v + "'");
      }
      p->*member = static_cast<int>(d);
    } else {
      p->*member = ParseDouble(key, v);
    }
  };
  f.get = [member](const PlannerParams& p) -> std::string {
    if constexpr (std::is_same_v<T, std::string>) {
      return p.*member;
    } else if constexpr (std::is_same_v<T, bool>) {
      return p.*member ? "true" : "false";
    } else if constexpr (std::is_same_v<T, int>) {
      return std::to_string(p.*member);
    } else {
      return FormatDouble(p.*member);
    }
  };
  return f;
}

const std::vector<std::pair<std::string, Field>>& Fields() {
  static const std::vector<std::pair<std::string, Field>> fields = {
      {"lcm_url", Member(&PlannerParams::lcm_url)},
      {"lcm_recv_buf_bytes", Member(&PlannerParams::lcm_recv_buf_bytes)},
      {"lcm_queue_capacity", Member(&PlannerParams::lcm_queue_capacity)},
      {"channel_ego_state", Member(&PlannerParams::channel_ego_state)},
      {"channel_route", Member(&PlannerParams::channel_route)},
      {"channel_image", Member(&PlannerParams::channel_image)},
      {"channel_image_front_narrow", Member(&PlannerParams::channel_image_front_narrow)},
      {"channel_objects", Member(&PlannerParams::channel_objects)},
      {"channel_traffic_lights", Member(&PlannerParams::channel_traffic_lights)},
      {"channel_route_lanes", Member(&PlannerParams::channel_route_lanes)},
      {"channel_trajectory", Member(&PlannerParams::channel_trajectory)},
      {"channel_sng", Member(&PlannerParams::channel_sng)},
      {"channel_status", Member(&PlannerParams::channel_status)},
      {"rate_hz", Member(&PlannerParams::rate_hz)},
      {"trigger", Member(&PlannerParams::trigger)},
      {"max_ego_state_age_ms", Member(&PlannerParams::max_ego_state_age_ms)},
      {"max_route_age_ms", Member(&PlannerParams::max_route_age_ms)},
      {"max_image_age_ms", Member(&PlannerParams::max_image_age_ms)},
      {"max_objects_age_ms", Member(&PlannerParams::max_objects_age_ms)},
      {"require_objects", Member(&PlannerParams::require_objects)},
      {"max_traffic_lights_age_ms", Member(&PlannerParams::max_traffic_lights_age_ms)},
      {"model_path", Member(&PlannerParams::model_path)},
      {"num_threads", Member(&PlannerParams::num_threads)},
      {"model_optimize", Member(&PlannerParams::model_optimize)},
      {"explain_rate_hz", Member(&PlannerParams::explain_rate_hz)},
      {"explain_question", Member(&PlannerParams::explain_question)},
      {"explain_max_tokens", Member(&PlannerParams::explain_max_tokens)},
      {"channel_explanation", Member(&PlannerParams::channel_explanation)},
      {"off_route_threshold_m", Member(&PlannerParams::off_route_threshold_m)},
      {"ego_length_m", Member(&PlannerParams::ego_length_m)},
      {"ego_width_m", Member(&PlannerParams::ego_width_m)},
      {"ego_rear_axle_to_center_m", Member(&PlannerParams::ego_rear_axle_to_center_m)},
      {"collision_margin_m", Member(&PlannerParams::collision_margin_m)},
      {"collision_ignore_unavoidable", Member(&PlannerParams::collision_ignore_unavoidable)},
      {"ring_prediction", Member(&PlannerParams::ring_prediction)},
      {"ring_reach_m", Member(&PlannerParams::ring_reach_m)},
      {"ring_min_arc_m", Member(&PlannerParams::ring_min_arc_m)},
      {"ring_end_trim_m", Member(&PlannerParams::ring_end_trim_m)},
      {"ring_max_fit_residual_m", Member(&PlannerParams::ring_max_fit_residual_m)},
      {"ring_max_radius_m", Member(&PlannerParams::ring_max_radius_m)},
      {"ring_band_m", Member(&PlannerParams::ring_band_m)},
      {"ring_min_speed_mps", Member(&PlannerParams::ring_min_speed_mps)},
      {"ring_max_heading_rad", Member(&PlannerParams::ring_max_heading_rad)},
      {"max_route_points", Member(&PlannerParams::max_route_points)},
      {"max_route_maneuvers", Member(&PlannerParams::max_route_maneuvers)},
      {"max_objects", Member(&PlannerParams::max_objects)},
      {"max_traffic_lights", Member(&PlannerParams::max_traffic_lights)},
      {"max_route_lanes", Member(&PlannerParams::max_route_lanes)},
      {"max_image_bytes", Member(&PlannerParams::max_image_bytes)},
      {"max_image_pixels", Member(&PlannerParams::max_image_pixels)},
      {"max_abs_coordinate_m", Member(&PlannerParams::max_abs_coordinate_m)},
      {"max_abs_speed_mps", Member(&PlannerParams::max_abs_speed_mps)},
      {"max_abs_accel_mps2", Member(&PlannerParams::max_abs_accel_mps2)},
      {"max_abs_yaw_rate_radps", Member(&PlannerParams::max_abs_yaw_rate_radps)},
      {"max_object_size_m", Member(&PlannerParams::max_object_size_m)},
      {"smooth_model_plan", Member(&PlannerParams::smooth_model_plan)},
      {"smooth_max_deviation_m", Member(&PlannerParams::smooth_max_deviation_m)},
      {"comfortable_decel_mps2", Member(&PlannerParams::comfortable_decel_mps2)},
      {"emergency_decel_mps2", Member(&PlannerParams::emergency_decel_mps2)},
      {"guard_enabled", Member(&PlannerParams::guard_enabled)},
      {"guard_corridor_m", Member(&PlannerParams::guard_corridor_m)},
      {"guard_corridor_chords", Member(&PlannerParams::guard_corridor_chords)},
      {"guard_follow_model_speed", Member(&PlannerParams::guard_follow_model_speed)},
      {"guard_max_speed_mps", Member(&PlannerParams::guard_max_speed_mps)},
      {"guard_max_lateral_accel_mps2", Member(&PlannerParams::guard_max_lateral_accel_mps2)},
      {"guard_curve_decel_mps2", Member(&PlannerParams::guard_curve_decel_mps2)},
      {"guard_lead_margin_m", Member(&PlannerParams::guard_lead_margin_m)},
      {"guard_return_min_m", Member(&PlannerParams::guard_return_min_m)},
      {"guard_return_time_s", Member(&PlannerParams::guard_return_time_s)},
      {"guard_stop_margin_m", Member(&PlannerParams::guard_stop_margin_m)},
      {"guard_idm_min_gap_m", Member(&PlannerParams::guard_idm_min_gap_m)},
      {"guard_idm_time_headway_s", Member(&PlannerParams::guard_idm_time_headway_s)},
      {"guard_idm_max_accel_mps2", Member(&PlannerParams::guard_idm_max_accel_mps2)},
      {"guard_idm_comfort_decel_mps2", Member(&PlannerParams::guard_idm_comfort_decel_mps2)},
      {"guard_idm_exponent", Member(&PlannerParams::guard_idm_exponent)},
      {"guard_lights", Member(&PlannerParams::guard_lights)},
      {"guard_yellow_stop_decel_mps2", Member(&PlannerParams::guard_yellow_stop_decel_mps2)},
      {"guard_light_lateral_margin_m", Member(&PlannerParams::guard_light_lateral_margin_m)},
      {"guard_light_max_heading_rad", Member(&PlannerParams::guard_light_max_heading_rad)},
      {"guard_light_hold_ms", Member(&PlannerParams::guard_light_hold_ms)},
      {"guard_pass", Member(&PlannerParams::guard_pass)},
      {"guard_pass_wait_s", Member(&PlannerParams::guard_pass_wait_s)},
      {"guard_pass_max_speed_mps", Member(&PlannerParams::guard_pass_max_speed_mps)},
      {"guard_pass_hold_s", Member(&PlannerParams::guard_pass_hold_s)},
      {"guard_pass_range_m", Member(&PlannerParams::guard_pass_range_m)},
      {"guard_pass_shift_m", Member(&PlannerParams::guard_pass_shift_m)},
      {"guard_pass_standoff_m", Member(&PlannerParams::guard_pass_standoff_m)},
      {"guard_pass_clearance_m", Member(&PlannerParams::guard_pass_clearance_m)},
      {"guard_pass_clear_behind_m", Member(&PlannerParams::guard_pass_clear_behind_m)},
      {"guard_pass_speed_mps", Member(&PlannerParams::guard_pass_speed_mps)},
      {"guard_pass_queue_gap_m", Member(&PlannerParams::guard_pass_queue_gap_m)},
      {"guard_ring_unstick_s", Member(&PlannerParams::guard_ring_unstick_s)},
  };
  return fields;
}

void CheckRange(const std::string& name, double v, double lo, double hi, bool lo_open) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  if (!ok) {
    throw std::invalid_argument(name + ": expected " + (lo_open ? "(" : "[") + FormatDouble(lo) +
                                ", " + FormatDouble(hi) + "], got " + FormatDouble(v));
  }
}

void CheckChannel(const std::string& name, const std::string& v) {
  if (v.empty() || v.find_first_of(" \t") != std::string::npos) {
    throw std::invalid_argument(name + ": expected a non-empty channel name without spaces, got '" +
                                v + "'");
  }
}

}  // namespace

void ValidatePlannerParams(const PlannerParams& p) {
  CheckChannel("channel_ego_state", p.channel_ego_state);
  CheckChannel("channel_route", p.channel_route);
  CheckChannel("channel_image", p.channel_image);
  CheckChannel("channel_image_front_narrow", p.channel_image_front_narrow);
  CheckChannel("channel_objects", p.channel_objects);
  CheckChannel("channel_traffic_lights", p.channel_traffic_lights);
  CheckChannel("channel_route_lanes", p.channel_route_lanes);
  CheckChannel("channel_trajectory", p.channel_trajectory);
  CheckChannel("channel_sng", p.channel_sng);
  CheckChannel("channel_status", p.channel_status);
  CheckRange("lcm_recv_buf_bytes", p.lcm_recv_buf_bytes, 0, 1 << 30, false);
  CheckRange("lcm_queue_capacity", p.lcm_queue_capacity, 1, 1000, false);
  CheckRange("rate_hz", p.rate_hz, 0.0, 100.0, true);
  if (p.trigger != "timer" && p.trigger != "ego_state") {
    throw std::invalid_argument("trigger: expected 'timer' or 'ego_state', got '" + p.trigger +
                                "'");
  }
  CheckRange("max_ego_state_age_ms", p.max_ego_state_age_ms, 0.0, 1e7, true);
  CheckRange("max_route_age_ms", p.max_route_age_ms, 0.0, 1e10, false);
  CheckRange("max_image_age_ms", p.max_image_age_ms, 0.0, 1e7, true);
  CheckRange("max_objects_age_ms", p.max_objects_age_ms, 0.0, 1e7, true);
  CheckRange("max_traffic_lights_age_ms", p.max_traffic_lights_age_ms, 0.0, 1e7, true);
  if (p.model_path.empty()) throw std::invalid_argument("model_path: must not be empty");
  CheckRange("num_threads", p.num_threads, 1, 64, false);
  CheckRange("explain_rate_hz", p.explain_rate_hz, 0.0, 100.0, false);
  if (p.explain_question.empty()) {
    throw std::invalid_argument("explain_question: must not be empty");
  }
  CheckRange("explain_max_tokens", p.explain_max_tokens, 1, 4096, false);
  CheckChannel("channel_explanation", p.channel_explanation);
  CheckRange("off_route_threshold_m", p.off_route_threshold_m, 0.0, 1000.0, true);
  CheckRange("ego_length_m", p.ego_length_m, 0.0, 30.0, true);
  CheckRange("ego_width_m", p.ego_width_m, 0.0, 5.0, true);
  CheckRange("ego_rear_axle_to_center_m", p.ego_rear_axle_to_center_m, -15.0, 15.0, false);
  CheckRange("collision_margin_m", p.collision_margin_m, 0.0, 5.0, false);
  CheckRange("ring_reach_m", p.ring_reach_m, 0.0, 1000.0, true);
  CheckRange("ring_min_arc_m", p.ring_min_arc_m, 0.0, 1000.0, false);
  CheckRange("ring_end_trim_m", p.ring_end_trim_m, 0.0, 100.0, false);
  CheckRange("ring_max_fit_residual_m", p.ring_max_fit_residual_m, 0.0, 50.0, true);
  CheckRange("ring_max_radius_m", p.ring_max_radius_m, 0.0, 1000.0, true);
  CheckRange("ring_band_m", p.ring_band_m, 0.0, 20.0, true);
  CheckRange("ring_min_speed_mps", p.ring_min_speed_mps, 0.0, 70.0, false);
  CheckRange("ring_max_heading_rad", p.ring_max_heading_rad, 0.0, 1.5708, true);
  CheckRange("max_route_points", p.max_route_points, 2, 10'000'000, false);
  CheckRange("max_route_maneuvers", p.max_route_maneuvers, 0, 1'000'000, false);
  CheckRange("max_objects", p.max_objects, 0, 1'000'000, false);
  CheckRange("max_traffic_lights", p.max_traffic_lights, 0, 1'000'000, false);
  CheckRange("max_route_lanes", p.max_route_lanes, 0, 1'000'000, false);
  CheckRange("max_image_bytes", p.max_image_bytes, 1, 1 << 30, false);
  CheckRange("max_image_pixels", p.max_image_pixels, 1, 1 << 28, false);
  CheckRange("max_abs_coordinate_m", p.max_abs_coordinate_m, 0.0, 1e9, true);
  CheckRange("max_abs_speed_mps", p.max_abs_speed_mps, 0.0, 1000.0, true);
  CheckRange("max_abs_accel_mps2", p.max_abs_accel_mps2, 0.0, 1000.0, true);
  CheckRange("max_abs_yaw_rate_radps", p.max_abs_yaw_rate_radps, 0.0, 1000.0, true);
  CheckRange("max_object_size_m", p.max_object_size_m, 0.0, 1000.0, true);
  CheckRange("smooth_max_deviation_m", p.smooth_max_deviation_m, 0.0, 10.0, true);
  CheckRange("emergency_decel_mps2", p.emergency_decel_mps2, 0.0, 15.0, true);
  CheckRange("comfortable_decel_mps2", p.comfortable_decel_mps2, 0.0, p.emergency_decel_mps2, true);
  CheckRange("guard_corridor_m", p.guard_corridor_m, 0.0, 50.0, true);
  CheckRange("guard_max_speed_mps", p.guard_max_speed_mps, 0.0, 70.0, true);
  CheckRange("guard_max_lateral_accel_mps2", p.guard_max_lateral_accel_mps2, 0.0, 10.0, true);
  CheckRange("guard_curve_decel_mps2", p.guard_curve_decel_mps2, 0.0, 10.0, true);
  CheckRange("guard_lead_margin_m", p.guard_lead_margin_m, 0.0, 5.0, false);
  CheckRange("guard_return_min_m", p.guard_return_min_m, 0.0, 500.0, true);
  CheckRange("guard_return_time_s", p.guard_return_time_s, 0.0, 30.0, true);
  CheckRange("guard_stop_margin_m", p.guard_stop_margin_m, 0.0, 100.0, false);
  CheckRange("guard_idm_min_gap_m", p.guard_idm_min_gap_m, 0.0, 50.0, false);
  CheckRange("guard_idm_time_headway_s", p.guard_idm_time_headway_s, 0.0, 10.0, false);
  CheckRange("guard_idm_max_accel_mps2", p.guard_idm_max_accel_mps2, 0.0, 10.0, true);
  CheckRange("guard_idm_comfort_decel_mps2", p.guard_idm_comfort_decel_mps2, 0.0, 10.0, true);
  CheckRange("guard_idm_exponent", p.guard_idm_exponent, 0.0, 20.0, true);
  CheckRange("guard_yellow_stop_decel_mps2", p.guard_yellow_stop_decel_mps2, 0.0, 10.0, true);
  CheckRange("guard_light_lateral_margin_m", p.guard_light_lateral_margin_m, 0.0, 10.0, false);
  CheckRange("guard_light_max_heading_rad", p.guard_light_max_heading_rad, 0.0, M_PI, true);
  CheckRange("guard_light_hold_ms", p.guard_light_hold_ms, 0.0, 10000.0, false);
  CheckRange("guard_pass_wait_s", p.guard_pass_wait_s, 0.0, 600.0, false);
  CheckRange("guard_pass_max_speed_mps", p.guard_pass_max_speed_mps, 0.0, 5.0, true);
  CheckRange("guard_pass_hold_s", p.guard_pass_hold_s, 0.0, 60.0, false);
  CheckRange("guard_pass_range_m", p.guard_pass_range_m, 0.0, 200.0, true);
  CheckRange("guard_pass_shift_m", p.guard_pass_shift_m, 0.0, 200.0, true);
  CheckRange("guard_pass_standoff_m", p.guard_pass_standoff_m, 0.0, 100.0, false);
  CheckRange("guard_pass_clearance_m", p.guard_pass_clearance_m, 0.0, 50.0, false);
  CheckRange("guard_pass_clear_behind_m", p.guard_pass_clear_behind_m, 0.0, 500.0, false);
  CheckRange("guard_pass_speed_mps", p.guard_pass_speed_mps, 0.0, 70.0, true);
  CheckRange("guard_pass_queue_gap_m", p.guard_pass_queue_gap_m, 0.0, 500.0, false);
  CheckRange("guard_ring_unstick_s", p.guard_ring_unstick_s, 0.0, 600.0, false);
}

PlannerParams ParsePlannerParams(const std::string& text, const std::string& source,
                                 const PlannerParams& base) {
  PlannerParams p = base;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = Trim(line);
    if (line.empty()) continue;
    const std::string where = source + ":" + std::to_string(n);
    const size_t eq = line.find('=');
    if (eq == std::string::npos) {
      throw std::invalid_argument(where + ": expected 'key = value', got '" + line + "'");
    }
    const std::string key = Trim(line.substr(0, eq));
    const std::string value = Trim(line.substr(eq + 1));
    const auto& fields = Fields();
    auto it = fields.begin();
    while (it != fields.end() && it->first != key) ++it;
    if (it == fields.end()) throw std::invalid_argument(where + ": unknown key '" + key + "'");
    try {
      it->second.set(&p, key, value);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + ": " + e.what());
    }
  }
  try {
    ValidatePlannerParams(p);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
  return p;
}

PlannerParams LoadPlannerParams(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument("config file '" + path + "' cannot be read");
  std::stringstream ss;
  ss << f.rdbuf();
  return ParsePlannerParams(ss.str(), path);
}

std::string EffectiveLcmUrl(const PlannerParams& params) {
  std::string url = params.lcm_url;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env != nullptr && *env != '\0' ? env : "udpm://239.255.76.67:7667?ttl=0";
  }
  if (params.lcm_recv_buf_bytes <= 0 || url.rfind("udpm://", 0) != 0 ||
      url.find("recv_buf_size=") != std::string::npos) {
    return url;
  }
  return url + (url.find('?') == std::string::npos ? "?" : "&") +
         "recv_buf_size=" + std::to_string(params.lcm_recv_buf_bytes);
}

std::string FormatPlannerParams(const PlannerParams& params) {
  std::string out;
  for (const auto& [key, field] : Fields()) out += key + " = " + field.get(params) + "\n";
  return out;
}

}  // namespace runtime
}  // namespace sng

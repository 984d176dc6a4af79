#include "runtime/converters.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace sng {
namespace runtime {

namespace {

std::string Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return std::to_string(v);
}

void Finite(const std::string& field, double v) {
  if (!std::isfinite(v)) throw std::invalid_argument(field + ": not finite (" + Num(v) + ")");
}

void Count(const std::string& field, int32_t declared, size_t actual) {
  if (declared < 0 || static_cast<size_t>(declared) != actual) {
    throw std::invalid_argument(field + ": declared " + std::to_string(declared) + ", got " +
                                std::to_string(actual) + " elements");
  }
}

}  // namespace

EgoState EgoStateFromLcm(const ego_state_t& m) {
  const std::pair<const char*, double> fields[] = {
      {"x", m.x},   {"y", m.y},   {"yaw", m.yaw}, {"vx", m.vx},
      {"vy", m.vy}, {"ax", m.ax}, {"ay", m.ay},   {"yaw_rate", m.yaw_rate}};
  for (const auto& [name, v] : fields) Finite(std::string("ego_state.") + name, v);
  EgoState e;
  e.utime = m.utime;
  e.x = m.x;
  e.y = m.y;
  e.yaw = m.yaw;
  e.vx = m.vx;
  e.vy = m.vy;
  e.ax = m.ax;
  e.ay = m.ay;
  e.yaw_rate = m.yaw_rate;
  return e;
}

RouteInput RouteFromLcm(const route_t& m) {
  if (m.route_id == 0) throw std::invalid_argument("route.route_id: 0 means no route");
  Count("route.num_points (x)", m.num_points, m.x.size());
  Count("route.num_points (y)", m.num_points, m.y.size());
  Count("route.num_maneuvers", m.num_maneuvers, m.maneuvers.size());
  if (m.num_points < 2) {
    throw std::invalid_argument("route.num_points: need at least 2 points, got " +
                                std::to_string(m.num_points));
  }
  Finite("route.destination_s", m.destination_s);
  std::vector<Eigen::Vector2d> points;
  points.reserve(m.x.size());
  for (size_t i = 0; i < m.x.size(); ++i) {
    Finite("route.x[" + std::to_string(i) + "]", m.x[i]);
    Finite("route.y[" + std::to_string(i) + "]", m.y[i]);
    points.emplace_back(m.x[i], m.y[i]);
  }
  std::vector<Maneuver> maneuvers;
  for (size_t i = 0; i < m.maneuvers.size(); ++i) {
    const maneuver_t& mv = m.maneuvers[i];
    const std::string f = "route.maneuvers[" + std::to_string(i) + "]";
    Finite(f + ".s", mv.s);
    if (mv.action < maneuver_t::ACTION_UNKNOWN || mv.action > maneuver_t::ACTION_ENTER_ROUNDABOUT) {
      throw std::invalid_argument(f + ".action: unknown value " + std::to_string(mv.action));
    }
    if (mv.hint < maneuver_t::HINT_UNKNOWN || mv.hint > maneuver_t::HINT_ENTER_RAMP) {
      throw std::invalid_argument(f + ".hint: unknown value " + std::to_string(mv.hint));
    }
    maneuvers.push_back(Maneuver{mv.s, static_cast<Action>(mv.action), static_cast<Hint>(mv.hint),
                                 static_cast<int>(mv.roundabout_exit)});
  }
  RouteInput r;
  r.utime = m.utime;
  r.route_id = m.route_id;
  r.destination_s = m.destination_s;
  try {
    r.route = std::make_shared<const Route>(points, maneuvers);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("route: ") + e.what());
  }
  return r;
}

RawImage ImageFromLcm(const image_t& m) {
  Count("image.size", m.size, m.data.size());
  RawImage im;
  im.utime = m.utime;
  im.camera_name = m.camera_name;
  im.width = m.width;
  im.height = m.height;
  im.encoding = static_cast<ImageEncoding>(m.encoding);
  im.data = m.data;
  ValidateRawImage(im);
  return im;
}

ObjectList ObjectsFromLcm(const object_list_t& m) {
  Count("objects.num_objects", m.num_objects, m.objects.size());
  ObjectList list;
  list.utime = m.utime;
  list.objects.reserve(m.objects.size());
  for (size_t i = 0; i < m.objects.size(); ++i) {
    const object_t& o = m.objects[i];
    const std::string f = "objects[" + std::to_string(i) + "].";
    const std::pair<const char*, double> fields[] = {
        {"x", o.x},         {"y", o.y},           {"yaw", o.yaw}, {"length", o.length},
        {"width", o.width}, {"height", o.height}, {"vx", o.vx},   {"vy", o.vy}};
    for (const auto& [name, v] : fields) Finite(f + name, v);
    if (!(o.length > 0) || !(o.width > 0)) {
      throw std::invalid_argument(f + "length/width: must be > 0, got " + Num(o.length) + " x " +
                                  Num(o.width));
    }
    ObjectState s;
    s.id = o.id;
    s.object_class = o.object_class;
    s.x = o.x;
    s.y = o.y;
    s.yaw = o.yaw;
    s.length = o.length;
    s.width = o.width;
    s.height = o.height;
    s.vx = o.vx;
    s.vy = o.vy;
    list.objects.push_back(s);
  }
  return list;
}

trajectory_t TrajectoryToLcm(const PlannerOutput& out) {
  trajectory_t m;
  m.utime = out.utime;
  m.ego_state_utime = out.ego_state_utime;
  m.route_utime = out.route_utime;
  m.image_utime = out.image_utime;
  m.objects_utime = out.objects_utime;
  m.valid = out.valid ? 1 : 0;
  m.status = static_cast<int32_t>(out.status);
  m.reason = out.reason;
  m.origin_x = out.origin_x;
  m.origin_y = out.origin_y;
  m.origin_yaw = out.origin_yaw;
  m.num_poses = static_cast<int32_t>(out.poses.size());
  for (const TimedPose& p : out.poses) {
    m.x.push_back(p.x);
    m.y.push_back(p.y);
    m.yaw.push_back(p.yaw);
    m.t.push_back(p.t);
  }
  return m;
}

sng_t SngToLcm(const PlannerOutput& out) {
  sng_t m{};
  m.utime = out.utime;
  m.ego_state_utime = out.ego_state_utime;
  m.route_utime = out.route_utime;
  m.valid = out.sng_valid ? 1 : 0;
  m.command = sng_t::COMMAND_UNKNOWN;
  m.num_points = 0;
  if (!out.sng_valid) return m;
  const Sng& s = out.sng;
  m.route_s = s.localization.s;
  m.lateral_offset = s.localization.lateral_offset;
  m.heading_error = s.localization.heading_error;
  m.off_route = s.localization.off_route ? 1 : 0;
  m.spacing = s.path.spacing_m;
  m.num_points = static_cast<int32_t>(s.path.points.size());
  for (size_t i = 0; i < s.path.points.size(); ++i) {
    m.x.push_back(s.path.points[i].x());
    m.y.push_back(s.path.points[i].y());
    m.mask.push_back(i < s.path.mask.size() ? static_cast<int8_t>(s.path.mask[i]) : 0);
  }
  m.current_action = static_cast<int8_t>(s.tbt.current_action);
  m.current_distance = s.tbt.distance_m;
  m.current_time = s.tbt.time_s;
  m.next_action = static_cast<int8_t>(s.tbt.next_action);
  m.hint = static_cast<int8_t>(s.tbt.hint);
  m.roundabout_exit = static_cast<int8_t>(s.tbt.exit_number);
  m.text = s.text;
  m.command = static_cast<int8_t>(s.command);
  return m;
}

planner_status_t StatusToLcm(const PlannerOutput& out, const PlannerCounters& counters,
                             int64_t end_utime, double cycle_ms) {
  planner_status_t m;
  m.utime = end_utime;
  m.cycle = counters.cycle;
  if (out.status == PlanStatus::kOk) {
    m.health = planner_status_t::HEALTH_OK;
  } else if (out.status == PlanStatus::kFallbackBrake) {
    m.health = planner_status_t::HEALTH_DEGRADED;
  } else {
    m.health = planner_status_t::HEALTH_ERROR;
  }
  m.last_status = static_cast<int32_t>(out.status);
  m.message = out.reason;
  m.ego_state_age_ms = out.ego_state_age_ms;
  m.route_age_ms = out.route_age_ms;
  m.image_age_ms = out.image_age_ms;
  m.objects_age_ms = out.objects_age_ms;
  m.num_stages = static_cast<int32_t>(out.stages.size());
  for (const StageTime& st : out.stages) {
    m.stage_names.push_back(st.name);
    m.stage_ms.push_back(st.ms);
  }
  m.cycle_ms = cycle_ms;
  m.num_invalid = counters.num_invalid;
  m.num_fallback = counters.num_fallback;
  return m;
}

}  // namespace runtime
}  // namespace sng

#include "runtime/converters.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace sng {
namespace runtime {

namespace {

std::string Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

void Finite(const std::string& field, double v) {
  if (!std::isfinite(v)) throw std::invalid_argument(field + ": not finite (" + Num(v) + ")");
}

// Finite and |v| <= limit; `key` is the PlannerParams key of the limit, `unit` its unit.
void Bounded(const std::string& field, double v, double limit, const char* key, const char* unit) {
  Finite(field, v);
  if (std::fabs(v) > limit) {
    throw std::invalid_argument(field + ": " + Num(v) + " " + unit + " outside [-" + Num(limit) +
                                ", " + Num(limit) + "] (" + key + ")");
  }
}

// The same without building the field name unless it fails (route points: up to 10^7 of them).
template <typename Name>
void BoundedLazy(Name name, double v, double limit, const char* key, const char* unit) {
  if (!std::isfinite(v) || std::fabs(v) > limit) Bounded(name(), v, limit, key, unit);
}

void Count(const std::string& field, int32_t declared, size_t actual, int64_t limit,
           const char* key) {
  if (declared < 0 || static_cast<size_t>(declared) != actual) {
    throw std::invalid_argument(field + ": declared " + std::to_string(declared) + ", got " +
                                std::to_string(actual) + " elements");
  }
  if (declared > limit) {
    throw std::invalid_argument(field + ": " + std::to_string(declared) + " exceeds " + key + " " +
                                std::to_string(limit));
  }
}

uint32_t BigEndian(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

std::pair<int, int> JpegSize(const std::vector<uint8_t>& d) {
  const size_t n = d.size();
  if (n < 4 || d[0] != 0xFF || d[1] != 0xD8) {
    throw std::invalid_argument("image.data: not a JPEG file (no start-of-image marker)");
  }
  size_t pos = 2;
  while (pos < n) {
    if (d[pos] != 0xFF) {
      throw std::invalid_argument("image.data: JPEG marker expected at byte " +
                                  std::to_string(pos));
    }
    while (pos < n && d[pos] == 0xFF) ++pos;  // fill bytes
    if (pos >= n) break;
    const uint8_t marker = d[pos++];
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no length field
    if (marker == 0xD9 || marker == 0xDA) break;  // end of image / start of scan before a frame
    if (pos + 2 > n) break;
    const size_t len = BigEndian(&d[pos], 2);
    if (len < 2 || pos + len > n) break;
    const bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (len < 7) break;
      return {static_cast<int>(BigEndian(&d[pos + 5], 2)),
              static_cast<int>(BigEndian(&d[pos + 3], 2))};
    }
    pos += len;
  }
  throw std::invalid_argument("image.data: JPEG without a frame header (" + std::to_string(n) +
                              " bytes)");
}

std::pair<int, int> PngSize(const std::vector<uint8_t>& d) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (d.size() < 24 || !std::equal(kSignature, kSignature + 8, d.begin()) ||
      !std::equal(d.begin() + 12, d.begin() + 16, "IHDR")) {
    throw std::invalid_argument("image.data: not a PNG file (no signature and IHDR chunk)");
  }
  const uint32_t w = BigEndian(&d[16], 4), h = BigEndian(&d[20], 4);
  // PNG allows up to 2^31 - 1; anything above int range is out of every limit anyway.
  return {static_cast<int>(std::min<uint32_t>(w, 0x7fffffff)),
          static_cast<int>(std::min<uint32_t>(h, 0x7fffffff))};
}

void CheckImage(const RawImage& im, const PlannerParams& limits) {
  const int64_t pixels = int64_t{im.width} * int64_t{im.height};
  if (im.width > 0 && im.height > 0 && pixels > limits.max_image_pixels) {
    throw std::invalid_argument("image.width/height: " + std::to_string(im.width) + "x" +
                                std::to_string(im.height) + " = " + std::to_string(pixels) +
                                " px exceeds max_image_pixels " +
                                std::to_string(limits.max_image_pixels));
  }
  ValidateRawImage(im);
  if (im.encoding == ImageEncoding::kJpeg || im.encoding == ImageEncoding::kPng) {
    const auto [w, h] = CompressedImageSize(im.encoding, im.data);
    if (w != im.width || h != im.height) {
      throw std::invalid_argument(std::string("image.width/height: declared ") +
                                  std::to_string(im.width) + "x" + std::to_string(im.height) +
                                  ", the " +
                                  (im.encoding == ImageEncoding::kJpeg ? "JPEG" : "PNG") +
                                  " header says " + std::to_string(w) + "x" + std::to_string(h));
    }
  }
}

RawImage ImageHeader(const image_t& m, const PlannerParams& limits) {
  Count("image.size", m.size, m.data.size(), limits.max_image_bytes, "max_image_bytes");
  RawImage im;
  im.utime = m.utime;
  im.camera_name = m.camera_name;
  im.width = m.width;
  im.height = m.height;
  im.encoding = static_cast<ImageEncoding>(m.encoding);
  return im;
}

}  // namespace

std::pair<int, int> CompressedImageSize(ImageEncoding encoding, const std::vector<uint8_t>& data) {
  if (encoding == ImageEncoding::kJpeg) return JpegSize(data);
  if (encoding == ImageEncoding::kPng) return PngSize(data);
  throw std::invalid_argument("image.encoding: " + std::to_string(static_cast<int>(encoding)) +
                              " is not a compressed encoding");
}

EgoState EgoStateFromLcm(const ego_state_t& m, const PlannerParams& limits) {
  Finite("ego_state.yaw", m.yaw);
  const double pos = limits.max_abs_coordinate_m, v = limits.max_abs_speed_mps;
  const double a = limits.max_abs_accel_mps2;
  Bounded("ego_state.x", m.x, pos, "max_abs_coordinate_m", "m");
  Bounded("ego_state.y", m.y, pos, "max_abs_coordinate_m", "m");
  Bounded("ego_state.vx", m.vx, v, "max_abs_speed_mps", "m/s");
  Bounded("ego_state.vy", m.vy, v, "max_abs_speed_mps", "m/s");
  Bounded("ego_state.ax", m.ax, a, "max_abs_accel_mps2", "m/s^2");
  Bounded("ego_state.ay", m.ay, a, "max_abs_accel_mps2", "m/s^2");
  Bounded("ego_state.yaw_rate", m.yaw_rate, limits.max_abs_yaw_rate_radps, "max_abs_yaw_rate_radps",
          "rad/s");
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

RouteInput RouteFromLcm(const route_t& m, const PlannerParams& limits) {
  if (m.route_id == 0) throw std::invalid_argument("route.route_id: 0 means no route");
  Count("route.num_points (x)", m.num_points, m.x.size(), limits.max_route_points,
        "max_route_points");
  Count("route.num_points (y)", m.num_points, m.y.size(), limits.max_route_points,
        "max_route_points");
  Count("route.num_maneuvers", m.num_maneuvers, m.maneuvers.size(), limits.max_route_maneuvers,
        "max_route_maneuvers");
  if (m.num_points < 2) {
    throw std::invalid_argument("route.num_points: need at least 2 points, got " +
                                std::to_string(m.num_points));
  }
  const double pos = limits.max_abs_coordinate_m;
  Bounded("route.destination_s", m.destination_s, pos, "max_abs_coordinate_m", "m");
  std::vector<Eigen::Vector2d> points;
  points.reserve(m.x.size());
  for (size_t i = 0; i < m.x.size(); ++i) {
    BoundedLazy([i] { return "route.x[" + std::to_string(i) + "]"; }, m.x[i], pos,
                "max_abs_coordinate_m", "m");
    BoundedLazy([i] { return "route.y[" + std::to_string(i) + "]"; }, m.y[i], pos,
                "max_abs_coordinate_m", "m");
    points.emplace_back(m.x[i], m.y[i]);
  }
  std::vector<Maneuver> maneuvers;
  maneuvers.reserve(m.maneuvers.size());
  for (size_t i = 0; i < m.maneuvers.size(); ++i) {
    const maneuver_t& mv = m.maneuvers[i];
    const std::string f = "route.maneuvers[" + std::to_string(i) + "]";
    Bounded(f + ".s", mv.s, pos, "max_abs_coordinate_m", "m");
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

RawImage ImageFromLcm(const image_t& m, const PlannerParams& limits) {
  RawImage im = ImageHeader(m, limits);
  im.data = m.data;
  CheckImage(im, limits);
  return im;
}

RawImage ImageFromLcm(image_t&& m, const PlannerParams& limits) {
  RawImage im = ImageHeader(m, limits);
  im.data = std::move(m.data);
  CheckImage(im, limits);
  return im;
}

ObjectList ObjectsFromLcm(const object_list_t& m, const PlannerParams& limits) {
  Count("objects.num_objects", m.num_objects, m.objects.size(), limits.max_objects, "max_objects");
  ObjectList list;
  list.utime = m.utime;
  list.objects.reserve(m.objects.size());
  const double pos = limits.max_abs_coordinate_m, v = limits.max_abs_speed_mps;
  const double size = limits.max_object_size_m;
  for (size_t i = 0; i < m.objects.size(); ++i) {
    const object_t& o = m.objects[i];
    const std::string f = "objects[" + std::to_string(i) + "].";
    Bounded(f + "x", o.x, pos, "max_abs_coordinate_m", "m");
    Bounded(f + "y", o.y, pos, "max_abs_coordinate_m", "m");
    Finite(f + "yaw", o.yaw);
    Bounded(f + "length", o.length, size, "max_object_size_m", "m");
    Bounded(f + "width", o.width, size, "max_object_size_m", "m");
    Bounded(f + "height", o.height, size, "max_object_size_m", "m");
    Bounded(f + "vx", o.vx, v, "max_abs_speed_mps", "m/s");
    Bounded(f + "vy", o.vy, v, "max_abs_speed_mps", "m/s");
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

TrafficLightList TrafficLightsFromLcm(const traffic_light_list_t& m, const PlannerParams& limits) {
  Count("traffic_lights.num_lights", m.num_lights, m.lights.size(), limits.max_traffic_lights,
        "max_traffic_lights");
  TrafficLightList list;
  list.utime = m.utime;
  list.lights.reserve(m.lights.size());
  const double pos = limits.max_abs_coordinate_m;
  for (size_t i = 0; i < m.lights.size(); ++i) {
    const traffic_light_t& l = m.lights[i];
    const std::string f = "traffic_lights[" + std::to_string(i) + "].";
    if (l.state < traffic_light_t::STATE_UNKNOWN || l.state > traffic_light_t::STATE_GREEN) {
      throw std::invalid_argument(f + "state: unknown value " + std::to_string(l.state));
    }
    Bounded(f + "x", l.x, pos, "max_abs_coordinate_m", "m");
    Bounded(f + "y", l.y, pos, "max_abs_coordinate_m", "m");
    Finite(f + "yaw", l.yaw);
    Bounded(f + "width", l.width, limits.max_object_size_m, "max_object_size_m", "m");
    if (!(l.width > 0)) throw std::invalid_argument(f + "width: must be > 0, got " + Num(l.width));
    list.lights.push_back(
        TrafficLight{l.id, static_cast<LightState>(l.state), l.x, l.y, l.yaw, l.width});
  }
  return list;
}

RouteLanes RouteLanesFromLcm(const route_lanes_t& m, const PlannerParams& limits) {
  for (const auto& [name, size] : {std::pair{"route_lanes.s0", m.s0.size()},
                                   {"route_lanes.s1", m.s1.size()},
                                   {"route_lanes.left_offset_m", m.left_offset_m.size()},
                                   {"route_lanes.right_offset_m", m.right_offset_m.size()}}) {
    Count(std::string(name) + " (num_pieces)", m.num_pieces, size, limits.max_route_lanes,
          "max_route_lanes");
  }
  RouteLanes lanes;
  lanes.utime = m.utime;
  lanes.route_id = m.route_id;
  lanes.pieces.reserve(m.s0.size());
  const double pos = limits.max_abs_coordinate_m;
  for (size_t i = 0; i < m.s0.size(); ++i) {
    const std::string f = "route_lanes[" + std::to_string(i) + "].";
    Bounded(f + "s0", m.s0[i], pos, "max_abs_coordinate_m", "m");
    Bounded(f + "s1", m.s1[i], pos, "max_abs_coordinate_m", "m");
    Bounded(f + "left_offset_m", m.left_offset_m[i], limits.max_object_size_m, "max_object_size_m",
            "m");
    Bounded(f + "right_offset_m", m.right_offset_m[i], limits.max_object_size_m,
            "max_object_size_m", "m");
    if (!(m.s0[i] >= 0 && m.s1[i] > m.s0[i])) {
      throw std::invalid_argument(f + "s0, s1: need 0 <= s0 < s1, got " + Num(m.s0[i]) + ", " +
                                  Num(m.s1[i]));
    }
    if (i > 0 && m.s0[i] < m.s1[i - 1]) {
      throw std::invalid_argument(f + "s0: " + Num(m.s0[i]) + " overlaps the piece before (s1 " +
                                  Num(m.s1[i - 1]) + ")");
    }
    if (m.left_offset_m[i] < 0) {
      throw std::invalid_argument(f + "left_offset_m: must be >= 0 (left positive), got " +
                                  Num(m.left_offset_m[i]));
    }
    if (m.right_offset_m[i] > 0) {
      throw std::invalid_argument(f + "right_offset_m: must be <= 0 (left positive), got " +
                                  Num(m.right_offset_m[i]));
    }
    lanes.pieces.push_back({m.s0[i], m.s1[i], m.left_offset_m[i], m.right_offset_m[i]});
  }
  return lanes;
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

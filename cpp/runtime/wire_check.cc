#include "runtime/wire_check.h"

#include <utility>

#include "sng/ego_state_t.hpp"
#include "sng/image_t.hpp"
#include "sng/object_list_t.hpp"
#include "sng/planner_status_t.hpp"
#include "sng/route_lanes_t.hpp"
#include "sng/route_t.hpp"
#include "sng/sng_t.hpp"
#include "sng/traffic_light_list_t.hpp"
#include "sng/trajectory_t.hpp"

namespace sng {
namespace runtime {

namespace {

// [bytes] encoded sizes of the fixed-size parts (lcm_types/*.lcm)
constexpr size_t kFingerprint = 8;
constexpr size_t kEgoStateBody = 8 + 8 * 8;      // utime, 8 doubles
constexpr size_t kRouteHeader = 8 + 8 + 8;       // utime, route_id, destination_s
constexpr size_t kRoutePoint = 8 + 8;            // x[i], y[i] (two arrays, same count)
constexpr size_t kManeuver = 8 + 1 + 1 + 1;      // s, action, hint, roundabout_exit
constexpr size_t kObject = 8 + 1 + 8 * 8;        // id, object_class, 8 doubles
constexpr size_t kTrafficLight = 8 + 1 + 4 * 8;  // id, state, x, y, yaw, width
constexpr size_t kRouteLanesHeader = 8 + 8;      // utime, route_id
constexpr size_t kRouteLanePiece = 4 * 8;        // s0, s1, left_offset_m, right_offset_m [i]
constexpr size_t kImageDims = 4 + 4 + 1;         // width, height, encoding

int64_t BigEndian64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return static_cast<int64_t>(v);
}

int32_t BigEndian32(const uint8_t* p) {
  const uint32_t v =
      (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
  return static_cast<int32_t>(v);
}

// The project type whose fingerprint this is, for "this is sng.image_t" in the error.
const char* KnownType(int64_t fingerprint) {
  const std::pair<int64_t, const char*> known[] = {
      {ego_state_t::getHash(), "sng.ego_state_t"},
      {route_t::getHash(), "sng.route_t"},
      {image_t::getHash(), "sng.image_t"},
      {object_list_t::getHash(), "sng.object_list_t"},
      {trajectory_t::getHash(), "sng.trajectory_t"},
      {sng_t::getHash(), "sng.sng_t"},
      {planner_status_t::getHash(), "sng.planner_status_t"},
      {traffic_light_list_t::getHash(), "sng.traffic_light_list_t"},
      {route_lanes_t::getHash(), "sng.route_lanes_t"},
  };
  for (const auto& [hash, name] : known) {
    if (hash == fingerprint) return name;
  }
  return nullptr;
}

std::string Hex(int64_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s = "0x";
  for (int shift = 60; shift >= 0; shift -= 4) {
    s.push_back(digits[(static_cast<uint64_t>(v) >> shift) & 0xf]);
  }
  return s;
}

// A cursor over the bytes; the first failure is kept in error() and every later call fails.
class Walk {
 public:
  Walk(const void* data, size_t size, const char* type)
      : p_(static_cast<const uint8_t*>(data)), size_(size), type_(type) {}

  bool Fingerprint(int64_t want) {
    if (!Need(kFingerprint, "fingerprint")) return false;
    const int64_t got = BigEndian64(p_);
    pos_ = kFingerprint;
    if (got == want) return true;
    const char* other = KnownType(got);
    return Fail(std::string("fingerprint ") + Hex(got) + " is not sng." + type_ + "'s (" +
                Hex(want) + ")" + (other ? std::string(": this is ") + other : std::string()));
  }

  bool Skip(size_t n, const std::string& field) {
    if (!Need(n, field)) return false;
    pos_ += n;
    return true;
  }

  // An int32 count in [0, limit] whose `element_bytes` x count bytes follow.
  bool Count(const std::string& field, const char* limit_name, int64_t limit, size_t element_bytes,
             int32_t* count) {
    if (!Need(4, field)) return false;
    const int32_t n = BigEndian32(p_ + pos_);
    pos_ += 4;
    if (n < 0) return Fail(Name(field) + ": negative count " + std::to_string(n));
    if (n > limit) {
      return Fail(Name(field) + ": " + std::to_string(n) + " exceeds " + limit_name + " " +
                  std::to_string(limit));
    }
    *count = n;
    const size_t want = static_cast<size_t>(n) * element_bytes;
    if (want > size_ - pos_) {
      return Fail("truncated at " + Name(field) + ": declares " + std::to_string(n) +
                  " elements (" + std::to_string(want) + " bytes), only " +
                  std::to_string(size_ - pos_) + " bytes left");
    }
    return true;
  }

  bool Int32(const std::string& field, int32_t* v) {
    if (!Need(4, field)) return false;
    *v = BigEndian32(p_ + pos_);
    pos_ += 4;
    return true;
  }

  // LCM string: int32 length including the NUL, the bytes, the NUL.
  bool String(const std::string& field) {
    int32_t len = 0;
    if (!Int32(field + " length", &len)) return false;
    if (len < 1) {
      return Fail(Name(field) + ": string length " + std::to_string(len) + " (must be >= 1)");
    }
    if (!Need(static_cast<size_t>(len), field)) return false;
    if (p_[pos_ + static_cast<size_t>(len) - 1] != 0) {
      return Fail(Name(field) + ": string of " + std::to_string(len) +
                  " bytes does not end in NUL");
    }
    pos_ += static_cast<size_t>(len);
    return true;
  }

  // Every byte used: a message longer than its fields means a count does not match its array.
  bool End() {
    if (pos_ == size_) return true;
    return Fail(std::to_string(size_ - pos_) + " trailing bytes after the last field (" +
                std::to_string(size_) + " bytes, fields end at " + std::to_string(pos_) +
                "): a declared count does not match the encoded data");
  }

  std::string error() const { return error_; }

 private:
  bool Need(size_t n, const std::string& field) {
    if (!error_.empty()) return false;
    if (n <= size_ - pos_) return true;
    return Fail("truncated at " + Name(field) + ": needs " + std::to_string(n) + " bytes, " +
                std::to_string(size_ - pos_) + " left of " + std::to_string(size_));
  }
  std::string Name(const std::string& field) const { return std::string(type_) + "." + field; }
  bool Fail(const std::string& what) {
    if (error_.empty()) error_ = what;
    return false;
  }

  const uint8_t* p_;
  size_t size_;
  const char* type_;
  size_t pos_ = 0;
  std::string error_;
};

}  // namespace

std::string CheckEgoStateWire(const void* data, size_t size) {
  Walk w(data, size, "ego_state_t");
  if (w.Fingerprint(ego_state_t::getHash()) && w.Skip(kEgoStateBody, "utime..yaw_rate")) w.End();
  return w.error();
}

std::string CheckRouteWire(const void* data, size_t size, const PlannerParams& limits) {
  Walk w(data, size, "route_t");
  int32_t points = 0, maneuvers = 0;
  if (w.Fingerprint(route_t::getHash()) && w.Skip(kRouteHeader, "utime..destination_s") &&
      w.Count("num_points", "max_route_points", limits.max_route_points, kRoutePoint, &points) &&
      w.Skip(static_cast<size_t>(points) * kRoutePoint, "x, y") &&
      w.Count("num_maneuvers", "max_route_maneuvers", limits.max_route_maneuvers, kManeuver,
              &maneuvers) &&
      w.Skip(static_cast<size_t>(maneuvers) * kManeuver, "maneuvers")) {
    w.End();
  }
  return w.error();
}

std::string CheckImageWire(const void* data, size_t size, const PlannerParams& limits) {
  Walk w(data, size, "image_t");
  int32_t bytes = 0;
  if (w.Fingerprint(image_t::getHash()) && w.Skip(8, "utime") && w.String("camera_name") &&
      w.Skip(kImageDims, "width, height, encoding") &&
      w.Count("size", "max_image_bytes", limits.max_image_bytes, 1, &bytes) &&
      w.Skip(static_cast<size_t>(bytes), "data")) {
    w.End();
  }
  return w.error();
}

std::string CheckObjectListWire(const void* data, size_t size, const PlannerParams& limits) {
  Walk w(data, size, "object_list_t");
  int32_t n = 0;
  if (w.Fingerprint(object_list_t::getHash()) && w.Skip(8, "utime") &&
      w.Count("num_objects", "max_objects", limits.max_objects, kObject, &n) &&
      w.Skip(static_cast<size_t>(n) * kObject, "objects")) {
    w.End();
  }
  return w.error();
}

std::string CheckTrafficLightListWire(const void* data, size_t size, const PlannerParams& limits) {
  Walk w(data, size, "traffic_light_list_t");
  int32_t n = 0;
  if (w.Fingerprint(traffic_light_list_t::getHash()) && w.Skip(8, "utime") &&
      w.Count("num_lights", "max_traffic_lights", limits.max_traffic_lights, kTrafficLight, &n) &&
      w.Skip(static_cast<size_t>(n) * kTrafficLight, "lights")) {
    w.End();
  }
  return w.error();
}

std::string CheckRouteLanesWire(const void* data, size_t size, const PlannerParams& limits) {
  Walk w(data, size, "route_lanes_t");
  int32_t n = 0;
  if (w.Fingerprint(route_lanes_t::getHash()) && w.Skip(kRouteLanesHeader, "utime, route_id") &&
      w.Count("num_pieces", "max_route_lanes", limits.max_route_lanes, kRouteLanePiece, &n) &&
      w.Skip(static_cast<size_t>(n) * kRouteLanePiece, "s0, s1, left_offset_m, right_offset_m")) {
    w.End();
  }
  return w.error();
}

RouteIds PeekRouteIds(const void* data) {
  const auto* p = static_cast<const uint8_t*>(data);
  return RouteIds{BigEndian64(p + kFingerprint), BigEndian64(p + kFingerprint + 8)};
}

}  // namespace runtime
}  // namespace sng

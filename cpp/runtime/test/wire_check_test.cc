#include "runtime/wire_check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "runtime/synthetic_scene.h"
#include "sng/route_lanes_t.hpp"
#include "sng/traffic_light_list_t.hpp"

namespace sng {
namespace runtime {
namespace {

template <typename Msg>
std::vector<uint8_t> Encode(const Msg& m) {
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

void PutInt32(std::vector<uint8_t>* buf, size_t offset, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) (*buf)[offset + static_cast<size_t>(i)] = (u >> (24 - 8 * i)) & 0xff;
}

void ExpectError(const std::string& error, const std::string& want) {
  EXPECT_NE(error.find(want), std::string::npos)
      << "error: '" << error << "', want '" << want << "'";
}

route_t Route(int points, int maneuvers) {
  route_t r = MakeSyntheticScene(1).route;
  r.num_points = points;
  r.x.assign(static_cast<size_t>(points), 1.0);
  r.y.assign(static_cast<size_t>(points), 2.0);
  r.num_maneuvers = maneuvers;
  r.maneuvers.assign(static_cast<size_t>(maneuvers), r.maneuvers[0]);
  return r;
}

object_list_t Objects(int n) {
  object_list_t l = MakeSyntheticScene(1, 64, 32, 1).objects;
  l.objects.assign(static_cast<size_t>(n), l.objects[0]);
  l.num_objects = n;
  return l;
}

// [bytes] offsets in the encoding (after the 8-byte fingerprint), from lcm_types/*.lcm
constexpr size_t kRouteNumPoints = 8 + 24;
size_t RouteNumManeuvers(int points) {
  return kRouteNumPoints + 4 + 16 * static_cast<size_t>(points);
}
constexpr size_t kObjectsNum = 8 + 8;
size_t ImageSize(const image_t& m) { return 8 + 8 + 4 + m.camera_name.size() + 1 + 9; }

TEST(WireCheckTest, EveryEncodedSizeOfEveryTypePasses) {
  const PlannerParams limits;
  EXPECT_EQ(CheckEgoStateWire(Encode(MakeSyntheticScene(1).ego_state).data(),
                              Encode(MakeSyntheticScene(1).ego_state).size()),
            "");
  for (int n : {0, 1, 2, 3, 100}) {
    SCOPED_TRACE(n);
    const auto route = Encode(Route(n, n));
    EXPECT_EQ(CheckRouteWire(route.data(), route.size(), limits), "");
    const auto objects = Encode(Objects(n));
    EXPECT_EQ(CheckObjectListWire(objects.data(), objects.size(), limits), "");
    image_t im = MakeSyntheticScene(1, 64, 32, 0).image;
    im.data.assign(static_cast<size_t>(n), 7);
    im.size = n;
    im.camera_name = std::string(static_cast<size_t>(n), 'c');
    const auto image = Encode(im);
    EXPECT_EQ(CheckImageWire(image.data(), image.size(), limits), "");
  }
}

TEST(WireCheckTest, EveryTruncationAndTrailingByteIsRejected) {
  const PlannerParams limits;
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> msgs = {
      {"ego", Encode(MakeSyntheticScene(1).ego_state)},
      {"route", Encode(Route(3, 2))},
      {"image", Encode(MakeSyntheticScene(1, 16, 8, 0).image)},
      {"objects", Encode(Objects(2))}};
  auto check = [&](const std::string& name, const std::vector<uint8_t>& b, size_t n) {
    if (name == "ego") return CheckEgoStateWire(b.data(), n);
    if (name == "route") return CheckRouteWire(b.data(), n, limits);
    if (name == "image") return CheckImageWire(b.data(), n, limits);
    return CheckObjectListWire(b.data(), n, limits);
  };
  for (const auto& [name, bytes] : msgs) {
    SCOPED_TRACE(name);
    for (size_t n = 0; n < bytes.size(); ++n) ExpectError(check(name, bytes, n), "truncated at");
    std::vector<uint8_t> longer = bytes;
    longer.push_back(0);
    ExpectError(check(name, longer, longer.size()), "1 trailing bytes");
  }
}

traffic_light_list_t Lights(int n) {
  traffic_light_list_t l;
  l.utime = 3;
  traffic_light_t t{};
  t.id = 1;
  t.state = traffic_light_t::STATE_RED;
  t.width = 3.2;
  l.lights.assign(static_cast<size_t>(n), t);
  l.num_lights = n;
  return l;
}
constexpr size_t kLightsNum = 8 + 8;  // after the fingerprint and utime

// traffic_light_list_t: every size, truncations, trailing bytes, negative and huge counts.
TEST(WireCheckTest, TrafficLightList) {
  PlannerParams limits;
  for (int n : {0, 1, 2, 3, 100}) {
    const auto b = Encode(Lights(n));
    EXPECT_EQ(CheckTrafficLightListWire(b.data(), b.size(), limits), "") << n;
  }
  const auto two = Encode(Lights(2));
  for (size_t n = 0; n < two.size(); ++n) {
    ExpectError(CheckTrafficLightListWire(two.data(), n, limits), "truncated at");
  }
  auto longer = two;
  longer.push_back(0);
  ExpectError(CheckTrafficLightListWire(longer.data(), longer.size(), limits), "1 trailing bytes");
  auto b = two;
  PutInt32(&b, kLightsNum, -1);
  ExpectError(CheckTrafficLightListWire(b.data(), b.size(), limits),
              "traffic_light_list_t.num_lights: negative count -1");
  PutInt32(&b, kLightsNum, 100000000);
  ExpectError(CheckTrafficLightListWire(b.data(), b.size(), limits),
              "num_lights: 100000000 exceeds max_traffic_lights 500");
  PutInt32(&b, kLightsNum, 3);
  ExpectError(CheckTrafficLightListWire(b.data(), b.size(), limits),
              "declares 3 elements (123 bytes), only 82 bytes left");
  PutInt32(&b, kLightsNum, 1);
  ExpectError(CheckTrafficLightListWire(b.data(), b.size(), limits), "41 trailing bytes");
  limits.max_traffic_lights = 1;
  ExpectError(CheckTrafficLightListWire(two.data(), two.size(), limits),
              "exceeds max_traffic_lights 1");
  const auto objects = Encode(Objects(1));
  ExpectError(CheckTrafficLightListWire(objects.data(), objects.size(), limits),
              "this is sng.object_list_t");
  ExpectError(CheckObjectListWire(two.data(), two.size(), limits),
              "this is sng.traffic_light_list_t");
}

route_lanes_t Lanes(int n) {
  route_lanes_t l;
  l.utime = 3;
  l.route_id = 7;
  l.num_pieces = n;
  for (int i = 0; i < n; ++i) {
    l.s0.push_back(10.0 * i);
    l.s1.push_back(10.0 * i + 10.0);
    l.left_offset_m.push_back(3.2);
    l.right_offset_m.push_back(0.0);
  }
  return l;
}
constexpr size_t kLanesNum = 8 + 16;  // after the fingerprint, utime and route_id

// route_lanes_t: every size, truncations, trailing bytes, negative and huge counts.
TEST(WireCheckTest, RouteLanes) {
  PlannerParams limits;
  for (int n : {0, 1, 2, 3, 100}) {
    const auto b = Encode(Lanes(n));
    EXPECT_EQ(CheckRouteLanesWire(b.data(), b.size(), limits), "") << n;
  }
  const auto two = Encode(Lanes(2));
  for (size_t n = 0; n < two.size(); ++n) {
    ExpectError(CheckRouteLanesWire(two.data(), n, limits), "truncated at");
  }
  auto longer = two;
  longer.push_back(0);
  ExpectError(CheckRouteLanesWire(longer.data(), longer.size(), limits), "1 trailing bytes");
  auto b = two;
  PutInt32(&b, kLanesNum, -1);
  ExpectError(CheckRouteLanesWire(b.data(), b.size(), limits),
              "route_lanes_t.num_pieces: negative count -1");
  PutInt32(&b, kLanesNum, 100000000);
  ExpectError(CheckRouteLanesWire(b.data(), b.size(), limits),
              "num_pieces: 100000000 exceeds max_route_lanes 10000");
  PutInt32(&b, kLanesNum, 3);
  ExpectError(CheckRouteLanesWire(b.data(), b.size(), limits),
              "declares 3 elements (96 bytes), only 64 bytes left");
  limits.max_route_lanes = 1;
  ExpectError(CheckRouteLanesWire(two.data(), two.size(), limits), "exceeds max_route_lanes 1");
  const auto route = Encode(Route(2, 1));
  ExpectError(CheckRouteLanesWire(route.data(), route.size(), limits), "this is sng.route_t");
  ExpectError(CheckRouteWire(two.data(), two.size(), limits), "this is sng.route_lanes_t");
}

TEST(WireCheckTest, WrongFingerprintNamesTheTypeItIs) {
  const auto image = Encode(MakeSyntheticScene(1, 16, 8, 0).image);
  const std::string e = CheckRouteWire(image.data(), image.size(), PlannerParams());
  ExpectError(e, "is not sng.route_t's");
  ExpectError(e, "this is sng.image_t");
  const std::vector<uint8_t> garbage(64, 0xAB);
  const std::string g = CheckEgoStateWire(garbage.data(), garbage.size());
  ExpectError(g, "fingerprint 0xabababababababab is not sng.ego_state_t's");
  EXPECT_EQ(g.find("this is"), std::string::npos);
}

// Issue 13 case 1: negative counts killed the node (std::length_error from the generated decode).
TEST(WireCheckTest, NegativeCountsAreRejected) {
  const PlannerParams limits;
  auto route = Encode(Route(3, 2));
  PutInt32(&route, kRouteNumPoints, -5);
  ExpectError(CheckRouteWire(route.data(), route.size(), limits),
              "route_t.num_points: negative count -5");
  route = Encode(Route(3, 2));
  PutInt32(&route, RouteNumManeuvers(3), -1);
  ExpectError(CheckRouteWire(route.data(), route.size(), limits),
              "route_t.num_maneuvers: negative count -1");
  const image_t im = MakeSyntheticScene(1, 16, 8, 0).image;
  auto image = Encode(im);
  PutInt32(&image, ImageSize(im), -40);
  ExpectError(CheckImageWire(image.data(), image.size(), limits), "image_t.size: negative count");
  auto objects = Encode(Objects(2));
  PutInt32(&objects, kObjectsNum, -2);
  ExpectError(CheckObjectListWire(objects.data(), objects.size(), limits),
              "object_list_t.num_objects: negative count");
}

// Issue 13 case 2: a huge count allocated gigabytes before the decode found the bytes missing.
TEST(WireCheckTest, CountsBeyondTheLimitOrTheBytesAreRejected) {
  PlannerParams limits;
  auto route = Encode(Route(3, 2));
  PutInt32(&route, RouteNumManeuvers(3), 100000000);
  ExpectError(CheckRouteWire(route.data(), route.size(), limits),
              "route_t.num_maneuvers: 100000000 exceeds max_route_maneuvers 10000");
  route = Encode(Route(3, 2));
  PutInt32(&route, RouteNumManeuvers(3), 5000);  // within the limit, bytes missing
  ExpectError(CheckRouteWire(route.data(), route.size(), limits),
              "route_t.num_maneuvers: declares 5000 elements (55000 bytes), only 22 bytes left");
  route = Encode(Route(3, 2));
  PutInt32(&route, kRouteNumPoints, 2000000000);
  ExpectError(CheckRouteWire(route.data(), route.size(), limits), "exceeds max_route_points");
  const image_t im = MakeSyntheticScene(1, 16, 8, 0).image;
  auto image = Encode(im);
  PutInt32(&image, ImageSize(im), 0x7fffffff);
  ExpectError(CheckImageWire(image.data(), image.size(), limits), "exceeds max_image_bytes");
  auto objects = Encode(Objects(2));
  PutInt32(&objects, kObjectsNum, 3);
  ExpectError(CheckObjectListWire(objects.data(), objects.size(), limits),
              "declares 3 elements (219 bytes), only 146 bytes left");
  // Limits come from the parameters.
  limits.max_objects = 1;
  const auto two = Encode(Objects(2));
  ExpectError(CheckObjectListWire(two.data(), two.size(), limits), "exceeds max_objects 1");
}

// Issue 13 case 2: an array longer than its count shifted the later fields (a double read as a
// count of ~1e9).
TEST(WireCheckTest, ArrayLongerThanItsCountIsRejected) {
  const PlannerParams limits;
  for (int declared : {0, 1, 4}) {
    auto route = Encode(Route(5, 0));
    PutInt32(&route, kRouteNumPoints, declared);
    EXPECT_NE(CheckRouteWire(route.data(), route.size(), limits), "") << declared;
  }
  auto objects = Encode(Objects(3));
  PutInt32(&objects, kObjectsNum, 2);
  ExpectError(CheckObjectListWire(objects.data(), objects.size(), limits), "73 trailing bytes");
}

TEST(WireCheckTest, BadStringLengthsAreRejected) {
  const PlannerParams limits;
  const image_t im = MakeSyntheticScene(1, 16, 8, 0).image;  // camera_name "front"
  for (int len : {0, -1, -100000}) {
    auto image = Encode(im);
    PutInt32(&image, 16, len);
    ExpectError(CheckImageWire(image.data(), image.size(), limits),
                "image_t.camera_name: string length " + std::to_string(len));
  }
  auto image = Encode(im);
  image[16 + 4 + 5] = 'x';  // the NUL after "front"
  ExpectError(CheckImageWire(image.data(), image.size(), limits), "does not end in NUL");
  image = Encode(im);
  PutInt32(&image, 16, 1 << 30);
  ExpectError(CheckImageWire(image.data(), image.size(), limits),
              "truncated at image_t.camera_name");
}

// The property the node relies on: whatever the bytes, a message that passes the check decodes
// with lcm-gen's decoder using exactly its bytes, into arrays no longer than the limits.
TEST(WireCheckTest, RandomMutationsThatPassAlsoDecodeExactly) {
  PlannerParams limits;
  limits.max_route_points = 64;
  limits.max_route_maneuvers = 64;
  limits.max_objects = 64;
  limits.max_image_bytes = 4096;
  std::mt19937 rng(13);
  const std::vector<uint8_t> seeds[] = {Encode(Route(4, 2)), Encode(Objects(3)),
                                        Encode(MakeSyntheticScene(1, 16, 8, 0).image),
                                        Encode(MakeSyntheticScene(1).ego_state)};
  int passed = 0, rejected = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    const int kind = iter % 4;
    std::vector<uint8_t> b = seeds[kind];
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 4) {
        case 0: b[8 + rng() % (b.size() - 8)] = static_cast<uint8_t>(rng()); break;
        case 1: b.resize(rng() % (b.size() + 1)); break;
        case 2: b.push_back(static_cast<uint8_t>(rng())); break;
        default:
          if (b.size() >= 12)
            PutInt32(&b, 8 + rng() % (b.size() - 11), static_cast<int32_t>(rng() % 200) - 20);
      }
      if (b.size() < 9) break;
    }
    std::string err;
    int used = -2;
    size_t longest = 0;
    switch (kind) {
      case 0: {
        err = CheckRouteWire(b.data(), b.size(), limits);
        route_t m;
        if (err.empty()) {
          used = m.decode(b.data(), 0, static_cast<int>(b.size()));
          longest = std::max({m.x.size(), m.y.size(), m.maneuvers.size()});
        }
        break;
      }
      case 1: {
        err = CheckObjectListWire(b.data(), b.size(), limits);
        object_list_t m;
        if (err.empty()) {
          used = m.decode(b.data(), 0, static_cast<int>(b.size()));
          longest = m.objects.size();
        }
        break;
      }
      case 2: {
        err = CheckImageWire(b.data(), b.size(), limits);
        image_t m;
        if (err.empty()) {
          used = m.decode(b.data(), 0, static_cast<int>(b.size()));
          longest = m.data.size() / 64;
        }
        break;
      }
      default: {
        err = CheckEgoStateWire(b.data(), b.size());
        ego_state_t m;
        if (err.empty()) used = m.decode(b.data(), 0, static_cast<int>(b.size()));
      }
    }
    if (err.empty()) {
      ++passed;
      ASSERT_EQ(used, static_cast<int>(b.size())) << "kind " << kind << " iteration " << iter;
      ASSERT_LE(longest, 64u);
    } else {
      ++rejected;
    }
  }
  // Both outcomes are exercised.
  EXPECT_GT(passed, 1000);
  EXPECT_GT(rejected, 1000);
}

TEST(WireCheckTest, PeekRouteIdsReadsUtimeAndId) {
  route_t r = Route(2, 0);
  r.utime = 1234567890123;
  r.route_id = -42;
  const auto b = Encode(r);
  ASSERT_EQ(CheckRouteWire(b.data(), b.size(), PlannerParams()), "");
  const RouteIds ids = PeekRouteIds(b.data());
  EXPECT_EQ(ids.utime, 1234567890123);
  EXPECT_EQ(ids.route_id, -42);
}

}  // namespace
}  // namespace runtime
}  // namespace sng

// The node fed bytes directly (the bus is injected): the regression tests of issue 13's cases
// 1-3 and the properties the fuzz relies on (nothing throws, every published number is finite).
#include "runtime/planner_node.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "runtime/synthetic_scene.h"
#include "runtime/test/straight_model.h"

namespace sng {
namespace runtime {
namespace {

template <typename Msg>
std::vector<uint8_t> Encode(const Msg& m) {
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

void PutInt32(std::vector<uint8_t>* buf, size_t offset, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) (*buf)[offset + static_cast<size_t>(i)] = (u >> (24 - 8 * i)) & 0xff;
}

// The first non-finite double of a published message, or "".
std::string NonFinite(const std::string& channel, const std::vector<uint8_t>& d) {
  std::vector<std::pair<std::string, double>> v;
  if (channel == "TRAJECTORY") {
    trajectory_t m;
    if (m.decode(d.data(), 0, static_cast<int>(d.size())) < 0) return "undecodable trajectory";
    v = {{"origin_x", m.origin_x}, {"origin_y", m.origin_y}, {"origin_yaw", m.origin_yaw}};
    for (size_t k = 0; k < m.x.size(); ++k) {
      for (const auto& [n, a] :
           {std::pair{"x", m.x[k]}, {"y", m.y[k]}, {"yaw", m.yaw[k]}, {"t", m.t[k]}}) {
        v.emplace_back(std::string(n) + "[" + std::to_string(k) + "]", a);
      }
    }
  } else if (channel == "SNG") {
    sng_t m;
    if (m.decode(d.data(), 0, static_cast<int>(d.size())) < 0) return "undecodable sng";
    v = {{"route_s", m.route_s},
         {"lateral_offset", m.lateral_offset},
         {"heading_error", m.heading_error},
         {"spacing", m.spacing},
         {"current_distance", m.current_distance},
         {"current_time", m.current_time}};
    for (size_t i = 0; i < m.x.size(); ++i) {
      v.emplace_back("x", m.x[i]);
      v.emplace_back("y", m.y[i]);
    }
  } else {
    planner_status_t m;
    if (m.decode(d.data(), 0, static_cast<int>(d.size())) < 0) return "undecodable status";
    v = {{"cycle_ms", m.cycle_ms},
         {"ego_state_age_ms", m.ego_state_age_ms},
         {"route_age_ms", m.route_age_ms},
         {"image_age_ms", m.image_age_ms},
         {"objects_age_ms", m.objects_age_ms}};
    for (double ms : m.stage_ms) v.emplace_back("stage_ms", ms);
  }
  for (const auto& [name, x] : v) {
    if (!std::isfinite(x)) return channel + "." + name + " = " + std::to_string(x);
  }
  return "";
}

// A red light across the synthetic route (east along y = 0) `x_m` [m] ahead of the ego.
traffic_light_list_t RedLight(double x_m) {
  traffic_light_list_t l;
  traffic_light_t t{};
  t.id = 7;
  t.state = traffic_light_t::STATE_RED;
  t.x = x_m;
  t.width = 3.2;
  l.lights = {t};
  l.num_lights = 1;
  return l;
}

class NodeTest : public ::testing::Test {
 protected:
  NodeTest()
      : node_(
            PlannerParams(), &model_,
            [this](const std::string& ch, const std::vector<uint8_t>& d, int64_t) {
              const std::string bad = NonFinite(ch, d);
              if (!bad.empty()) non_finite_.push_back(bad);
              if (ch == "TRAJECTORY") trajectory_.decode(d.data(), 0, static_cast<int>(d.size()));
            },
            &log_) {}

  void Send(const std::string& channel, const std::vector<uint8_t>& b) {
    node_.OnMessage(channel, b.data(), static_cast<int>(b.size()), now_);
  }
  // A full good scene at the current time.
  void SendScene() {
    const SyntheticScene sc = MakeSyntheticScene(now_, 64, 32, 1);
    Send("EGO_STATE", Encode(sc.ego_state));
    Send("ROUTE", Encode(sc.route));
    Send("CAMERA_FRONT", Encode(sc.image));
    Send("OBJECTS", Encode(sc.objects));
  }
  const trajectory_t& Step() {
    node_.Step(now_);
    now_ += 100000;
    return trajectory_;
  }

  StraightModel model_;
  std::ostringstream log_;
  PlannerNode node_;
  int64_t now_ = 1000000;
  trajectory_t trajectory_;
  std::vector<std::string> non_finite_;
};

// Issue 13 case 1: a 40-byte route_t with num_points < 0, or an image_t with size < 0, ended
// the node ("fatal: vector::_M_default_append").
TEST_F(NodeTest, NegativeCountsAreRejectedAndTheNodeRecovers) {
  SendScene();
  ASSERT_EQ(Step().status, trajectory_t::STATUS_OK) << trajectory_.reason;

  auto route = Encode(MakeSyntheticScene(now_).route);
  route.resize(40);
  PutInt32(&route, 32, -3);
  Send("ROUTE", route);
  EXPECT_EQ(Step().status, trajectory_t::STATUS_NO_ROUTE);
  EXPECT_NE(trajectory_.reason.find("route_t.num_points: negative count -3"), std::string::npos)
      << trajectory_.reason;
  SendScene();
  EXPECT_EQ(Step().status, trajectory_t::STATUS_OK);

  image_t im = MakeSyntheticScene(now_, 64, 32, 1).image;
  auto image = Encode(im);
  PutInt32(&image, 8 + 8 + 4 + im.camera_name.size() + 1 + 9, -1);
  SendScene();
  Send("CAMERA_FRONT", image);
  EXPECT_EQ(Step().status, trajectory_t::STATUS_INVALID_INPUT);
  EXPECT_NE(trajectory_.reason.find("image_t.size: negative count -1"), std::string::npos)
      << trajectory_.reason;
  SendScene();
  EXPECT_EQ(Step().status, trajectory_t::STATUS_OK);
  EXPECT_TRUE(non_finite_.empty()) << non_finite_[0];
}

// Issue 13 case 2: num_maneuvers = 1e8 stalled the node 4.6 s and took 3.3 GB; an array longer
// than its count made a later double a count of ~1e9 (11-18 GB). Both are now rejected by the
// wire check, before lcm-gen's decode allocates anything.
TEST_F(NodeTest, LengthAttacksAreRejectedBeforeDecoding) {
  SendScene();
  ASSERT_EQ(Step().status, trajectory_t::STATUS_OK);
  route_t r = MakeSyntheticScene(now_).route;
  r.route_id = 2;
  auto huge = Encode(r);
  PutInt32(&huge, 8 + 24 + 4 + 16 * static_cast<size_t>(r.num_points), 100000000);
  Send("ROUTE", huge);
  EXPECT_EQ(Step().status, trajectory_t::STATUS_NO_ROUTE);
  EXPECT_NE(trajectory_.reason.find("num_maneuvers: 100000000 exceeds max_route_maneuvers"),
            std::string::npos)
      << trajectory_.reason;

  auto longer = Encode(r);
  PutInt32(&longer, 8 + 24, r.num_points - 1);  // x holds one more point than declared
  Send("ROUTE", longer);
  EXPECT_EQ(Step().status, trajectory_t::STATUS_NO_ROUTE);
  EXPECT_NE(trajectory_.reason.find("cannot decode"), std::string::npos) << trajectory_.reason;

  object_list_t many = MakeSyntheticScene(now_, 64, 32, 3).objects;
  auto objects = Encode(many);
  PutInt32(&objects, 16, 2000000000);
  SendScene();
  Send("OBJECTS", objects);
  EXPECT_EQ(Step().status, trajectory_t::STATUS_INVALID_INPUT);
  EXPECT_NE(trajectory_.reason.find("num_objects: 2000000000 exceeds max_objects 2000"),
            std::string::npos)
      << trajectory_.reason;
  SendScene();
  EXPECT_EQ(Step().status, trajectory_t::STATUS_OK);
}

// Each route is decoded once: one equal to the held route (same id and utime) is not decoded at
// all, so a duplicate with a body that would not convert still leaves the held route in place.
TEST_F(NodeTest, DuplicateRouteIsNotDecodedAgain) {
  SendScene();
  ASSERT_EQ(Step().status, trajectory_t::STATUS_OK);
  const auto held = node_.inputs().route.value->route;
  route_t dup = MakeSyntheticScene(now_).route;  // same route_id and utime as the held one
  dup.utime = node_.inputs().route.value->utime;
  dup.x[1] = std::numeric_limits<double>::quiet_NaN();
  Send("ROUTE", Encode(dup));
  EXPECT_EQ(node_.inputs().route.value->route, held);
  EXPECT_TRUE(node_.inputs().route.error.empty());
  dup.route_id = 9;  // a new route: decoded, converted, rejected
  Send("ROUTE", Encode(dup));
  EXPECT_FALSE(node_.inputs().route.value.has_value());
  EXPECT_NE(node_.inputs().route.error.find("route.x[1]: not finite"), std::string::npos);
}

// Issue 13 case 3: ego vx = 1e308 gave valid = 0, but the published braking plan held 5e307,
// 1e308, then inf.
TEST_F(NodeTest, HugeEgoValuesGiveAFiniteInvalidOutput) {
  for (double ego_state_t::*field : {&ego_state_t::vx, &ego_state_t::x, &ego_state_t::ax,
                                     &ego_state_t::vy, &ego_state_t::yaw_rate}) {
    for (double value : {1e308, -1e308, 1e30}) {
      SendScene();
      ego_state_t e = MakeSyntheticScene(now_).ego_state;
      e.*field = value;
      Send("EGO_STATE", Encode(e));
      const trajectory_t& t = Step();
      EXPECT_EQ(t.valid, 0);
      EXPECT_EQ(t.status, trajectory_t::STATUS_INVALID_INPUT);
      EXPECT_NE(t.reason.find("ego_state rejected: ego_state."), std::string::npos) << t.reason;
      EXPECT_NE(t.reason.find("outside"), std::string::npos) << t.reason;
    }
  }
  SendScene();
  EXPECT_EQ(Step().status, trajectory_t::STATUS_OK);
  EXPECT_TRUE(non_finite_.empty()) << non_finite_[0];
}

TEST_F(NodeTest, AbsurdModelOutputIsNotPublished) {
  SendScene();
  model_.huge = 1e308;
  const trajectory_t& t = Step();
  EXPECT_EQ(t.status, trajectory_t::STATUS_MODEL_ERROR);
  EXPECT_NE(t.reason.find("beyond max_abs_coordinate_m"), std::string::npos) << t.reason;
  EXPECT_TRUE(non_finite_.empty()) << non_finite_[0];
}

// Random bytes, other types, cut and extended messages on every channel: nothing throws, every
// published number is finite, a good scene plans again right after.
TEST_F(NodeTest, GarbageOnEveryChannelNeverThrows) {
  std::mt19937 rng(7);
  const SyntheticScene sc = MakeSyntheticScene(now_, 64, 32, 2);
  const std::vector<std::vector<uint8_t>> seeds = {Encode(sc.ego_state), Encode(sc.route),
                                                   Encode(sc.image), Encode(sc.objects),
                                                   Encode(RedLight(30.0))};
  const char* channels[] = {"EGO_STATE", "ROUTE", "CAMERA_FRONT", "OBJECTS", "TRAFFIC_LIGHTS"};
  for (int i = 0; i < 5000; ++i) {
    std::vector<uint8_t> b = seeds[rng() % 5];
    switch (rng() % 4) {
      case 0:
        for (auto& x : b) x = static_cast<uint8_t>(rng());
        break;
      case 1: b.resize(rng() % b.size()); break;
      case 2:
        for (int k = 0; k < 4; ++k) b[rng() % b.size()] = static_cast<uint8_t>(rng());
        break;
      default: b.insert(b.begin() + static_cast<long>(rng() % b.size()), rng() % 64, 0xff);
    }
    ASSERT_NO_THROW(
        node_.OnMessage(channels[rng() % 5], b.data(), static_cast<int>(b.size()), now_));
    if (i % 50 == 0) {
      ASSERT_NO_THROW(Step());
      SendScene();
      Send("TRAFFIC_LIGHTS", Encode(traffic_light_list_t{}));  // no lights
      ASSERT_EQ(Step().status, trajectory_t::STATUS_OK) << trajectory_.reason;
    }
  }
  EXPECT_TRUE(non_finite_.empty()) << non_finite_[0];
}

// The light channel: a red light across the route 30 m ahead makes the guard stop; a light
// list with a NaN is rejected with the field and value and is no light information; an old
// one (max_traffic_lights_age_ms) is none either.
TEST_F(NodeTest, TrafficLightsDriveTheGuardAndBadOnesAreNoInformation) {
  SendScene();
  EXPECT_EQ(Step().status, trajectory_t::STATUS_OK) << trajectory_.reason;
  SendScene();
  Send("TRAFFIC_LIGHTS", Encode(RedLight(30.0)));
  EXPECT_EQ(Step().status, trajectory_t::STATUS_FALLBACK_BRAKE);
  EXPECT_EQ(trajectory_.reason.rfind("guard: red light: model plan passes", 0), 0u)
      << trajectory_.reason;
  traffic_light_list_t bad = RedLight(30.0);
  bad.lights[0].y = std::numeric_limits<double>::quiet_NaN();
  SendScene();
  Send("TRAFFIC_LIGHTS", Encode(bad));
  EXPECT_EQ(Step().status, trajectory_t::STATUS_OK) << trajectory_.reason;
  EXPECT_NE(log_.str().find("rejected message on TRAFFIC_LIGHTS: traffic_lights[0].y: not "
                            "finite (nan)"),
            std::string::npos)
      << log_.str();
  SendScene();
  Send("TRAFFIC_LIGHTS", Encode(RedLight(30.0)));
  now_ += 400000;  // older than max_traffic_lights_age_ms (300 ms) at the next cycle
  SendScene();
  EXPECT_EQ(Step().status, trajectory_t::STATUS_OK) << trajectory_.reason;
  auto huge = Encode(RedLight(30.0));
  PutInt32(&huge, 16, 2000000000);
  Send("TRAFFIC_LIGHTS", huge);
  EXPECT_NE(log_.str().find("num_lights: 2000000000 exceeds max_traffic_lights 500"),
            std::string::npos)
      << log_.str();
  EXPECT_TRUE(non_finite_.empty()) << non_finite_[0];
}

}  // namespace
}  // namespace runtime
}  // namespace sng

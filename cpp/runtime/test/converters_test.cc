#include "runtime/converters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime/synthetic_scene.h"
#include "sng/route.h"

namespace sng {
namespace runtime {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <typename F>
void ExpectInvalid(F f, const std::string& field) {
  try {
    f();
    FAIL() << "no exception, expected one naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(ConvertersTest, EgoStateCopiesEveryField) {
  const ego_state_t m = MakeSyntheticScene(42).ego_state;
  const EgoState e = EgoStateFromLcm(m);
  EXPECT_EQ(e.utime, 42);
  EXPECT_EQ(e.vx, m.vx);
  EXPECT_EQ(e.yaw_rate, m.yaw_rate);
}

TEST(ConvertersTest, EgoStateNaNNamesTheField) {
  for (double ego_state_t::*field :
       {&ego_state_t::x, &ego_state_t::y, &ego_state_t::yaw, &ego_state_t::vx, &ego_state_t::vy,
        &ego_state_t::ax, &ego_state_t::ay, &ego_state_t::yaw_rate}) {
    ego_state_t m = MakeSyntheticScene(1).ego_state;
    m.*field = kNaN;
    ExpectInvalid([&] { EgoStateFromLcm(m); }, "not finite (nan)");
  }
}

TEST(ConvertersTest, RouteBuildsTheCoreRoute) {
  const RouteInput r = RouteFromLcm(MakeSyntheticScene(7).route);
  ASSERT_TRUE(r.route);
  EXPECT_EQ(r.route_id, 1);
  EXPECT_EQ(r.route->maneuvers().size(), 2u);
  EXPECT_NEAR(r.route->length(), 200.0 + M_PI / 2 * 10.0 + 100.0, 0.1);
}

TEST(ConvertersTest, BadRoutesNameTheField) {
  struct Case {
    std::string name;
    std::function<void(route_t*)> edit;
    std::string field;
  };
  const std::vector<Case> cases = {
      {"empty",
       [](route_t* r) {
         r->x.clear();
         r->y.clear();
         r->num_points = 0;
       },
       "route.num_points"},
      {"one point",
       [](route_t* r) {
         r->x.resize(1);
         r->y.resize(1);
         r->num_points = 1;
       },
       "route.num_points"},
      {"size mismatch", [](route_t* r) { r->y.pop_back(); }, "route.num_points (y)"},
      {"NaN point", [](route_t* r) { r->y[3] = kNaN; }, "route.y[3]"},
      {"duplicates only",
       [](route_t* r) {
         r->x.assign(3, 1.0);
         r->y.assign(3, 2.0);
         r->num_points = 3;
         r->maneuvers.clear();
         r->num_maneuvers = 0;
       },
       "route: "},
      {"unknown action", [](route_t* r) { r->maneuvers[0].action = 42; },
       "route.maneuvers[0].action"},
      {"NaN maneuver s", [](route_t* r) { r->maneuvers[1].s = kNaN; }, "route.maneuvers[1].s"},
      {"no route id", [](route_t* r) { r->route_id = 0; }, "route.route_id"},
  };
  for (const Case& c : cases) {
    route_t m = MakeSyntheticScene(1).route;
    c.edit(&m);
    SCOPED_TRACE(c.name);
    ExpectInvalid([&] { RouteFromLcm(m); }, c.field);
  }
}

TEST(ConvertersTest, ImagesAndObjects) {
  const SyntheticScene sc = MakeSyntheticScene(3, 64, 32, 1);
  const RawImage im = ImageFromLcm(sc.image);
  EXPECT_EQ(im.width, 64);
  EXPECT_EQ(im.encoding, ImageEncoding::kJpeg);
  EXPECT_EQ(im.data.size(), sc.image.data.size());
  image_t bad = sc.image;
  bad.size += 1;
  ExpectInvalid([&] { ImageFromLcm(bad); }, "image.size");
  bad = sc.image;
  bad.encoding = 0;
  ExpectInvalid([&] { ImageFromLcm(bad); }, "image.encoding");

  const ObjectList one = ObjectsFromLcm(sc.objects);
  ASSERT_EQ(one.objects.size(), 1u);
  EXPECT_EQ(one.objects[0].id, 100);
  object_list_t empty = sc.objects;
  empty.objects.clear();
  empty.num_objects = 0;
  EXPECT_TRUE(ObjectsFromLcm(empty).objects.empty());
  object_list_t nan = sc.objects;
  nan.objects[0].yaw = kNaN;
  ExpectInvalid([&] { ObjectsFromLcm(nan); }, "objects[0].yaw");
  object_list_t flat = sc.objects;
  flat.objects[0].width = 0;
  ExpectInvalid([&] { ObjectsFromLcm(flat); }, "objects[0].length/width");
  object_list_t count = sc.objects;
  count.num_objects = 2;
  ExpectInvalid([&] { ObjectsFromLcm(count); }, "objects.num_objects");
}

route_lanes_t Lanes() {
  route_lanes_t m;
  m.utime = 5;
  m.route_id = 3;
  m.num_pieces = 2;
  m.s0 = {0.0, 40.0};
  m.s1 = {40.0, 90.0};
  m.left_offset_m = {3.2, 0.0};
  m.right_offset_m = {0.0, -3.3};
  return m;
}

TEST(ConvertersTest, RouteLanesCopyEveryPieceAndNameABadField) {
  const RouteLanes lanes = RouteLanesFromLcm(Lanes());
  EXPECT_EQ(lanes.utime, 5);
  EXPECT_EQ(lanes.route_id, 3);
  ASSERT_EQ(lanes.pieces.size(), 2u);
  EXPECT_DOUBLE_EQ(lanes.pieces[1].s0, 40.0);
  EXPECT_DOUBLE_EQ(lanes.pieces[1].s1, 90.0);
  EXPECT_DOUBLE_EQ(lanes.pieces[0].left_offset_m, 3.2);
  EXPECT_DOUBLE_EQ(lanes.pieces[1].right_offset_m, -3.3);
  auto bad = [](auto edit) {
    route_lanes_t m = Lanes();
    edit(&m);
    return m;
  };
  ExpectInvalid([&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->num_pieces = 3; })); },
                "route_lanes.s0 (num_pieces)");
  ExpectInvalid([&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->s1.pop_back(); })); },
                "route_lanes.s1 (num_pieces)");
  ExpectInvalid([&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->s0[1] = std::nan(""); })); },
                "route_lanes[1].s0: not finite");
  ExpectInvalid([&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->s1[0] = 0.0; })); },
                "route_lanes[0].s0, s1: need 0 <= s0 < s1");
  ExpectInvalid([&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->s0[1] = 30.0; })); },
                "route_lanes[1].s0: 30 overlaps the piece before (s1 40)");
  ExpectInvalid(
      [&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->left_offset_m[0] = -3.2; })); },
      "route_lanes[0].left_offset_m: must be >= 0");
  ExpectInvalid(
      [&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->right_offset_m[1] = 3.3; })); },
      "route_lanes[1].right_offset_m: must be <= 0");
  ExpectInvalid(
      [&] { RouteLanesFromLcm(bad([](route_lanes_t* m) { m->left_offset_m[0] = 1e4; })); },
      "max_object_size_m");
  PlannerParams one;
  one.max_route_lanes = 1;
  ExpectInvalid([&] { RouteLanesFromLcm(Lanes(), one); }, "max_route_lanes");
}

TEST(ConvertersTest, ValuesBeyondTheLimitsNameFieldValueAndKey) {
  ego_state_t e = MakeSyntheticScene(1).ego_state;
  e.vx = 1e308;
  ExpectInvalid([&] { EgoStateFromLcm(e); },
                "ego_state.vx: 1e+308 m/s outside [-100, 100] (max_abs_speed_mps)");
  PlannerParams loose;
  loose.max_abs_speed_mps = 1000;
  e.vx = 500;
  EXPECT_EQ(EgoStateFromLcm(e, loose).vx, 500);
  e = MakeSyntheticScene(1).ego_state;
  e.y = -2e7;
  ExpectInvalid([&] { EgoStateFromLcm(e); }, "ego_state.y: -2e+07 m outside");
  e = MakeSyntheticScene(1).ego_state;
  e.ay = 1e3;
  ExpectInvalid([&] { EgoStateFromLcm(e); }, "(max_abs_accel_mps2)");

  route_t r = MakeSyntheticScene(1).route;
  r.x[2] = 1e308;
  ExpectInvalid([&] { RouteFromLcm(r); }, "route.x[2]: 1e+308 m outside");
  r = MakeSyntheticScene(1).route;
  r.maneuvers[0].s = 1e300;
  ExpectInvalid([&] { RouteFromLcm(r); }, "route.maneuvers[0].s");
  PlannerParams few;
  few.max_route_points = 2;
  ExpectInvalid([&] { RouteFromLcm(MakeSyntheticScene(1).route, few); },
                "exceeds max_route_points 2");

  object_list_t o = MakeSyntheticScene(1, 64, 32, 1).objects;
  o.objects[0].length = 1e9;
  ExpectInvalid([&] { ObjectsFromLcm(o); }, "objects[0].length: 1e+09 m outside");
  o = MakeSyntheticScene(1, 64, 32, 1).objects;
  o.objects[0].vy = -1e308;
  ExpectInvalid([&] { ObjectsFromLcm(o); }, "objects[0].vy");
}

TEST(ConvertersTest, CompressedImageHeaderMustMatchTheDeclaredSize) {
  const image_t jpeg = MakeSyntheticScene(1, 64, 32, 0).image;
  EXPECT_EQ(CompressedImageSize(ImageEncoding::kJpeg, jpeg.data), std::make_pair(64, 32));
  image_t bad = jpeg;
  bad.height = 33;
  ExpectInvalid([&] { ImageFromLcm(bad); }, "declared 64x33, the JPEG header says 64x32");
  bad.data.resize(2);  // start-of-image only
  bad.size = 2;
  ExpectInvalid([&] { ImageFromLcm(bad); }, "image.data: not a JPEG file");
  bad.data = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10};  // an APP0 segment cut short
  bad.size = 6;
  ExpectInvalid([&] { ImageFromLcm(bad); }, "JPEG without a frame header");

  // A PNG header (signature + IHDR) is read without decoding.
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0,    13,
                              'I',  'H', 'D', 'R', 0,    0,    0x10, 0,    0, 0, 0x08, 0};
  EXPECT_EQ(CompressedImageSize(ImageEncoding::kPng, png), std::make_pair(4096, 2048));
  image_t p;
  p.width = 4096;
  p.height = 2048;
  p.encoding = image_t::ENCODING_PNG;
  p.data = png;
  p.size = static_cast<int32_t>(png.size());
  EXPECT_NO_THROW(ImageFromLcm(p));  // the header agrees; decoding is the planner's job
  png[17] = 0x40;                    // a PNG header of 16384 x 2048 declared as such
  p.data = png;
  p.width = 16384;
  ExpectInvalid([&] { ImageFromLcm(p); }, "= 33554432 px exceeds max_image_pixels 8388608");
  png[1] = 'X';
  p.data = png;
  p.width = 4096;
  ExpectInvalid([&] { ImageFromLcm(p); }, "not a PNG file");
}

TEST(ConvertersTest, MovedImageKeepsItsBytes) {
  image_t im = MakeSyntheticScene(1, 64, 32, 0).image;
  const std::vector<uint8_t> bytes = im.data;
  const RawImage raw = ImageFromLcm(std::move(im));
  EXPECT_EQ(raw.data, bytes);
}

TEST(ConvertersTest, OutputsCarryEveryField) {
  PlannerOutput out;
  out.utime = 10;
  out.ego_state_utime = 9;
  out.route_utime = 8;
  out.image_utime = 7;
  out.objects_utime = 6;
  out.valid = true;
  out.status = PlanStatus::kFallbackBrake;
  out.reason = "why";
  out.origin_x = 1;
  out.origin_y = 2;
  out.origin_yaw = 0.5;
  out.poses = {{1, 2, 0.1, 0.5}, {2, 3, 0.2, 1.0}};
  out.stages = {{"sng", 0.1}, {"model", 5.0}};
  const trajectory_t t = TrajectoryToLcm(out);
  EXPECT_EQ(t.num_poses, 2);
  EXPECT_EQ(t.status, +trajectory_t::STATUS_FALLBACK_BRAKE);
  EXPECT_EQ(t.valid, 1);
  EXPECT_EQ(t.reason, "why");
  EXPECT_EQ(t.x, (std::vector<double>{1, 2}));
  EXPECT_EQ(t.t, (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(t.objects_utime, 6);
  EXPECT_EQ(t.origin_yaw, 0.5);

  const sng_t none = SngToLcm(out);
  EXPECT_EQ(none.valid, 0);
  EXPECT_EQ(none.num_points, 0);
  EXPECT_EQ(none.command, +sng_t::COMMAND_UNKNOWN);
  out.sng_valid = true;
  out.sng.path.points = {Eigen::Vector2d(10, 1), Eigen::Vector2d(20, 2)};
  out.sng.path.mask = {1, 0};
  out.sng.path.spacing_m = 10;
  out.sng.tbt.current_action = Action::kEnterRoundabout;
  out.sng.tbt.hint = Hint::kTakeRoundaboutExit;
  out.sng.tbt.exit_number = 3;
  out.sng.text = "text";
  out.sng.command = Command::kLeft;
  const sng_t s = SngToLcm(out);
  EXPECT_EQ(s.valid, 1);
  EXPECT_EQ(s.num_points, 2);
  EXPECT_EQ(s.mask, (std::vector<int8_t>{1, 0}));
  EXPECT_EQ(s.current_action, +maneuver_t::ACTION_ENTER_ROUNDABOUT);
  EXPECT_EQ(s.hint, +maneuver_t::HINT_TAKE_ROUNDABOUT_EXIT);
  EXPECT_EQ(s.roundabout_exit, 3);
  EXPECT_EQ(s.command, +sng_t::COMMAND_LEFT);

  PlannerCounters counters{5, 2, 1};
  const planner_status_t st = StatusToLcm(out, counters, 11, 6.5);
  EXPECT_EQ(st.health, +planner_status_t::HEALTH_DEGRADED);
  EXPECT_EQ(st.num_stages, 2);
  EXPECT_EQ(st.stage_names[1], "model");
  EXPECT_EQ(st.cycle, 5);
  EXPECT_EQ(st.num_fallback, 1);
  EXPECT_EQ(st.cycle_ms, 6.5);
}

}  // namespace
}  // namespace runtime
}  // namespace sng

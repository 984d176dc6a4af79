#include "sng/segment_grid.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "sng/localization.h"
#include "test_util.h"

namespace sng {
namespace {

using V = Eigen::Vector2d;

// A random walk with segment lengths in [0.2, 30] m and turns of up to +/- 1.2 rad.
std::vector<V> RandomRoute(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> len(0.2, 30.0), turn(-1.2, 1.2), start(-1e4, 1e4);
  std::vector<V> pts = {V(start(rng), start(rng))};
  double yaw = turn(rng);
  for (int i = 0; i < n; ++i) {
    yaw += turn(rng);
    pts.push_back(pts.back() + len(rng) * V(std::cos(yaw), std::sin(yaw)));
  }
  return pts;
}

TEST(SegmentGridTest, EveryPointOfEverySegmentIsListedInItsCell) {
  std::mt19937_64 rng(1);
  for (const double cell : {0.5, 4.0, 17.0, 1000.0}) {
    const std::vector<V> pts = RandomRoute(rng, 200);
    const SegmentGrid grid(pts, cell);
    for (int i = 0; i + 1 < static_cast<int>(pts.size()); ++i) {
      for (double t = 0.001; t < 1.0; t += 0.01) {
        const V p = pts[i] + t * (pts[i + 1] - pts[i]);
        const int* end = nullptr;
        const int* begin = grid.CellBegin(grid.CellX(p.x()), grid.CellY(p.y()), &end);
        ASSERT_TRUE(std::find(begin, end, i) != end) << "cell " << cell << " segment " << i;
      }
    }
  }
}

TEST(SegmentGridTest, EmptyAndDegenerateInput) {
  const SegmentGrid none({}, 4.0);
  EXPECT_EQ(none.nx(), 0);
  const SegmentGrid one({V(1, 1)}, 4.0);
  EXPECT_EQ(one.nx(), 0);
  const SegmentGrid vertical({V(3, 0), V(3, 20)}, 4.0);  // zero-width box
  EXPECT_EQ(vertical.nx(), 1);
  EXPECT_EQ(vertical.ny(), 6);
  const int* end = nullptr;
  EXPECT_EQ(vertical.CellBegin(0, 7, &end), end);  // outside: empty
}

TEST(SegmentGridTest, GridLocalisationEqualsExhaustiveSearch) {
  std::mt19937_64 rng(2);
  const SngParams params;
  for (int route_index = 0; route_index < 30; ++route_index) {
    const Route route(RandomRoute(rng, 5 + route_index * 20), {});
    std::uniform_real_distribution<double> u(0.0, route.length()), off(-8, 8), yaw(-M_PI, M_PI);
    std::uniform_real_distribution<double> far(-5e4, 5e4);
    for (int k = 0; k < 200; ++k) {
      const double s = u(rng);
      const V p = route.PointAt(s);
      const Pose2 ego = k % 10 == 0 ? Pose2{far(rng), far(rng), yaw(rng)}
                                    : Pose2{p.x() + off(rng), p.y() + off(rng), yaw(rng)};
      const Localization a = Localize(route, ego, {}, params);
      const Localization b = LocalizeExhaustive(route, ego, params);
      ASSERT_EQ(a.s, b.s) << "route " << route_index << " pose " << k;
      ASSERT_EQ(a.lateral_offset, b.lateral_offset);
      ASSERT_EQ(a.heading_error, b.heading_error);
    }
  }
}

TEST(SegmentGridTest, CopiesOfARouteShareOneLazyGrid) {
  const Route route(test::UTurnPoints(40, 2), {});
  const Route copy = route;  // before the grid exists
  const SngParams params;
  const Localization a = Localize(copy, {10, 0.3, 0}, {}, params);
  EXPECT_EQ(&route.grid(), &copy.grid());
  EXPECT_EQ(a.s, Localize(route, {10, 0.3, 0}, {}, params).s);
  EXPECT_NEAR(a.s, 10, 1e-12);
}

TEST(SegmentGridTest, LoopsAndLapsMatchExhaustiveSearch) {
  const Route route(test::LoopPoints(20, 3), {});
  const SngParams params;
  for (int k = 0; k < 100; ++k) {
    const double a = 2 * M_PI * k / 100;
    const Pose2 ego{21 * std::cos(a), 20 + 21 * std::sin(a), a + M_PI / 2};
    EXPECT_EQ(Localize(route, ego, {}, params).s, LocalizeExhaustive(route, ego, params).s);
  }
  // The centre of the loop: every segment at the same distance; the ring search stops early or
  // falls back to all segments, and agrees.
  EXPECT_EQ(Localize(route, {0, 20, 0}, {}, params).s,
            LocalizeExhaustive(route, {0, 20, 0}, params).s);
}

}  // namespace
}  // namespace sng

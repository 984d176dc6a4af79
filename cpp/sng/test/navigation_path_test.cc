#include "sng/navigation_path.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "sng/path_noise.h"
#include "test_util.h"

namespace sng {
namespace {

using V = Eigen::Vector2d;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(NavigationPathTest, DensitiesOnAStraightRoute) {
  const Route route(test::StraightPoints(200, 1), {});
  struct Case {
    int n;
    double d;
  };
  for (const Case& c : std::vector<Case>{{2, 20}, {4, 10}, {8, 5}, {1, 40}, {3, 7.5}, {16, 2.5}}) {
    const NavigationPath path = ComputeNavigationPath(route, {50, 0, 0}, 50, c.n, c.d);
    ASSERT_EQ(path.points.size(), static_cast<std::size_t>(c.n));
    ASSERT_EQ(path.mask.size(), static_cast<std::size_t>(c.n));
    EXPECT_EQ(path.spacing_m, c.d);
    for (int i = 0; i < c.n; ++i) {
      EXPECT_TRUE(path.points[i].isApprox(V((i + 1) * c.d, 0), 1e-12)) << c.n << "x" << c.d;
      EXPECT_EQ(path.mask[i], 1);
    }
  }
}

TEST(NavigationPathTest, EgoFrameTransform) {
  // Ego at (10, 5) facing +y (north) on a route along +x: route ahead is to its right (-y).
  const Route route(test::StraightPoints(100, 1), {});
  const NavigationPath path = ComputeNavigationPath(route, {10, 5, M_PI / 2}, 10, 2, 10);
  EXPECT_TRUE(path.points[0].isApprox(V(-5, -10), 1e-12));
  EXPECT_TRUE(path.points[1].isApprox(V(-5, -20), 1e-12));
}

TEST(NavigationPathTest, PaddingNearTheRouteEnd) {
  const Route route({V(0, 0), V(25, 0)}, {});
  struct Case {
    const char* name;
    double s;
    std::vector<uint8_t> mask;
  };
  for (const Case& c : std::vector<Case>{{"shorter than the horizon", 0, {1, 1, 0, 0}},
                                         {"exactly at the horizon", 5, {1, 1, 0, 0}},
                                         {"last point on the end", 15, {1, 0, 0, 0}},
                                         {"at the end", 25, {0, 0, 0, 0}},
                                         {"past the end (clamped)", 40, {0, 0, 0, 0}},
                                         {"before the start (clamped)", -10, {1, 1, 0, 0}}}) {
    SCOPED_TRACE(c.name);
    const NavigationPath path = ComputeNavigationPath(route, {0, 0, 0}, c.s, 4, 10);
    EXPECT_EQ(path.mask, c.mask);
    for (std::size_t i = 0; i < path.mask.size(); ++i) {
      if (!path.mask[i]) {
        EXPECT_TRUE(path.points[i].isApprox(V(25, 0)));  // padding repeats the end
      }
    }
  }
}

TEST(NavigationPathTest, FollowsCornersByArcLength) {
  const Route route({V(0, 0), V(10, 0), V(10, 30)}, {});
  const NavigationPath path = ComputeNavigationPath(route, {0, 0, 0}, 5, 3, 10);
  EXPECT_TRUE(path.points[0].isApprox(V(10, 5), 1e-12));
  EXPECT_TRUE(path.points[1].isApprox(V(10, 15), 1e-12));
  EXPECT_TRUE(path.points[2].isApprox(V(10, 25), 1e-12));
}

TEST(NavigationPathTest, RejectsBadInput) {
  const Route route(test::StraightPoints(50), {});
  struct Case {
    Pose2 ego;
    double s;
    int n;
    double d;
    const char* message;
  };
  for (const Case& c :
       std::vector<Case>{{{0, 0, 0}, 0, 0, 10, "num_points: 0 is not in [1, 1000]"},
                         {{0, 0, 0}, 0, -1, 10, "num_points: -1 is not in [1, 1000]"},
                         {{0, 0, 0}, 0, 1001, 10, "num_points: 1001 is not in [1, 1000]"},
                         {{0, 0, 0}, 0, 4, 0, "spacing_m: 0 must be finite and > 0"},
                         {{0, 0, 0}, 0, 4, kNaN, "spacing_m: nan must be finite and > 0"},
                         {{0, 0, 0}, kNaN, 4, 10, "s: nan is not finite"},
                         {{0, kNaN, 0}, 0, 4, 10, "ego.y: nan is not finite"}}) {
    try {
      ComputeNavigationPath(route, c.ego, c.s, c.n, c.d);
      ADD_FAILURE() << c.message << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
}

TEST(PathNoiseTest, SeededDeterministicAndBounded) {
  const Route route(test::StraightPoints(300), {});
  PathNoise noise;
  const Pose2 ego{100, 0, 0};
  const NavigationPath a = ComputeNoisyNavigationPath(route, ego, 100, 4, 10, noise, 7);
  const NavigationPath b = ComputeNoisyNavigationPath(route, ego, 100, 4, 10, noise, 7);
  const NavigationPath c = ComputeNoisyNavigationPath(route, ego, 100, 4, 10, noise, 8);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(a.points[i], b.points[i]);
  }
  EXPECT_NE(a.points[0], c.points[0]);
  // Zero magnitudes reproduce the clean path exactly.
  const PathNoise zero{true, 0, 0, 0, 0, 3};
  const NavigationPath clean = ComputeNavigationPath(route, ego, 100, 4, 10);
  const NavigationPath z = ComputeNoisyNavigationPath(route, ego, 100, 4, 10, zero, 7);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(z.points[i].isApprox(clean.points[i], 1e-12));
  // Over many seeds: the lateral spread of the first point is of the configured size, bounded
  // by the clips: 3 sigma of lateral and jitter, a 3 sigma rotation of a point at most
  // 40 m + 3 sigma longitudinal shift ahead.
  double sum2 = 0;
  const int n = 2000;
  const double reach = 40 + 3 * noise.longitudinal_sigma_m;
  const double bound = 3 * noise.lateral_sigma_m + 3 * noise.jitter_sigma_m +
                       reach * std::sin(3 * noise.heading_sigma_rad);
  for (int seed = 0; seed < n; ++seed) {
    const NavigationPath p = ComputeNoisyNavigationPath(route, ego, 100, 4, 10, noise, seed);
    sum2 += p.points[0].y() * p.points[0].y();
    for (const V& q : p.points) EXPECT_LE(std::abs(q.y()), bound);
  }
  const double expected = std::sqrt(noise.lateral_sigma_m * noise.lateral_sigma_m +
                                    std::pow(noise.heading_sigma_rad * 10, 2) +
                                    noise.jitter_sigma_m * noise.jitter_sigma_m);
  EXPECT_NEAR(std::sqrt(sum2 / n), expected, 0.1 * expected);
}

TEST(PathNoiseTest, RngIsPortable) {
  // SplitMix64 reference outputs for seed 0 (fixed by the algorithm, not the library).
  NoiseRng rng(0);
  EXPECT_EQ(rng.NextU64(), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(rng.NextU64(), 0x6E789E6AA1B965F4ULL);
  NoiseRng u(42);
  for (int i = 0; i < 1000; ++i) {
    const double x = u.NextUniform();
    ASSERT_GT(x, 0.0);
    ASSERT_LT(x, 1.0);
  }
}

TEST(PathNoiseTest, RejectsNegativeMagnitudes) {
  const Route route(test::StraightPoints(50), {});
  PathNoise noise;
  noise.jitter_sigma_m = -0.1;
  try {
    ComputeNoisyNavigationPath(route, {0, 0, 0}, 0, 4, 10, noise, 0);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "noise.jitter_sigma_m: -0.1 must be finite and >= 0");
  }
}

}  // namespace
}  // namespace sng

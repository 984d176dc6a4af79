#include "pdm/polyline.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace sng::pdm {
namespace {

Points2 Line(int n, double step = 1.0) {  // along +x
  Points2 p(n, 2);
  for (int i = 0; i < n; ++i) p.row(i) << step * i, 0.0;
  return p;
}

TEST(ProjectPoints, TableOfSizes) {
  for (int m : {2, 3, 65, 66, 200}) {
    for (int n : {0, 1, 3, 100}) {
      Points2 pts(n, 2);
      for (int i = 0; i < n; ++i) pts.row(i) << 0.37 * i * (m - 1) / std::max(n, 1), 0.5 - i % 2;
      const Projection out = ProjectPoints(pts, Line(m));
      ASSERT_EQ(out.s.size(), n);
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(out.s(i), pts(i, 0), 1e-12) << m << " " << i;
        EXPECT_NEAR(out.lateral(i), pts(i, 1), 1e-12) << m << " " << i;
      }
    }
  }
}

TEST(ProjectPoints, ClampsToTheEndsAndSignsTheOffset) {
  Points2 pts(3, 2);
  pts << -2.0, 1.0, 12.0, -1.0, 5.0, 0.0;
  const Projection out = ProjectPoints(pts, Line(11));
  EXPECT_DOUBLE_EQ(out.s(0), 0.0);
  EXPECT_DOUBLE_EQ(out.lateral(0), std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(out.s(1), 10.0);
  EXPECT_DOUBLE_EQ(out.lateral(1), -std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(out.lateral(2), 0.0);
}

TEST(ProjectPoints, DuplicateVerticesAndPoints) {
  Points2 line(4, 2);
  line << 0, 0, 1, 0, 1, 0, 2, 0;  // a zero-length segment in the middle
  Points2 pts(2, 2);
  pts << 1.5, 0.5, 1.5, 0.5;
  const Projection out = ProjectPoints(pts, line);
  EXPECT_DOUBLE_EQ(out.s(0), 1.5);
  EXPECT_EQ(out.s(0), out.s(1));
  EXPECT_EQ(out.lateral(0), out.lateral(1));
}

TEST(ProjectPoints, NanPointGivesNanAndBadPolylineThrows) {
  Points2 pts(2, 2);
  pts << std::numeric_limits<double>::quiet_NaN(), 0.0, 1.0, 1.0;
  for (int m : {5, 100}) {
    const Projection out = ProjectPoints(pts, Line(m));
    EXPECT_TRUE(std::isnan(out.s(0)));
    EXPECT_TRUE(std::isnan(out.lateral(0)));
    EXPECT_DOUBLE_EQ(out.s(1), 1.0);
  }
  EXPECT_THROW(ProjectPoints(pts, Line(1)), std::invalid_argument);
  EXPECT_THROW(ProjectPoints(pts, Line(0)), std::invalid_argument);
}

}  // namespace
}  // namespace sng::pdm

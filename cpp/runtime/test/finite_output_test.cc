#include "runtime/finite_output.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace sng {
namespace runtime {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

PlannerOutput ValidOutput() {
  PlannerOutput out;
  out.valid = true;
  out.status = PlanStatus::kOk;
  out.origin_x = 1;
  out.poses = {{1, 0, 0, 0.5}, {2, 0, 0, 1.0}};
  out.sng_valid = true;
  out.sng.path.points = {{1.0, 0.0}, {2.0, 0.0}};
  out.sng.path.spacing_m = 1.0;
  return out;
}

TEST(FiniteOutputTest, FiniteOutputIsLeftAlone) {
  PlannerOutput out = ValidOutput();
  EXPECT_FALSE(MakeOutputFinite(&out));
  EXPECT_TRUE(out.valid);
  EXPECT_EQ(out.poses.size(), 2u);
  EXPECT_TRUE(out.reason.empty());
  PlannerOutput empty;  // no poses, no SNG
  EXPECT_FALSE(MakeOutputFinite(&empty));
}

TEST(FiniteOutputTest, NonFinitePoseDropsThePlanWithItsReason) {
  for (double TimedPose::*field : {&TimedPose::x, &TimedPose::y, &TimedPose::yaw, &TimedPose::t}) {
    PlannerOutput out = ValidOutput();
    out.poses[1].*field = kInf;
    EXPECT_TRUE(MakeOutputFinite(&out));
    EXPECT_FALSE(out.valid);
    EXPECT_EQ(out.status, PlanStatus::kModelError);
    EXPECT_TRUE(out.poses.empty());
    EXPECT_NE(out.reason.find("plan not finite (poses[1]."), std::string::npos) << out.reason;
    EXPECT_NE(out.reason.find("published empty"), std::string::npos);
    EXPECT_TRUE(out.sng_valid);  // the SNG was fine
  }
}

TEST(FiniteOutputTest, InvalidOutputKeepsStatusAndGainsTheReason) {
  PlannerOutput out = ValidOutput();
  out.valid = false;
  out.status = PlanStatus::kInvalidInput;
  out.reason = "image rejected: x";
  out.origin_y = std::nan("");
  EXPECT_TRUE(MakeOutputFinite(&out));
  EXPECT_EQ(out.status, PlanStatus::kInvalidInput);
  EXPECT_EQ(out.origin_y, 0.0);
  EXPECT_EQ(out.reason, "image rejected: x; plan not finite (origin_y = nan): published empty");
}

TEST(FiniteOutputTest, NonFiniteSngInvalidatesItAndThePlan) {
  PlannerOutput out = ValidOutput();
  out.sng.path.points[1].y() = -kInf;
  EXPECT_TRUE(MakeOutputFinite(&out));
  EXPECT_FALSE(out.sng_valid);
  EXPECT_FALSE(out.valid);
  EXPECT_TRUE(out.poses.empty());
  EXPECT_NE(out.reason.find("SNG not finite (sng.path[1].y = -inf)"), std::string::npos)
      << out.reason;
  out = ValidOutput();
  out.sng.tbt.time_s = kInf;
  EXPECT_TRUE(MakeOutputFinite(&out));
  EXPECT_NE(out.reason.find("sng.current_time"), std::string::npos);
  out = ValidOutput();
  out.sng_valid = false;  // not published: not checked
  out.sng.localization.s = kInf;
  EXPECT_FALSE(MakeOutputFinite(&out));
}

}  // namespace
}  // namespace runtime
}  // namespace sng

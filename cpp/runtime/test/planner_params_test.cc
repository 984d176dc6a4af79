#include "runtime/planner_params.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace sng {
namespace runtime {
namespace {

TEST(PlannerParamsTest, DefaultsAreValid) { EXPECT_NO_THROW(ValidatePlannerParams({})); }

TEST(PlannerParamsTest, EmptyTextKeepsDefaults) {
  const PlannerParams p = ParsePlannerParams("", "empty");
  EXPECT_EQ(p.channel_trajectory, "TRAJECTORY");
  EXPECT_DOUBLE_EQ(p.rate_hz, 10.0);
}

TEST(PlannerParamsTest, ParsesKeysCommentsAndDuplicates) {
  const PlannerParams p = ParsePlannerParams(
      "# comment\n  rate_hz = 20 # trailing\n\nchannel_route=R2\nrate_hz = 5\n"
      "require_objects = false\nnum_threads = 1\n",
      "cfg");
  EXPECT_DOUBLE_EQ(p.rate_hz, 5.0);  // the last duplicate wins
  EXPECT_EQ(p.channel_route, "R2");
  EXPECT_FALSE(p.require_objects);
  EXPECT_EQ(p.num_threads, 1);
}

TEST(PlannerParamsTest, FormatRoundTrips) {
  PlannerParams p;
  p.lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  p.comfortable_decel_mps2 = 1.0 / 3.0;
  const PlannerParams q = ParsePlannerParams(FormatPlannerParams(p), "formatted");
  EXPECT_EQ(FormatPlannerParams(q), FormatPlannerParams(p));
}

TEST(PlannerParamsTest, BadValuesNameKeyAndValue) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"rate_hz = nan", "rate_hz"},
      {"rate_hz = 0", "rate_hz"},
      {"rate_hz = fast", "'fast'"},
      {"trigger = sometimes", "trigger"},
      {"model_optimize = 2", "model_optimize"},
      {"num_threads = 1.5", "num_threads"},
      {"num_threads = 0", "num_threads"},
      {"require_objects = maybe", "require_objects"},
      {"colour = red", "unknown key 'colour'"},
      {"just words", "cfg:1"},
      {"channel_sng = ", "channel_sng"},
      {"comfortable_decel_mps2 = 9\nemergency_decel_mps2 = 8", "comfortable_decel_mps2"},
      {"max_image_age_ms = -1", "max_image_age_ms"},
  };
  for (const auto& [text, want] : cases) {
    try {
      ParsePlannerParams(text, "cfg");
      FAIL() << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(LoadPlannerParams("/nonexistent/planner.cfg"), std::invalid_argument);
}

}  // namespace
}  // namespace runtime
}  // namespace sng

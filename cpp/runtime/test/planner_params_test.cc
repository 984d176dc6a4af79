#include "runtime/planner_params.h"

#include <gtest/gtest.h>

#include <cstdlib>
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
      {"max_route_points = 1", "max_route_points: expected [2, 10000000], got 1"},
      {"max_route_maneuvers = -1", "max_route_maneuvers"},
      {"max_objects = 2000000", "max_objects"},
      {"max_image_bytes = 0", "max_image_bytes"},
      {"max_image_pixels = 1e12", "max_image_pixels"},
      {"max_abs_coordinate_m = inf", "max_abs_coordinate_m"},
      {"max_abs_speed_mps = 0", "max_abs_speed_mps"},
      {"max_abs_accel_mps2 = -5", "max_abs_accel_mps2"},
      {"max_abs_yaw_rate_radps = nan", "max_abs_yaw_rate_radps"},
      {"max_object_size_m = 1e4", "max_object_size_m"},
      {"lcm_recv_buf_bytes = -1", "lcm_recv_buf_bytes"},
      {"lcm_queue_capacity = 0", "lcm_queue_capacity"},
      {"guard_enabled = yes", "guard_enabled: expected true or false, got 'yes'"},
      {"guard_follow_model_speed = 2", "guard_follow_model_speed"},
      {"guard_corridor_chords = yes", "guard_corridor_chords"},
      {"guard_corridor_m = 0", "guard_corridor_m: expected (0, 50], got 0"},
      {"guard_max_speed_mps = 100", "guard_max_speed_mps"},
      {"guard_max_lateral_accel_mps2 = nan", "guard_max_lateral_accel_mps2"},
      {"guard_curve_decel_mps2 = 0", "guard_curve_decel_mps2"},
      {"guard_lead_margin_m = -0.1", "guard_lead_margin_m"},
      {"guard_return_min_m = 0", "guard_return_min_m"},
      {"guard_return_time_s = inf", "guard_return_time_s"},
      {"guard_stop_margin_m = -1", "guard_stop_margin_m"},
      {"guard_idm_min_gap_m = -1", "guard_idm_min_gap_m"},
      {"guard_idm_time_headway_s = 11", "guard_idm_time_headway_s"},
      {"guard_idm_max_accel_mps2 = 0", "guard_idm_max_accel_mps2"},
      {"guard_idm_comfort_decel_mps2 = 0", "guard_idm_comfort_decel_mps2"},
      {"guard_idm_exponent = 0", "guard_idm_exponent"},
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

TEST(PlannerParamsTest, GuardKeysRoundTrip) {
  const PlannerParams p = ParsePlannerParams(
      "guard_enabled = false\nguard_corridor_m = 2.25\nguard_corridor_chords = false\n"
      "guard_max_speed_mps = 8.5\n"
      "guard_idm_time_headway_s = 0\nguard_idm_exponent = 2\n",
      "cfg");
  EXPECT_FALSE(p.guard_enabled);
  EXPECT_DOUBLE_EQ(p.guard_corridor_m, 2.25);
  EXPECT_FALSE(p.guard_corridor_chords);
  EXPECT_DOUBLE_EQ(p.guard_max_speed_mps, 8.5);
  EXPECT_DOUBLE_EQ(p.guard_idm_time_headway_s, 0.0);
  const std::string text = FormatPlannerParams(p);
  for (const char* key :
       {"guard_enabled = false", "guard_corridor_m = 2.25",
        "guard_max_lateral_accel_mps2 = ", "guard_curve_decel_mps2 = ", "guard_lead_margin_m = ",
        "guard_return_min_m = ", "guard_follow_model_speed = true", "guard_corridor_chords = false",
        "guard_return_time_s = ", "guard_stop_margin_m = ", "guard_idm_min_gap_m = ",
        "guard_idm_max_accel_mps2 = ", "guard_idm_comfort_decel_mps2 = ",
        "guard_idm_exponent = 2"}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  EXPECT_EQ(FormatPlannerParams(ParsePlannerParams(text, "again")), text);
  EXPECT_TRUE(PlannerParams().guard_enabled);
}

TEST(PlannerParamsTest, SmoothingKeysRoundTripAndAreRangeChecked) {
  EXPECT_TRUE(PlannerParams().smooth_model_plan);
  const PlannerParams p =
      ParsePlannerParams("smooth_model_plan = false\nsmooth_max_deviation_m = 0.25\n", "cfg");
  EXPECT_FALSE(p.smooth_model_plan);
  EXPECT_DOUBLE_EQ(p.smooth_max_deviation_m, 0.25);
  const std::string text = FormatPlannerParams(p);
  EXPECT_NE(text.find("smooth_model_plan = false"), std::string::npos) << text;
  EXPECT_EQ(FormatPlannerParams(ParsePlannerParams(text, "again")), text);
  for (const char* bad : {"smooth_max_deviation_m = 0", "smooth_max_deviation_m = 11"}) {
    try {
      ParsePlannerParams(bad, "cfg");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("smooth_max_deviation_m"), std::string::npos)
          << e.what();
    }
  }
}

TEST(PlannerParamsTest, LimitsRoundTripThroughTheConfigFormat) {
  const PlannerParams p = ParsePlannerParams(
      "max_route_points = 12\nmax_image_bytes = 1000\nmax_abs_speed_mps = 55.5\n"
      "lcm_recv_buf_bytes = 0\n",
      "cfg");
  EXPECT_EQ(p.max_route_points, 12);
  EXPECT_EQ(p.max_image_bytes, 1000);
  EXPECT_DOUBLE_EQ(p.max_abs_speed_mps, 55.5);
  const std::string text = FormatPlannerParams(p);
  for (const char* key :
       {"max_route_points = 12", "max_route_maneuvers = ", "max_objects = ", "max_image_pixels = ",
        "max_abs_coordinate_m = ", "max_abs_yaw_rate_radps = ", "max_object_size_m = ",
        "lcm_recv_buf_bytes = 0"}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  EXPECT_EQ(FormatPlannerParams(ParsePlannerParams(text, "again")), text);
}

TEST(PlannerParamsTest, EffectiveLcmUrlAddsTheReceiveBuffer) {
  PlannerParams p;
  p.lcm_url = "udpm://239.255.76.67:7700?ttl=0";
  EXPECT_EQ(EffectiveLcmUrl(p), "udpm://239.255.76.67:7700?ttl=0&recv_buf_size=8388608");
  p.lcm_url = "udpm://239.255.76.67:7700";
  EXPECT_EQ(EffectiveLcmUrl(p), "udpm://239.255.76.67:7700?recv_buf_size=8388608");
  p.lcm_url = "udpm://239.255.76.67:7700?recv_buf_size=1000";  // the URL's own wins
  EXPECT_EQ(EffectiveLcmUrl(p), p.lcm_url);
  p.lcm_url = "memq://";  // not UDP: nothing to size
  EXPECT_EQ(EffectiveLcmUrl(p), "memq://");
  p.lcm_url = "udpm://239.255.76.67:7700?ttl=0";
  p.lcm_recv_buf_bytes = 0;  // the OS default
  EXPECT_EQ(EffectiveLcmUrl(p), p.lcm_url);
  p.lcm_url.clear();
  p.lcm_recv_buf_bytes = 4096;
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(EffectiveLcmUrl(p), "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4096");
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7801?ttl=0", 1);
  EXPECT_EQ(EffectiveLcmUrl(p), "udpm://239.255.76.67:7801?ttl=0&recv_buf_size=4096");
  unsetenv("LCM_DEFAULT_URL");
}

}  // namespace
}  // namespace runtime
}  // namespace sng

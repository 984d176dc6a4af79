#include "runtime/planner.h"

#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "features/feature_builder.h"
#include "features/plan_smoothing.h"
#include "runtime/collision_check.h"
#include "runtime/fallback.h"
#include "runtime/finite_output.h"
#include "runtime/guard.h"
#include "runtime/ring_prediction.h"

namespace sng {
namespace runtime {

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

template <typename T>
double AgeMs(const Latest<T>& in, int64_t now_utime) {
  return in.received() ? static_cast<double>(now_utime - in.receive_utime) * 1e-3 : -1.0;
}

std::string Fmt(double v, int precision = 1) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(precision);
  os << v;
  return os.str();
}

// Checks one input; returns the status and reason that stop the cycle, if any.
template <typename T>
std::optional<std::pair<PlanStatus, std::string>> CheckInput(const Latest<T>& in,
                                                             const std::string& name,
                                                             const std::string& channel,
                                                             double age_ms, double max_age_ms,
                                                             PlanStatus invalid_status) {
  if (!in.received()) {
    return std::make_pair(
        invalid_status == PlanStatus::kNoRoute ? PlanStatus::kNoRoute : PlanStatus::kStaleInput,
        "no " + name + " received on " + channel);
  }
  if (!in.value) return std::make_pair(invalid_status, name + " rejected: " + in.error);
  if (max_age_ms > 0 && age_ms > max_age_ms) {
    return std::make_pair(PlanStatus::kStaleInput, name + " is stale: " + Fmt(age_ms) +
                                                       " ms old (max " + Fmt(max_age_ms) + ")");
  }
  return std::nullopt;
}

static_assert(
    static_cast<int>(LightState::kUnknown) == static_cast<int>(features::LightColor::kUnknown) &&
        static_cast<int>(LightState::kRed) == static_cast<int>(features::LightColor::kRed) &&
        static_cast<int>(LightState::kYellow) == static_cast<int>(features::LightColor::kYellow) &&
        static_cast<int>(LightState::kGreen) == static_cast<int>(features::LightColor::kGreen),
    "LightState and features::LightColor are both traffic_light_t.STATE_*");

// The light channels' input: each light's stop-line centre and state.
std::vector<features::LightObservation> LightObservations(const TrafficLightList& lights) {
  std::vector<features::LightObservation> obs;
  obs.reserve(lights.lights.size());
  for (const TrafficLight& l : lights.lights) {
    obs.push_back({l.x, l.y, static_cast<features::LightColor>(static_cast<int>(l.state))});
  }
  return obs;
}

// "red light" / "yellow light": the first words of the reason the light rule gives.
std::string LightName(LightState state) {
  return state == LightState::kRed ? "red light" : "yellow light";
}

// An invalid output; with a known ego, its poses brake straight ahead at the comfortable rate.
void MarkInvalid(PlannerOutput* out, PlanStatus status, const std::string& reason,
                 const std::optional<EgoState>& ego, const PlannerParams& params, int num_poses) {
  out->valid = false;
  out->status = status;
  out->reason = reason;
  out->poses.clear();
  if (ego) {
    try {
      out->poses = BrakeAlongPath({}, ego->vx, params.comfortable_decel_mps2, PlanTimes(num_poses));
    } catch (const std::invalid_argument& e) {
      out->reason += std::string("; no braking plan: ") + e.what();
    }
  }
}

// The pass rule's decision (guard.h, docs/guard.md "Passing a standing object"): tracks the
// object standing in the route's lane ahead in `next`. A pass where the route's lanes name a lane
// on the left from the ego to the pass's end and no red or yellow light (`light`) nor the
// destination comes before that end: it starts once the object has stood guard_pass_wait_s and
// the lane is free; until then the guard waits for it, its nose guard_pass_standoff_m behind the
// object (room for the lane change), unless the ego is already closer.
struct PassDecision {
  std::optional<PassProfile> pass;    // start this pass now
  std::optional<double> wait_stop_s;  // else: wait, stopping before this route arc length
  std::string why;                    // the reason of either
};

PassDecision DecidePass(const PlannerInputs& in, const PlannerParams& params,
                        const PlannerState& state, const RouteInput& route,
                        const RouteWindow& window, const EgoState& ego, const ObjectList& objects,
                        double s_ego, const std::optional<LightStop>& light, double horizon_s,
                        PlannerState* next) {
  PassDecision out;
  const std::optional<ObjectAhead> ahead =
      FirstObjectAhead(window, objects, ego, params, params.guard_pass_range_m);
  // Standing is timed on the object list's clock (object_list_t.utime, when it was perceived),
  // not the planner's: in a simulation or a replay that runs faster or slower than real time the
  // object stands as long as the world says. A record survives guard_pass_hold_s without a
  // sighting (a missed detection, a noisy speed).
  const int64_t seen_utime = objects.utime;
  const bool held =
      state.standing && static_cast<double>(seen_utime - state.standing->seen_utime) <=
                            params.guard_pass_hold_s * 1e6;
  if (!ahead || !(std::fabs(ahead->speed_mps) < params.guard_pass_max_speed_mps)) {
    if (held) next->standing = state.standing;
    return out;
  }
  const int64_t since =
      held && state.standing->id == ahead->id ? state.standing->since_utime : seen_utime;
  next->standing = StandingObject{ahead->id, since, seen_utime};
  const double stood_s = static_cast<double>(seen_utime - since) * 1e-6;
  const auto& lanes = in.route_lanes.value;
  if (!lanes || lanes->route_id != route.route_id || !(window.ahead_m() > 0)) return out;
  PassProfile pass = MakePassProfile(*ahead, s_ego, 0.0, route.route_id, params);
  pass.offset_m = LeftLaneAlong(*lanes, s_ego, pass.b1);
  if (!(pass.offset_m > 0) || pass.b1 >= route.destination_s || (light && light->s < pass.b1)) {
    return out;
  }
  // The tail of a queue is not passed: another object stands in the route's lane from the
  // object's front to guard_pass_queue_gap_m past the pass's end.
  ObjectList rest = objects;
  for (size_t skip = ahead->index;;) {
    rest.objects.erase(rest.objects.begin() + static_cast<std::ptrdiff_t>(skip));
    const std::optional<ObjectAhead> next_ahead = FirstObjectAhead(
        window, rest, ego, params, pass.b1 + params.guard_pass_queue_gap_m - s_ego);
    if (!next_ahead) break;
    if (std::fabs(next_ahead->speed_mps) < params.guard_pass_max_speed_mps) return out;
    skip = next_ahead->index;
  }
  const std::string what = "object " + std::to_string(ahead->id) + " standing " + Fmt(stood_s) +
                           " s in the route's lane " + Fmt(ahead->gap_m) + " m ahead";
  bool lane_free = false;
  if (stood_s >= params.guard_pass_wait_s) {
    const RouteWindow around = MakeRouteWindow(*route.route, s_ego, window.ahead_m(),
                                               params.guard_pass_clear_behind_m + 10.0);
    lane_free = PassLaneFree(around, objects, ego, pass, ahead->id, params, horizon_s);
    if (lane_free) {
      out.pass = pass;
      out.why = "passing " + what;
      return out;
    }
  }
  if (ahead->gap_m > params.guard_pass_standoff_m) {
    // the nose stops guard_pass_standoff_m behind the object (PlanGuard's stop margin added)
    out.wait_stop_s = ahead->s_rear - params.guard_pass_standoff_m + params.guard_stop_margin_m;
    out.why = "waiting to pass " + what +
              (stood_s < params.guard_pass_wait_s ? "" : " (the lane on the left is not free)");
  }
  return out;
}

// [m] the nose this far past a roundabout's entry is on the ring: the ring-entry rule ends, its
// cars are no longer predicted along it (ring_prediction.h)
constexpr double kRingEntryPastM = 2.0;

// The ring-entry rule (PlannerParams::guard_ring_unstick_s): true when the guard drives this
// cycle because the model has stood at the entry of `ring` for that long, or the guard is
// already entering for it (until the nose is past the entry); the reason goes into *rejected.
// nose_s: the front bumper's route arc length. next->ring_wait: what to keep (reset by the caller).
bool RingEntryRule(const PlannerParams& params, const PlannerState& state, const RouteInput& route,
                   const Ring* ring, const EgoState& ego, double nose_s,
                   const std::vector<TimedPose>& model_plan, PlannerState* next,
                   std::string* rejected) {
  if (ring == nullptr || !(params.guard_ring_unstick_s > 0.0)) return false;
  constexpr double kBeforeEntryM = 15.0;  // from here to kRingEntryPastM the nose is waiting
  constexpr double kPastEntryM = kRingEntryPastM;
  constexpr double kStandingSpeedMps = 0.5, kStandingProgressM = 1.0;
  const double to_entry = ring->entry_s - nose_s;
  std::optional<RingWait> wait;
  if (state.ring_wait && state.ring_wait->route_id == route.route_id &&
      std::fabs(state.ring_wait->entry_s - ring->entry_s) < 1e-6) {
    wait = state.ring_wait;
  }
  auto say = [&](const std::string& why) {
    *rejected = rejected->empty() ? why : why + "; " + *rejected;
  };
  if (wait && wait->handed_over) {
    if (to_entry < -kPastEntryM) return false;  // in the ring: the model drives again
    next->ring_wait = wait;
    say("entering the roundabout, the model stood " +
        Fmt(static_cast<double>(ego.utime - wait->since_utime) * 1e-6) + " s at its entry");
    return true;
  }
  const std::vector<double> progress = PathProgress(model_plan);
  const bool standing = std::hypot(ego.vx, ego.vy) < kStandingSpeedMps &&
                        (progress.empty() || progress.back() < kStandingProgressM);
  if (!standing || to_entry > kBeforeEntryM || to_entry < -kPastEntryM) return false;
  if (!wait || ego.utime < wait->since_utime) {
    wait = RingWait{route.route_id, ring->entry_s, ego.utime, false};
  }
  const double stood_s = static_cast<double>(ego.utime - wait->since_utime) * 1e-6;
  wait->handed_over = stood_s >= params.guard_ring_unstick_s;
  next->ring_wait = wait;
  if (!wait->handed_over) return false;
  say("model plan stands " + Fmt(stood_s) + " s at the roundabout entry " + Fmt(to_entry) +
      " m ahead");
  return true;
}

}  // namespace

std::vector<double> PlanTimes(int num_poses) {
  std::vector<double> t(static_cast<size_t>(std::max(0, num_poses)));
  for (size_t k = 0; k < t.size(); ++k) t[k] = 0.5 * static_cast<double>(k + 1);
  return t;
}

// Plan() without the last guard (MakeOutputFinite).
static PlannerOutput PlanUnchecked(const PlannerInputs& in, const PlannerParams& params,
                                   const PlannerState& state, TrajectoryModel* model) {
  if (model == nullptr) throw std::logic_error("Plan: model is null");
  const ModelMetadata& meta = model->metadata();
  PlannerOutput out;
  out.utime = in.now_utime;
  out.next_state = state;
  out.ego_state_age_ms = AgeMs(in.ego_state, in.now_utime);
  out.route_age_ms = AgeMs(in.route, in.now_utime);
  out.image_age_ms = AgeMs(in.image, in.now_utime);
  out.objects_age_ms = AgeMs(in.objects, in.now_utime);
  out.traffic_lights_age_ms = AgeMs(in.traffic_lights, in.now_utime);

  // ---- guards: every required input present, accepted and fresh
  std::optional<EgoState> ego;
  if (in.ego_state.value) ego = in.ego_state.value;
  auto stop = [&](PlanStatus status, const std::string& reason) {
    MarkInvalid(&out, status, reason, ego, params, meta.num_poses);
    return out;
  };
  if (auto bad =
          CheckInput(in.ego_state, "ego_state", params.channel_ego_state, out.ego_state_age_ms,
                     params.max_ego_state_age_ms, PlanStatus::kInvalidInput)) {
    ego.reset();  // a stale pose is not a place to brake from
    return stop(bad->first, bad->second);
  }
  out.ego_state_utime = ego->utime;
  out.origin_x = ego->x;
  out.origin_y = ego->y;
  out.origin_yaw = ego->yaw;
  if (auto bad = CheckInput(in.route, "route", params.channel_route, out.route_age_ms,
                            params.max_route_age_ms, PlanStatus::kNoRoute)) {
    return stop(bad->first, bad->second);
  }
  const RouteInput& route = *in.route.value;
  out.route_utime = route.utime;
  if (auto bad = CheckInput(in.image, "image", params.channel_image, out.image_age_ms,
                            params.max_image_age_ms, PlanStatus::kInvalidInput)) {
    return stop(bad->first, bad->second);
  }
  out.image_utime = in.image.value->utime;
  if (meta.reads_front_narrow) {
    if (auto bad = CheckInput(in.image_front_narrow, "image_front_narrow",
                              params.channel_image_front_narrow,
                              AgeMs(in.image_front_narrow, in.now_utime), params.max_image_age_ms,
                              PlanStatus::kInvalidInput)) {
      return stop(bad->first, bad->second);
    }
  }
  const ObjectList no_objects;
  const ObjectList* objects = &no_objects;
  if (params.require_objects || in.objects.received()) {
    if (auto bad = CheckInput(in.objects, "objects", params.channel_objects, out.objects_age_ms,
                              params.max_objects_age_ms, PlanStatus::kInvalidInput)) {
      return stop(bad->first, bad->second);
    }
    objects = &*in.objects.value;
    out.objects_utime = objects->utime;
  }

  // ---- SNG: the feature builder's navigation (the same code as training and evaluation)
  auto t0 = Clock::now();
  features::FeatureConfig feature_config = FeatureConfigOf(meta);
  feature_config.sng.off_route_threshold_m = params.off_route_threshold_m;
  // The encoder is the model's (no copy): the builder lives for this cycle only.
  const features::FeatureBuilder builder(
      feature_config, std::shared_ptr<const TokenEncoder>(std::shared_ptr<const TokenEncoder>(),
                                                          &model->encoder()));
  const features::EgoMotion motion{ego->vx, ego->vy, ego->ax, ego->ay};
  const bool same_route = state.route_id == route.route_id && state.route_utime == route.utime;
  const std::optional<double> s_hint = same_route ? state.last_s : std::nullopt;
  try {
    out.sng = builder.Navigation(*route.route, Pose2{ego->x, ego->y, ego->yaw}, motion, s_hint, 0);
  } catch (const std::exception& e) {
    out.stages.push_back({"sng", MsSince(t0)});
    return stop(PlanStatus::kNoRoute, std::string("route unusable: ") + e.what());
  }
  out.sng_valid = true;
  out.next_state.route_id = route.route_id;
  out.next_state.route_utime = route.utime;
  out.next_state.last_s = out.sng.localization.s;
  out.stages.push_back({"sng", MsSince(t0)});
  if (out.sng.localization.off_route) {
    return stop(PlanStatus::kOffRoute, "ego is off the route: lateral offset " +
                                           Fmt(out.sng.localization.lateral_offset, 2) +
                                           " m (max " + Fmt(params.off_route_threshold_m, 2) + ")");
  }

  // ---- model inputs (features::FeatureBuilder: one definition with training and evaluation)
  ModelInputs mi;
  t0 = Clock::now();
  try {
    mi.image = builder.Image(*in.image.value);
  } catch (const std::exception& e) {
    out.stages.push_back({"preprocess", MsSince(t0)});
    return stop(PlanStatus::kInvalidInput, std::string("image rejected: ") + e.what());
  }
  try {
    if (meta.reads_front_narrow) {
      mi.image_front_narrow = builder.Image(*in.image_front_narrow.value);
    }
  } catch (const std::exception& e) {
    out.stages.push_back({"preprocess", MsSince(t0)});
    return stop(PlanStatus::kInvalidInput, std::string("image_front_narrow rejected: ") + e.what());
  }
  out.stages.push_back({"preprocess", MsSince(t0)});
  // A light list that is missing, rejected or stale is no light information (the model's light
  // channels and the guard's light rule alike).
  const bool lights_fresh = in.traffic_lights.value.has_value() &&
                            out.traffic_lights_age_ms <= params.max_traffic_lights_age_ms;
  // This cycle's lights: the fresh list and the red and yellow lights a recognition missed
  // (HoldMissedLights); what the model's light channels and the guard's light rule both read,
  // held whether or not the guard is on.
  std::optional<TrafficLightList> lights_now;
  out.next_state.held_lights.clear();
  if (lights_fresh) {
    // Timed on the lists' own clock (when the lights were recognised), not on the planner's:
    // a replay or a simulation running faster than real time holds a light as long in its time.
    const int64_t list_utime = in.traffic_lights.value->utime;
    lights_now =
        HoldMissedLights(*in.traffic_lights.value, list_utime, state.held_lights, list_utime,
                         params.guard_light_hold_ms, &out.next_state.held_lights);
  }
  t0 = Clock::now();
  try {
    builder.EncodeNavigation(out.sng, &mi);
    mi.ego = features::FeatureBuilder::EgoChannels(motion);
    if (meta.reads_lights) {
      std::optional<std::vector<features::LightObservation>> obs;
      if (lights_now) obs = LightObservations(*lights_now);
      const std::array<float, features::kLightChannels> c =
          builder.Lights(*route.route, out.sng.localization.s, obs ? &*obs : nullptr);
      mi.lights.assign(c.begin(), c.end());
    }
  } catch (const std::exception& e) {
    out.stages.push_back({"tokenize", MsSince(t0)});
    return stop(PlanStatus::kInvalidInput, std::string("model inputs rejected: ") + e.what());
  }
  out.stages.push_back({"tokenize", MsSince(t0)});

  // ---- model
  t0 = Clock::now();
  ModelPlan plan;
  try {
    plan = model->Predict(mi);
  } catch (const std::exception& e) {
    out.stages.push_back({"model", MsSince(t0)});
    return stop(PlanStatus::kModelError, std::string("model inference failed: ") + e.what());
  }
  out.stages.push_back({"model", MsSince(t0)});
  const std::vector<double> times = PlanTimes(static_cast<int>(plan.size()));
  std::vector<TimedPose> poses(plan.size());
  for (size_t k = 0; k < plan.size(); ++k) {
    for (double v : plan[k]) {
      if (!std::isfinite(v)) {
        return stop(PlanStatus::kModelError,
                    "model output is not finite at pose " + std::to_string(k));
      }
    }
    // Finite but absurd (1e308) would overflow the collision check and the braking path.
    if (std::fabs(plan[k][0]) > params.max_abs_coordinate_m ||
        std::fabs(plan[k][1]) > params.max_abs_coordinate_m) {
      return stop(PlanStatus::kModelError, "model output at pose " + std::to_string(k) +
                                               " is beyond max_abs_coordinate_m " +
                                               Fmt(params.max_abs_coordinate_m, 0) + " m");
    }
  }
  // ---- the model's plan smoothed (features/plan_smoothing.h; the evaluation's model planner
  // does the same): what the checks, the guard and the car see
  if (params.smooth_model_plan) {
    features::PlanSmoothingParams sp;
    sp.max_deviation_m = params.smooth_max_deviation_m;
    try {
      plan = features::SmoothPlan(plan, times, mi.ego[0], mi.ego[1], sp).poses;  // vx, vy
    } catch (const std::exception& e) {
      return stop(PlanStatus::kModelError, std::string("plan smoothing failed: ") + e.what());
    }
  }
  for (size_t k = 0; k < plan.size(); ++k) {
    poses[k] = TimedPose{plan[k][0], plan[k][1], plan[k][2], times[k]};
  }

  // ---- the roundabout ahead, if any: until the ego's nose is kRingEntryPastM past its entry
  // (ring_prediction.h), its ring's cars are crossing traffic, predicted along the ring in every
  // check; on the ring they move with the ego and keep constant velocity (a car ahead that
  // leaves by the ego's exit would otherwise be predicted on around the ring, away from it)
  std::optional<Ring> ring;
  if (params.ring_prediction) {
    try {
      ring = RingAhead(*route.route, out.sng.localization.s, params.ring_reach_m, params);
    } catch (const std::exception&) {
      ring.reset();  // no ring: constant velocity for every object, as without the prediction
    }
  }
  const double nose_s = out.sng.localization.s + RearAxleToNoseM(params);  // route arc length
  const Ring* ring_ptr = ring && nose_s <= ring->entry_s + kRingEntryPastM ? &*ring : nullptr;

  // ---- checks of the model's plan: collision (FCL), and with the guard the route corridor
  t0 = Clock::now();
  const std::optional<PlanCollision> hit =
      CheckPlanCollision(poses, *ego, *objects, params, ring_ptr);
  out.stages.push_back({"collision", MsSince(t0)});
  std::string rejected;  // why the model's plan is not driven; empty = it is
  if (hit) {
    const ObjectState& obj = objects->objects[hit->object_index];
    out.collision_object_id = obj.id;
    rejected =
        "model plan collides with object " + std::to_string(obj.id) + " at t=" + Fmt(hit->t) + " s";
  }
  std::optional<RouteWindow> window;
  if (params.guard_enabled) {
    t0 = Clock::now();
    try {
      window = MakeRouteWindow(*route.route, out.sng.localization.s,
                               GuardReachM(ego->vx, params, times.empty() ? 0.0 : times.back()));
      const CorridorCheck corridor = CheckCorridor(
          poses, *ego, *window, params, params.guard_corridor_chords ? meta.path_spacing_m : 0.0,
          out.sng.localization.lateral_offset);
      out.model_offset_m = corridor.max_offset_m;
      if (corridor.leaves && rejected.empty()) {
        rejected = "model plan leaves the route corridor: pose " + std::to_string(corridor.pose) +
                   " is " + Fmt(corridor.offset_m, 2) + " m from the centerline (max " +
                   Fmt(corridor.allowed_m, 2) + ")";
      }
      // The light rule, on this cycle's lights (lights_now: above, with the model's channels).
      if (params.guard_lights && lights_now) {
        out.light_stop = FirstLightStop(*window, *lights_now, ego->vx, params);
        if (out.light_stop && rejected.empty() &&
            PlanPassesStopLine(poses, *ego, *window, out.light_stop->s, params)) {
          rejected = LightName(out.light_stop->state) +
                     ": model plan passes the stop line of light " +
                     std::to_string(out.light_stop->light_id) + " " + Fmt(out.light_stop->ahead_m) +
                     " m ahead";
        }
      }
    } catch (const std::exception& e) {
      window.reset();
      out.light_stop.reset();
      rejected += std::string(rejected.empty() ? "" : "; ") + "no route window: " + e.what();
    }
    out.stages.push_back({"corridor", MsSince(t0)});
  }
  // ---- the pass rule (guard on, a route_lanes_t of this route): a standing object in the
  // route's lane is passed in the lane on its left; a pass under way is driven to its end
  std::optional<PassProfile> pass;
  std::optional<double> pass_wait_stop_s;
  out.next_state.standing.reset();
  out.next_state.pass.reset();
  out.next_state.ring_wait.reset();
  if (window && params.guard_pass) {
    const double s_ego = out.sng.localization.s;
    std::string why;
    if (state.pass && state.pass->route_id == route.route_id && s_ego < state.pass->b1) {
      pass = state.pass;
      why = "passing object " + std::to_string(pass->object_id);
    } else {
      PassDecision d =
          DecidePass(in, params, state, route, *window, *ego, *objects, s_ego, out.light_stop,
                     times.empty() ? 0.0 : times.back(), &out.next_state);
      pass = d.pass;
      pass_wait_stop_s = d.wait_stop_s;
      why = d.why;
    }
    out.next_state.pass = pass;
    if (pass) {
      why += ", in the lane on the left (" + Fmt(pass->offset_m, 2) + " m) until " +
             Fmt(pass->b1 - s_ego) + " m ahead";
    }
    if (!why.empty()) rejected = why + (rejected.empty() ? "" : "; " + rejected);
  }
  // ---- the ring-entry rule (guard on): a model that stands at a roundabout's entry hands over
  // to the guard, which enters when its plan passes the check (the ring's cars along the ring)
  const bool unstick = window && !pass &&
                       RingEntryRule(params, state, route, ring ? &*ring : nullptr, *ego, nose_s,
                                     poses, &out.next_state, &rejected);
  if (rejected.empty()) {
    out.valid = true;
    out.status = PlanStatus::kOk;
    out.driver = Driver::kModel;
    out.poses = std::move(poses);
    return out;
  }

  // ---- the guard: lane keeping along the route with the IDM, unless it collides too
  std::vector<TimedPose> brake_path = poses;  // guard off: brake along the model's path
  if (window) {
    t0 = Clock::now();
    try {
      // The guard stops at the destination or before the light's stop line, the nearer.
      double stop_s =
          out.light_stop ? std::min(route.destination_s, out.light_stop->s) : route.destination_s;
      if (pass_wait_stop_s) stop_s = std::min(stop_s, *pass_wait_stop_s);
      // A pass does not follow the model's speed: the model stops behind what the guard passes.
      GuardPlan guard = PlanGuard(
          *window, out.sng.localization.lateral_offset, stop_s, *ego, *objects, params, times,
          params.guard_follow_model_speed && !pass && !unstick ? PathProgress(poses)
                                                               : std::vector<double>{},
          pass ? &*pass : nullptr);
      const std::optional<PlanCollision> guard_hit =
          CheckPlanCollision(guard.poses, *ego, *objects, params, ring_ptr);
      out.stages.push_back({"guard", MsSince(t0)});
      if (!guard_hit) {
        std::string reason = kGuardReasonPrefix + rejected +
                             (pass ? "; passing" : "; lane keeping") + " along the route at " +
                             Fmt(guard.desired_speed_mps) + " m/s";
        if (guard.lead_object_id) {
          out.guard_lead_object_id = guard.lead_object_id;
          reason += ", behind object " + std::to_string(*guard.lead_object_id) + " " +
                    Fmt(guard.lead_gap_m) + " m ahead";
        }
        if (out.light_stop && out.light_stop->s < route.destination_s) {
          reason += ", stopping for " + LightName(out.light_stop->state) + " " +
                    std::to_string(out.light_stop->light_id) + " " + Fmt(out.light_stop->ahead_m) +
                    " m ahead";
        }
        out.valid = true;
        out.status = PlanStatus::kFallbackBrake;
        out.driver = Driver::kGuard;
        out.reason = reason;
        out.poses = std::move(guard.poses);
        return out;
      }
      rejected += "; guard plan collides with object " +
                  std::to_string(objects->objects[guard_hit->object_index].id) +
                  " at t=" + Fmt(guard_hit->t) + " s";
      brake_path = std::move(guard.poses);
    } catch (const std::exception& e) {
      out.stages.push_back({"guard", MsSince(t0)});
      rejected += std::string("; guard failed: ") + e.what();
    }
  }

  // ---- braking along the path (the guard's when there is one, else the model's)
  t0 = Clock::now();
  std::string reason = kBrakeReasonPrefix + rejected + "; ";
  std::vector<TimedPose> brake =
      BrakeAlongPath(brake_path, ego->vx, params.comfortable_decel_mps2, times);
  std::optional<PlanCollision> brake_hit =
      CheckPlanCollision(brake, *ego, *objects, params, ring_ptr);
  if (!brake_hit) {
    reason += "comfortable braking at " + Fmt(params.comfortable_decel_mps2) + " m/s^2";
  } else {
    brake = BrakeAlongPath(brake_path, ego->vx, params.emergency_decel_mps2, times);
    brake_hit = CheckPlanCollision(brake, *ego, *objects, params, ring_ptr);
    reason += "emergency braking at " + Fmt(params.emergency_decel_mps2) + " m/s^2";
    if (brake_hit) {
      reason += " (collision still predicted at t=" + Fmt(brake_hit->t) + " s)";
    }
  }
  out.stages.push_back({"brake", MsSince(t0)});
  out.valid = true;
  out.status = PlanStatus::kFallbackBrake;
  out.driver = Driver::kBrake;
  out.reason = reason;
  out.poses = std::move(brake);
  return out;
}

PlannerOutput Plan(const PlannerInputs& in, const PlannerParams& params, const PlannerState& state,
                   TrajectoryModel* model) {
  PlannerOutput out = PlanUnchecked(in, params, state, model);
  MakeOutputFinite(&out);
  if (!out.valid) out.driver = Driver::kNone;
  return out;
}

const char* DriverName(Driver driver) {
  switch (driver) {
    case Driver::kNone: return "none";
    case Driver::kModel: return "model";
    case Driver::kGuard: return "guard";
    case Driver::kBrake: return "brake";
  }
  return "?";
}

}  // namespace runtime
}  // namespace sng

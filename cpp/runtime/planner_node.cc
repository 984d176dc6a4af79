#include "runtime/planner_node.h"

#include <chrono>
#include <cmath>
#include <new>
#include <stdexcept>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "runtime/wire_check.h"

namespace sng {
namespace runtime {

namespace {

template <typename Msg>
std::vector<uint8_t> Encode(const Msg& msg) {
  std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

const char* StatusName(PlanStatus s) {
  switch (s) {
    case PlanStatus::kUnknown: return "UNKNOWN";
    case PlanStatus::kOk: return "OK";
    case PlanStatus::kFallbackBrake: return "FALLBACK_BRAKE";
    case PlanStatus::kStaleInput: return "STALE_INPUT";
    case PlanStatus::kInvalidInput: return "INVALID_INPUT";
    case PlanStatus::kNoRoute: return "NO_ROUTE";
    case PlanStatus::kOffRoute: return "OFF_ROUTE";
    case PlanStatus::kModelError: return "MODEL_ERROR";
  }
  return "?";
}

// The reason without numbers that change every cycle (ages), for "log on change".
std::string ReasonKey(const std::string& reason) {
  std::string key;
  for (char c : reason) {
    if (!((c >= '0' && c <= '9') || c == '.')) key.push_back(c);
  }
  return key;
}

}  // namespace

// The node's model as Plan() sees it: forwards to the model and, when armed, keeps a copy of
// the inputs of a forward that succeeded (what the explainer is asked about).
class PlannerNode::InputsTap final : public TrajectoryModel {
 public:
  explicit InputsTap(TrajectoryModel* model) : model_(model) {}
  const ModelMetadata& metadata() const override { return model_->metadata(); }
  const TokenEncoder& encoder() const override { return model_->encoder(); }
  ModelPlan Predict(const ModelInputs& inputs) override {
    ModelPlan plan = model_->Predict(inputs);
    if (armed_) captured_ = inputs;
    return plan;
  }
  void Arm(bool armed) {
    armed_ = armed;
    captured_.reset();
  }
  std::optional<ModelInputs>& captured() { return captured_; }

 private:
  TrajectoryModel* model_;
  bool armed_ = false;
  std::optional<ModelInputs> captured_;
};

PlannerNode::~PlannerNode() = default;

void PlannerNode::SetExplainer(Explainer* explainer, bool async) {
  async_.reset();
  explainer_ = explainer;
  tap_ = explainer != nullptr ? std::make_unique<InputsTap>(model_) : nullptr;
  if (explainer != nullptr && async) async_ = std::make_unique<AsyncExplainer>(explainer);
}

void PlannerNode::FlushExplanation(int64_t now_utime) {
  if (async_ == nullptr) return;
  async_->Wait();
  if (auto e = async_->TryTake()) PublishExplanation(*e, now_utime);
}

void PlannerNode::PublishExplanation(const Explanation& e, int64_t now_utime) {
  publish_(params_.channel_explanation, Encode(ExplanationToLcm(e, now_utime)), now_utime);
  if (log_ != nullptr && ReasonKey(e.reason) != ReasonKey(last_explain_error_)) {
    *log_ << "sng_planner: explanation " << (e.valid ? "ok" : "failed: " + e.reason) << std::endl;
  }
  last_explain_error_ = e.reason;
}

PlannerNode::PlannerNode(const PlannerParams& params, TrajectoryModel* model, Publisher publish,
                         std::ostream* log)
    : params_(params), model_(model), publish_(std::move(publish)), log_(log) {
  if (model_ == nullptr) throw std::invalid_argument("PlannerNode: model is null");
  ValidatePlannerParams(params_);
}

int64_t PlannerNode::WallUtime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void PlannerNode::Subscribe(lcm::LCM* lcm) {
  std::vector<std::string> channels = {params_.channel_ego_state,      params_.channel_route,
                                       params_.channel_image,          params_.channel_objects,
                                       params_.channel_traffic_lights, params_.channel_route_lanes};
  if (model_->metadata().reads_front_narrow) {
    channels.push_back(params_.channel_image_front_narrow);
  }
  for (const std::string& ch : channels) {
    lcm->subscribe(ch, &PlannerNode::HandleRaw, this)->setQueueCapacity(params_.lcm_queue_capacity);
  }
}

void PlannerNode::HandleRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  OnMessage(channel, rbuf->data, static_cast<int>(rbuf->data_size), WallUtime());
}

void PlannerNode::LogRejection(const std::string& channel, const std::string& error,
                               std::string* last) {
  // Compared without digits: a flood of one kind of bad message (sizes, counts, indices
  // changing) logs one line, a new kind another.
  const std::string key = ReasonKey(error);
  if (!error.empty() && key != *last && log_ != nullptr) {
    *log_ << "sng_planner: rejected message on " << channel << ": " << error << std::endl;
  }
  *last = key;
}

template <typename Msg, typename T, typename Convert>
void PlannerNode::Accept(const std::string& wire_error, const void* data, int size,
                         int64_t receive_utime, Latest<T>* slot, Convert convert) {
  slot->receive_utime = receive_utime;
  std::string error;
  if (!wire_error.empty()) {
    error = "cannot decode " + std::to_string(size) + " bytes as sng." + Msg::getTypeName() + ": " +
            wire_error;
  } else {
    // The wire check bounds every allocation of the decode; this guard is for what it cannot
    // see (std::bad_alloc when memory is short, a converter's own checks).
    try {
      Msg msg;
      if (msg.decode(data, 0, size) < 0) {
        error = "cannot decode " + std::to_string(size) + " bytes as sng." + Msg::getTypeName();
      } else {
        slot->value = convert(std::move(msg));
        slot->error.clear();
        return;
      }
    } catch (const std::bad_alloc&) {
      error = std::string("out of memory decoding sng.") + Msg::getTypeName() + " (" +
              std::to_string(size) + " bytes)";
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  slot->value.reset();
  slot->error = error;
}

void PlannerNode::OnMessage(const std::string& channel, const void* data, int size,
                            int64_t receive_utime) {
  // Nothing may escape into LCM's C callback (it would end the process).
  try {
    Receive(channel, data, size, receive_utime);
  } catch (const std::exception& e) {
    if (log_ != nullptr) {
      *log_ << "sng_planner: message on " << channel << " dropped: " << e.what() << std::endl;
    }
  } catch (...) {
    if (log_ != nullptr) *log_ << "sng_planner: message on " << channel << " dropped" << std::endl;
  }
}

void PlannerNode::Receive(const std::string& channel, const void* data, int size,
                          int64_t receive_utime) {
  const size_t n = size > 0 ? static_cast<size_t>(size) : 0;
  const PlannerParams& p = params_;
  if (channel == p.channel_ego_state) {
    ++ego_state_messages_;
    Accept<ego_state_t>(CheckEgoStateWire(data, n), data, size, receive_utime, &inputs_.ego_state,
                        [&p](const ego_state_t& m) { return EgoStateFromLcm(m, p); });
    LogRejection(channel, inputs_.ego_state.error, &last_ego_error_);
  } else if (channel == p.channel_route) {
    const std::string wire = CheckRouteWire(data, n, p);
    // A route equal to the one held (same id and utime) is neither decoded nor rebuilt.
    if (wire.empty() && inputs_.route.value) {
      const RouteIds ids = PeekRouteIds(data);
      if (inputs_.route.value->route_id == ids.route_id &&
          inputs_.route.value->utime == ids.utime) {
        inputs_.route.receive_utime = receive_utime;
        return;
      }
    }
    Accept<route_t>(wire, data, size, receive_utime, &inputs_.route,
                    [&p](const route_t& m) { return RouteFromLcm(m, p); });
    LogRejection(channel, inputs_.route.error, &last_route_error_);
  } else if (channel == p.channel_image) {
    Accept<image_t>(CheckImageWire(data, n, p), data, size, receive_utime, &inputs_.image,
                    [&p](image_t&& m) { return ImageFromLcm(std::move(m), p); });
    LogRejection(channel, inputs_.image.error, &last_image_error_);
  } else if (channel == p.channel_image_front_narrow && model_->metadata().reads_front_narrow) {
    Accept<image_t>(CheckImageWire(data, n, p), data, size, receive_utime,
                    &inputs_.image_front_narrow,
                    [&p](image_t&& m) { return ImageFromLcm(std::move(m), p); });
    LogRejection(channel, inputs_.image_front_narrow.error, &last_image_front_narrow_error_);
  } else if (channel == p.channel_objects) {
    Accept<object_list_t>(CheckObjectListWire(data, n, p), data, size, receive_utime,
                          &inputs_.objects,
                          [&p](const object_list_t& m) { return ObjectsFromLcm(m, p); });
    LogRejection(channel, inputs_.objects.error, &last_objects_error_);
  } else if (channel == p.channel_traffic_lights) {
    Accept<traffic_light_list_t>(
        CheckTrafficLightListWire(data, n, p), data, size, receive_utime, &inputs_.traffic_lights,
        [&p](const traffic_light_list_t& m) { return TrafficLightsFromLcm(m, p); });
    LogRejection(channel, inputs_.traffic_lights.error, &last_traffic_lights_error_);
  } else if (channel == p.channel_route_lanes) {
    Accept<route_lanes_t>(CheckRouteLanesWire(data, n, p), data, size, receive_utime,
                          &inputs_.route_lanes,
                          [&p](const route_lanes_t& m) { return RouteLanesFromLcm(m, p); });
    LogRejection(channel, inputs_.route_lanes.error, &last_route_lanes_error_);
  }
}

PlannerOutput PlannerNode::Step(int64_t now_utime) {
  const auto t0 = std::chrono::steady_clock::now();
  inputs_.now_utime = now_utime;
  const bool explain_due =
      tap_ != nullptr && params_.explain_rate_hz > 0 &&
      (last_explain_utime_ < 0 ||
       static_cast<double>(now_utime - last_explain_utime_) >= 1e6 / params_.explain_rate_hz);
  if (tap_ != nullptr) tap_->Arm(explain_due);
  PlannerOutput out = Plan(inputs_, params_, state_, tap_ != nullptr ? tap_.get() : model_);
  state_ = out.next_state;
  ++counters_.cycle;
  if (!out.valid) ++counters_.num_invalid;
  if (out.status == PlanStatus::kFallbackBrake) ++counters_.num_fallback;
  if (log_ != nullptr &&
      (out.status != last_status_ || ReasonKey(out.reason) != ReasonKey(last_reason_))) {
    *log_ << "sng_planner: cycle " << counters_.cycle << " status " << StatusName(out.status)
          << (out.reason.empty() ? "" : ": ") << out.reason << std::endl;
  }
  last_status_ = out.status;
  last_reason_ = out.reason;

  const auto tp = std::chrono::steady_clock::now();
  publish_(params_.channel_trajectory, Encode(TrajectoryToLcm(out)), now_utime);
  publish_(params_.channel_sng, Encode(SngToLcm(out)), now_utime);
  const double publish_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tp).count();
  out.stages.push_back({"publish", publish_ms});
  const double cycle_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  publish_(params_.channel_status,
           Encode(StatusToLcm(out, counters_, now_utime + static_cast<int64_t>(cycle_ms * 1e3),
                              cycle_ms)),
           now_utime);
  if (tap_ != nullptr) {
    if (async_ != nullptr) {
      if (auto done = async_->TryTake()) PublishExplanation(*done, now_utime);
    }
    std::optional<ModelInputs>& captured = tap_->captured();
    if (captured.has_value()) {
      if (async_ == nullptr) {
        last_explain_utime_ = now_utime;
        PublishExplanation(explainer_->Explain(*captured, now_utime), now_utime);
      } else if (async_->Submit(*captured, now_utime)) {
        last_explain_utime_ = now_utime;
      }
      captured.reset();
    }
  }
  return out;
}

int64_t RunLive(lcm::LCM* lcm, PlannerNode* node, const PlannerParams& params,
                const volatile int* stop) {
  int64_t cycles = 0;
  if (params.trigger == "ego_state") {
    int64_t planned = node->ego_state_messages();
    while (!*stop) {
      // 100 ms: how soon a stop request is seen while no message arrives.
      if (lcm->handleTimeout(100) < 0 && !*stop) throw std::runtime_error("LCM handle failed");
      // Take in whatever else is queued first: after a slow cycle, plan once, on the latest.
      while (!*stop && lcm->handleTimeout(0) > 0) {
      }
      if (node->ego_state_messages() != planned) {
        planned = node->ego_state_messages();
        node->Step(PlannerNode::WallUtime());
        ++cycles;
      }
    }
    return cycles;
  }
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / params.rate_hz));
  auto next = Clock::now() + period;
  while (!*stop) {
    const auto now = Clock::now();
    if (now < next) {
      const auto wait_ms =
          std::chrono::duration_cast<std::chrono::milliseconds>(next - now).count();
      if (lcm->handleTimeout(static_cast<int>(std::max<int64_t>(1, wait_ms))) < 0 && !*stop) {
        throw std::runtime_error("LCM handle failed");
      }
      continue;
    }
    node->Step(PlannerNode::WallUtime());
    ++cycles;
    next += period;
    if (next < Clock::now()) next = Clock::now() + period;  // overran: skip, do not burst
  }
  return cycles;
}

ReplayStats RunReplay(const std::string& in_log, const std::string& out_log,
                      const PlannerParams& params, TrajectoryModel* model, std::ostream* log,
                      const std::function<void(const PlannerOutput&, double)>& on_cycle,
                      Explainer* explainer) {
  lcm::LogFile in(in_log, "r");
  if (!in.good()) throw std::runtime_error("replay: cannot open log '" + in_log + "'");
  lcm::LogFile out(out_log, "w");
  if (!out.good()) throw std::runtime_error("replay: cannot write log '" + out_log + "'");
  auto write = [&out](const std::string& channel, const void* data, int size, int64_t utime) {
    lcm::LogEvent ev;
    ev.eventnum = 0;
    ev.timestamp = utime;
    ev.channel = channel;
    ev.datalen = size;
    ev.data = const_cast<void*>(data);  // writeEvent only reads it
    out.writeEvent(&ev);
  };
  PlannerNode node(
      params, model,
      [&write](const std::string& ch, const std::vector<uint8_t>& d, int64_t utime) {
        write(ch, d.data(), static_cast<int>(d.size()), utime);
      },
      log);
  if (explainer != nullptr) node.SetExplainer(explainer, false);
  const auto period_us = static_cast<int64_t>(std::llround(1e6 / params.rate_hz));
  ReplayStats stats;
  int64_t next_tick = -1;
  auto tick = [&](int64_t t) {
    const auto t0 = std::chrono::steady_clock::now();
    const PlannerOutput o = node.Step(t);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++stats.cycles;
    if (on_cycle) on_cycle(o, ms);
  };
  const bool on_ego_state = params.trigger == "ego_state";
  while (const lcm::LogEvent* ev = in.readNextEvent()) {
    if (next_tick < 0) next_tick = ev->timestamp + period_us;
    while (!on_ego_state && next_tick <= ev->timestamp) {
      tick(next_tick);
      next_tick += period_us;
    }
    // Outputs of an earlier planner run in the input log are dropped, not mixed with ours.
    if (ev->channel == params.channel_trajectory || ev->channel == params.channel_sng ||
        ev->channel == params.channel_status || ev->channel == params.channel_explanation) {
      continue;
    }
    write(ev->channel, ev->data, ev->datalen, ev->timestamp);
    node.OnMessage(ev->channel, ev->data, ev->datalen, ev->timestamp);
    ++stats.events_in;
    if (on_ego_state && ev->channel == params.channel_ego_state) tick(ev->timestamp);
  }
  return stats;
}

}  // namespace runtime
}  // namespace sng

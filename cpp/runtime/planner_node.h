// The thin LCM shell around Plan(): keeps the latest message of each input, runs one cycle on
// each timer tick, publishes trajectory_t, sng_t and planner_status_t. The bus is injected:
// messages come in through OnMessage (from an lcm::LCM subscription or a log being replayed) and
// go out through a Publisher, so tests and --replay drive the same code.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "runtime/converters.h"
#include "runtime/explainer.h"
#include "runtime/model.h"
#include "runtime/planner.h"
#include "runtime/planner_params.h"

namespace lcm {
class LCM;
struct ReceiveBuffer;
}  // namespace lcm

namespace sng {
namespace runtime {

using Publisher = std::function<void(const std::string& channel, const std::vector<uint8_t>& data,
                                     int64_t utime)>;

class PlannerNode {
 public:
  // `model` and the stream must outlive the node. `log` gets one line per rejected message (per
  // change of reason) and per change of plan status.
  PlannerNode(const PlannerParams& params, TrajectoryModel* model, Publisher publish,
              std::ostream* log);
  ~PlannerNode();

  // The explanation channel (params.explain_rate_hz > 0; explainer.h): `explainer` (outliving
  // the node) answers about the model inputs of a cycle whose model ran, at most
  // explain_rate_hz times a second, published as explanation_t on channel_explanation. `async`
  // (live): on a worker thread, published by the first Step after it is done; a cycle that
  // comes due while the worker is busy is not explained. Otherwise (--replay, tests): inline,
  // right after the cycle's outputs.
  void SetExplainer(Explainer* explainer, bool async);
  // Waits for the explanation in progress (async) and publishes it at `now_utime`.
  void FlushExplanation(int64_t now_utime);

  // Subscribes the input channels on `lcm` (queue capacity lcm_queue_capacity each),
  // feeding OnMessage with the wall clock.
  void Subscribe(lcm::LCM* lcm);

  // One raw message on `channel` received at `receive_utime` [us]: check the encoded bytes
  // (wire_check.h, before anything is allocated), decode once, convert, keep. Bad messages never
  // throw; they are logged (one line per kind of rejection) and kept as the channel's error.
  void OnMessage(const std::string& channel, const void* data, int size, int64_t receive_utime);

  // One planning cycle at `now_utime` [us]: plan, publish the three outputs, return the output.
  PlannerOutput Step(int64_t now_utime);

  const PlannerCounters& counters() const { return counters_; }
  const PlannerInputs& inputs() const { return inputs_; }
  // Ego-state messages received so far (accepted or not): what trigger = ego_state plans on.
  int64_t ego_state_messages() const { return ego_state_messages_; }

  // [us] the planner clock: wall time since the Unix epoch.
  static int64_t WallUtime();

 private:
  void Receive(const std::string& channel, const void* data, int size, int64_t receive_utime);
  template <typename Msg, typename T, typename Convert>
  void Accept(const std::string& wire_error, const void* data, int size, int64_t receive_utime,
              Latest<T>* slot, Convert convert);
  void HandleRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void LogRejection(const std::string& channel, const std::string& error, std::string* last);
  void PublishExplanation(const Explanation& e, int64_t now_utime);
  class InputsTap;

  PlannerParams params_;
  TrajectoryModel* model_;
  Publisher publish_;
  std::ostream* log_;
  PlannerInputs inputs_;
  PlannerState state_;
  PlannerCounters counters_;
  std::string last_ego_error_, last_route_error_, last_image_error_, last_objects_error_;
  std::string last_traffic_lights_error_;
  std::string last_route_lanes_error_;
  std::string last_image_front_narrow_error_;
  PlanStatus last_status_ = PlanStatus::kUnknown;
  std::string last_reason_;
  int64_t ego_state_messages_ = 0;
  // explanation channel
  Explainer* explainer_ = nullptr;
  std::unique_ptr<InputsTap> tap_;  // model_ that keeps a copy of the inputs of due cycles
  std::unique_ptr<AsyncExplainer> async_;
  int64_t last_explain_utime_ = -1;  // [us] cycle last explained (submitted), -1 = none
  std::string last_explain_error_;
};

// Serves on `lcm` until *stop becomes nonzero: a cycle every 1 / params.rate_hz, or, with
// params.trigger == "ego_state", one after every ego-state message (messages that queued up
// during a cycle are all taken in first, so a slow cycle is followed by one cycle on the latest
// ego state, not by a backlog). Returns the number of cycles.
int64_t RunLive(lcm::LCM* lcm, PlannerNode* node, const PlannerParams& params,
                const volatile int* stop);

struct ReplayStats {
  int64_t events_in = 0;
  int64_t cycles = 0;
};

// Plans over a recorded log as fast as possible: input events go to the node in log order with
// their log timestamps as receive times; a cycle runs at every 1/rate_hz of log time (or, with
// trigger = ego_state, right after each ego-state event, at its timestamp). The output
// log holds every input event and every published message (stamped with the cycle time).
// Throws std::runtime_error when a log cannot be opened.
// With `explainer` (and params.explain_rate_hz > 0) explanations are generated inline.
ReplayStats RunReplay(
    const std::string& in_log, const std::string& out_log, const PlannerParams& params,
    TrajectoryModel* model, std::ostream* log,
    const std::function<void(const PlannerOutput&, double cycle_ms)>& on_cycle = nullptr,
    Explainer* explainer = nullptr);

}  // namespace runtime
}  // namespace sng

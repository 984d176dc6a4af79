// The explanation channel: a QA-capable model (SNG-VLA-QA, exported with model.qa) answers one
// SNG-QA question about the inputs of a planning cycle, greedily, and the node publishes the
// answer as explanation_t. Off by default (explain_rate_hz = 0); at a rate of its own, on a
// worker thread live (the trajectory cycle does not wait for it), inline in --replay.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "runtime/answer_model.h"
#include "runtime/model.h"
#include "sng/explanation_t.hpp"

namespace sng {
namespace runtime {

struct Explanation {
  int64_t plan_utime = 0;  // [us] the trajectory whose inputs were explained
  bool valid = false;
  std::string question_type, question, answer, reason;
  int num_tokens = 0;      // [-] without eos
  bool truncated = false;  // the budget ran out before eos
  double generate_ms = 0;  // [ms]
};

explanation_t ExplanationToLcm(const Explanation& e, int64_t utime);

// One question type, asked of every cycle it is given. Explain never throws: a failing model or
// an id that is no word gives an invalid Explanation with the reason.
class Explainer {
 public:
  // Throws std::invalid_argument for a question type the file has no prompt for, a prompt that
  // does not encode within max_prompt_tokens, a table Decode cannot read, or max_tokens < 1.
  Explainer(AnswerModel* model, const std::string& question_type, int max_tokens);
  Explanation Explain(const ModelInputs& inputs, int64_t plan_utime);
  const std::string& question() const { return question_; }

 private:
  AnswerModel* model_;
  std::string question_type_, question_;
  std::vector<int64_t> prompt_ids_;
  int max_tokens_;
};

// Explains on a worker thread: Submit hands over a cycle's inputs unless one is still being
// explained (then it returns false and the cycle goes unexplained); TryTake returns a finished
// explanation once. The destructor waits for the one in progress. On Linux the worker thread
// runs 10 nice levels below the caller's, so that on shared cores the trajectory cycle goes first.
class AsyncExplainer {
 public:
  explicit AsyncExplainer(Explainer* explainer);
  ~AsyncExplainer();
  AsyncExplainer(const AsyncExplainer&) = delete;
  AsyncExplainer& operator=(const AsyncExplainer&) = delete;
  bool Submit(const ModelInputs& inputs, int64_t plan_utime);
  std::optional<Explanation> TryTake();
  // Blocks until nothing is being explained (tests, shutdown).
  void Wait();

 private:
  void Run();
  Explainer* explainer_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool busy_ = false, stop_ = false;
  std::optional<std::pair<ModelInputs, int64_t>> job_;
  std::optional<Explanation> done_;
  std::thread thread_;
};

}  // namespace runtime
}  // namespace sng

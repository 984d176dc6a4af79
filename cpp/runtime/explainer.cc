#include "runtime/explainer.h"

#include <chrono>
#include <stdexcept>
#include <utility>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace sng {
namespace runtime {

explanation_t ExplanationToLcm(const Explanation& e, int64_t utime) {
  explanation_t m;
  m.utime = utime;
  m.plan_utime = e.plan_utime;
  m.valid = e.valid ? 1 : 0;
  m.question_type = e.question_type;
  m.question = e.question;
  m.answer = e.answer;
  m.reason = e.reason;
  m.num_tokens = e.num_tokens;
  m.truncated = e.truncated ? 1 : 0;
  m.generate_ms = e.generate_ms;
  return m;
}

Explainer::Explainer(AnswerModel* model, const std::string& question_type, int max_tokens)
    : model_(model), question_type_(question_type), max_tokens_(max_tokens) {
  if (model_ == nullptr) throw std::invalid_argument("Explainer: model is null");
  const auto& prompts = model_->qa().prompts;
  const auto it = prompts.find(question_type);
  if (it == prompts.end()) {
    std::string known;
    for (const auto& [k, v] : prompts) known += (known.empty() ? "" : ", ") + k;
    throw std::invalid_argument("explain_question: '" + question_type +
                                "' is not a question type of the model (known: " + known + ")");
  }
  if (max_tokens < 1) {
    throw std::invalid_argument("explain_max_tokens: expected >= 1, got " +
                                std::to_string(max_tokens));
  }
  std::string why;
  if (!model_->encoder().decodable(&why)) {
    throw std::invalid_argument("the model's token table cannot be decoded: " + why);
  }
  question_ = it->second;
  prompt_ids_ = model_->encoder().EncodeText(question_, model_->qa().max_prompt_tokens);
  prompt_ids_.push_back(model_->encoder().bos());  // the answer's [bos]: generation starts here
}

Explanation Explainer::Explain(const ModelInputs& inputs, int64_t plan_utime) {
  Explanation e;
  e.plan_utime = plan_utime;
  e.question_type = question_type_;
  e.question = question_;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    std::vector<int64_t> ids = model_->Generate(inputs, prompt_ids_, max_tokens_);
    const int64_t eos = model_->encoder().eos();
    const bool ended = !ids.empty() && ids.back() == eos;
    if (ended) ids.pop_back();
    e.num_tokens = static_cast<int>(ids.size());
    e.truncated = !ended;
    e.answer = model_->encoder().Decode(ids);
    e.valid = true;
  } catch (const std::exception& ex) {
    e.answer.clear();
    e.reason = std::string("explanation: ") + ex.what();
  }
  e.generate_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

AsyncExplainer::AsyncExplainer(Explainer* explainer) : explainer_(explainer) {
  if (explainer_ == nullptr) throw std::invalid_argument("AsyncExplainer: explainer is null");
  thread_ = std::thread([this] { Run(); });
}

AsyncExplainer::~AsyncExplainer() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

bool AsyncExplainer::Submit(const ModelInputs& inputs, int64_t plan_utime) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (busy_) return false;
    busy_ = true;
    job_.emplace(inputs, plan_utime);
  }
  cv_.notify_all();
  return true;
}

std::optional<Explanation> AsyncExplainer::TryTake() {
  std::lock_guard<std::mutex> lock(mu_);
  std::optional<Explanation> out = std::move(done_);
  done_.reset();
  return out;
}

void AsyncExplainer::Wait() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [this] { return !busy_; });
}

namespace {
// [-] nice increment of the worker thread: on shared cores the trajectory cycle goes first.
constexpr int kWorkerNice = 10;
}  // namespace

void AsyncExplainer::Run() {
#ifdef __linux__
  // Linux: a thread's nice value is its own (setpriority on the thread id); failure is harmless.
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  (void)setpriority(PRIO_PROCESS, tid, getpriority(PRIO_PROCESS, tid) + kWorkerNice);
#endif
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [this] { return stop_ || job_.has_value(); });
    if (stop_) return;
    auto job = std::move(*job_);
    job_.reset();
    lock.unlock();
    Explanation e = explainer_->Explain(job.first, job.second);
    lock.lock();
    done_ = std::move(e);  // an unpublished older one is replaced: the newest is what matters
    busy_ = false;
    cv_.notify_all();
  }
}

}  // namespace runtime
}  // namespace sng

// The explanation channel without torch: a scripted answer model behind the explainer, and the
// node publishing explanation_t at its own rate (inline and on the worker thread).
#include "runtime/explainer.h"

#include <gtest/gtest.h>

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime/planner_node.h"
#include "runtime/synthetic_scene.h"
#include "runtime/test/straight_model.h"

namespace sng {
namespace runtime {
namespace {

std::string JsonEscaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\' || c == '"') out.push_back('\\');
    out.push_back(c);
  }
  return out;
}

// Word ids: What 4, should 5, the 6, ego 7, vehicle 8, do 9, next 10, "," 11, and 12, why 13,
// "?" 14, Stop 15, because 16, light 17, is 18, red 19, "." 20.
std::string TextTable() {
  return R"({"max_tokens": 8, "bos": 2, "eos": 3, "pad": 0, "unk": 1, "pre_tokenizer": ")" +
         JsonEscaped(TokenEncoder::TextRule()) +
         R"(", "words": {"What": [4], "should": [5], "the": [6], "ego": [7], "vehicle": [8],
           "do": [9], "next": [10], ",": [11], "and": [12], "why": [13], "?": [14],
           "Stop": [15], "because": [16], "light": [17], "is": [18], "red": [19], ".": [20]}})";
}

constexpr char kQuestion[] = "What should the ego vehicle do next, and why?";

class ScriptedAnswerModel : public AnswerModel {
 public:
  ScriptedAnswerModel() : encoder_(TokenEncoder::FromJson(TextTable())) {
    qa_.max_prompt_tokens = 48;
    qa_.max_answer_tokens = 160;
    qa_.prompts = {{"decision", kQuestion}, {"scene", "What is red?"}};
  }
  const QaMetadata& qa() const override { return qa_; }
  const TokenEncoder& encoder() const override { return encoder_; }
  std::vector<int64_t> Generate(const ModelInputs& inputs, const std::vector<int64_t>& prompt,
                                int max_new_tokens) override {
    ++calls;
    last_inputs = inputs;
    last_prompt = prompt;
    last_budget = max_new_tokens;
    if (fail) throw std::runtime_error("qa_step failed");
    return std::vector<int64_t>(
        answer.begin(),
        answer.begin() + std::min<size_t>(answer.size(), static_cast<size_t>(max_new_tokens)));
  }
  std::vector<int64_t> answer = {15, 16, 6, 17, 18, 19, 20, 3};  // Stop because ... red. [eos]
  bool fail = false;
  int calls = 0, last_budget = 0;
  ModelInputs last_inputs;
  std::vector<int64_t> last_prompt;

 private:
  QaMetadata qa_;
  TokenEncoder encoder_;
};

TEST(QaMetadataTest, ParsesTheQaBlockAndNamesWhatIsMissing) {
  const QaMetadata m = ParseQaMetadata(
      R"({"qa": {"max_prompt_tokens": 48, "max_answer_tokens": 160,
          "prompts": {"decision": "What next?"}}})");
  EXPECT_EQ(m.max_prompt_tokens, 48);
  EXPECT_EQ(m.max_answer_tokens, 160);
  EXPECT_EQ(m.prompts.at("decision"), "What next?");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"name": "plain"})", "no 'qa' block"},
      {R"({"qa": {"max_answer_tokens": 9, "prompts": {"a": "b"}}})", "max_prompt_tokens"},
      {R"({"qa": {"max_prompt_tokens": 1, "max_answer_tokens": 9, "prompts": {"a": "b"}}})",
       "max_prompt_tokens: expected 2..4096, got 1"},
      {R"({"qa": {"max_prompt_tokens": 4, "max_answer_tokens": 9, "prompts": {}}})",
       "prompts: empty"}};
  for (const auto& [json, what] : bad) {
    try {
      ParseQaMetadata(json);
      FAIL() << json;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
}

TEST(ExplainerTest, AsksTheTypesPromptAndDecodesTheAnswer) {
  ScriptedAnswerModel model;
  Explainer explainer(&model, "decision", 64);
  ModelInputs in;
  in.command = 1;
  const Explanation e = explainer.Explain(in, 1234);
  EXPECT_TRUE(e.valid) << e.reason;
  EXPECT_EQ(e.answer, "Stop because the light is red.");
  EXPECT_EQ(e.num_tokens, 7);
  EXPECT_FALSE(e.truncated);
  EXPECT_EQ(e.plan_utime, 1234);
  EXPECT_EQ(e.question_type, "decision");
  EXPECT_EQ(e.question, kQuestion);
  EXPECT_GE(e.generate_ms, 0.0);
  // [bos] question [eos] + the answer's [bos]
  EXPECT_EQ(model.last_prompt,
            (std::vector<int64_t>{2, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 3, 2}));
  EXPECT_EQ(model.last_budget, 64);
  EXPECT_EQ(model.last_inputs.command, 1);
  const explanation_t m = ExplanationToLcm(e, 5678);
  EXPECT_EQ(m.utime, 5678);
  EXPECT_EQ(m.plan_utime, 1234);
  EXPECT_EQ(m.valid, 1);
  EXPECT_EQ(m.answer, e.answer);
  EXPECT_EQ(m.num_tokens, 7);
}

TEST(ExplainerTest, BudgetFailuresAndIdsThatAreNoWordsAreReported) {
  ScriptedAnswerModel model;
  Explainer cut(&model, "decision", 3);  // the budget ends before [eos]
  Explanation e = cut.Explain(ModelInputs(), 1);
  EXPECT_TRUE(e.valid);
  EXPECT_TRUE(e.truncated);
  EXPECT_EQ(e.answer, "Stop because the");
  EXPECT_EQ(e.num_tokens, 3);

  Explainer explainer(&model, "decision", 64);
  model.answer = {15, 1, 3};  // [unk]
  e = explainer.Explain(ModelInputs(), 2);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.answer, "");
  EXPECT_NE(e.reason.find("ids[1] = 1 ([unk])"), std::string::npos) << e.reason;
  EXPECT_EQ(ExplanationToLcm(e, 3).valid, 0);

  model.fail = true;
  e = explainer.Explain(ModelInputs(), 3);
  EXPECT_FALSE(e.valid);
  EXPECT_NE(e.reason.find("qa_step failed"), std::string::npos) << e.reason;

  model.answer = {3};  // an empty answer is a valid one
  model.fail = false;
  e = explainer.Explain(ModelInputs(), 4);
  EXPECT_TRUE(e.valid);
  EXPECT_EQ(e.answer, "");
  EXPECT_EQ(e.num_tokens, 0);
}

TEST(ExplainerTest, BadSettingsAreNamedAtStart) {
  ScriptedAnswerModel model;
  try {
    Explainer(&model, "weather", 64);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'weather' is not a question type of the model (known: "
                                         "decision, scene)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(Explainer(&model, "decision", 0), std::invalid_argument);
  EXPECT_THROW(Explainer(nullptr, "decision", 8), std::invalid_argument);
}

template <typename Msg>
std::vector<uint8_t> Encoded(const Msg& m) {
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

class ExplainNodeTest : public ::testing::Test {
 protected:
  std::unique_ptr<PlannerNode> MakeNode(double rate_hz) {
    PlannerParams p;
    p.explain_rate_hz = rate_hz;
    return std::make_unique<PlannerNode>(
        p, &model_,
        [this](const std::string& ch, const std::vector<uint8_t>& d, int64_t utime) {
          order_.push_back(ch);
          if (ch != "PLANNER_EXPLANATION") return;
          explanation_t m;
          ASSERT_GE(m.decode(d.data(), 0, static_cast<int>(d.size())), 0);
          EXPECT_EQ(m.utime, utime);
          published_.push_back(m);
        },
        &log_);
  }
  void SendScene(PlannerNode* node) {
    const SyntheticScene sc = MakeSyntheticScene(now_, 64, 32, 1);
    for (const auto& [ch, bytes] : std::vector<std::pair<std::string, std::vector<uint8_t>>>{
             {"EGO_STATE", Encoded(sc.ego_state)},
             {"ROUTE", Encoded(sc.route)},
             {"CAMERA_FRONT", Encoded(sc.image)},
             {"OBJECTS", Encoded(sc.objects)}}) {
      node->OnMessage(ch, bytes.data(), static_cast<int>(bytes.size()), now_);
    }
  }

  StraightModel model_;
  ScriptedAnswerModel answers_;
  std::ostringstream log_;
  std::vector<explanation_t> published_;
  std::vector<std::string> order_;
  int64_t now_ = 1000000;
};

TEST_F(ExplainNodeTest, InlineExplanationsFollowTheirCycleAtTheirOwnRate) {
  Explainer explainer(&answers_, "decision", 64);
  auto node = MakeNode(2.0);  // 2 Hz explanations, 10 Hz cycles: every fifth cycle
  node->SetExplainer(&explainer, false);
  std::vector<int64_t> cycles;
  for (int i = 0; i < 10; ++i) {
    SendScene(node.get());
    node->Step(now_);
    cycles.push_back(now_);
    now_ += 100000;
  }
  ASSERT_EQ(published_.size(), 2u);
  EXPECT_EQ(published_[0].plan_utime, cycles[0]);
  EXPECT_EQ(published_[1].plan_utime, cycles[5]);
  EXPECT_EQ(published_[0].answer, "Stop because the light is red.");
  EXPECT_EQ(published_[0].question_type, "decision");
  EXPECT_EQ(answers_.calls, 2);
  // asked about the inputs the trajectory model planned with (cycle 5, the last explained)
  EXPECT_EQ(answers_.last_inputs.image.size(), model_.last.image.size());
  EXPECT_EQ(answers_.last_inputs.tbt_ids, model_.last.tbt_ids);
  EXPECT_EQ(answers_.last_inputs.path, model_.last.path);
  // after the cycle's three outputs
  const std::vector<std::string> first(order_.begin(), order_.begin() + 4);
  EXPECT_EQ(first, (std::vector<std::string>{"TRAJECTORY", "SNG", "PLANNER_STATUS",
                                             "PLANNER_EXPLANATION"}));
}

TEST_F(ExplainNodeTest, NoExplanationWithoutAModelPlanOrWhenOff) {
  Explainer explainer(&answers_, "decision", 64);
  auto node = MakeNode(10.0);
  node->SetExplainer(&explainer, false);
  node->Step(now_);  // no inputs yet: the model does not run, nothing to explain
  now_ += 100000;
  model_.fail = true;  // the model throws: MODEL_ERROR, nothing to explain
  SendScene(node.get());
  node->Step(now_);
  EXPECT_TRUE(published_.empty());
  EXPECT_EQ(answers_.calls, 0);
  model_.fail = false;
  now_ += 100000;
  SendScene(node.get());
  node->Step(now_);
  EXPECT_EQ(published_.size(), 1u);

  auto off = MakeNode(0.0);  // explain_rate_hz = 0: off even with an explainer
  off->SetExplainer(&explainer, false);
  published_.clear();
  for (int i = 0; i < 3; ++i) {
    now_ += 100000;
    SendScene(off.get());
    off->Step(now_);
  }
  EXPECT_TRUE(published_.empty());
}

TEST_F(ExplainNodeTest, FailedExplanationsArePublishedInvalidAndLoggedOnce) {
  Explainer explainer(&answers_, "decision", 64);
  auto node = MakeNode(10.0);
  node->SetExplainer(&explainer, false);
  answers_.fail = true;
  for (int i = 0; i < 3; ++i) {
    SendScene(node.get());
    node->Step(now_);
    now_ += 100000;
  }
  ASSERT_EQ(published_.size(), 3u);
  for (const auto& m : published_) {
    EXPECT_EQ(m.valid, 0);
    EXPECT_NE(m.reason.find("qa_step failed"), std::string::npos);
  }
  const std::string log = log_.str();
  size_t n = 0;
  for (size_t at = log.find("explanation failed"); at != std::string::npos;
       at = log.find("explanation failed", at + 1)) {
    ++n;
  }
  EXPECT_EQ(n, 1u) << log;
}

TEST_F(ExplainNodeTest, TheWorkerThreadExplainsAndALaterCyclePublishes) {
  Explainer explainer(&answers_, "decision", 64);
  auto node = MakeNode(100.0);
  node->SetExplainer(&explainer, true);
  SendScene(node.get());
  const int64_t first = now_;
  node->Step(now_);
  node->FlushExplanation(now_ + 1);
  ASSERT_EQ(published_.size(), 1u);
  EXPECT_EQ(published_[0].plan_utime, first);
  EXPECT_EQ(published_[0].utime, now_ + 1);
  EXPECT_EQ(published_[0].answer, "Stop because the light is red.");
  for (int i = 0; i < 5; ++i) {  // every cycle is due; each publishes what the worker finished
    now_ += 100000;
    SendScene(node.get());
    node->Step(now_);
  }
  node->FlushExplanation(now_);
  EXPECT_GE(published_.size(), 2u);
  EXPECT_LE(published_.size(), 7u);
  for (size_t i = 1; i < published_.size(); ++i) {
    EXPECT_GT(published_[i].plan_utime, published_[i - 1].plan_utime);
    EXPECT_TRUE(published_[i].valid);
  }
}

}  // namespace
}  // namespace runtime
}  // namespace sng

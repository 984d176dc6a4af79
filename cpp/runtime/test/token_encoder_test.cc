#include "runtime/token_encoder.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace sng {
namespace runtime {
namespace {

std::string Table(const std::string& rule, int max_tokens) {
  return R"({"max_tokens": )" + std::to_string(max_tokens) +
         R"(, "bos": 1, "eos": 2, "pad": 0, "unk": 3, "pre_tokenizer": ")" + rule +
         R"(", "words": {"turn": [10], "left": [11], "in": [12], "12.5": [13, 14], "m": [15],
            ",": [16], ":": [17], "it's": [18]}})";
}

struct Case {
  std::string rule;
  std::string text;
  std::vector<int64_t> ids;  // before padding
};

TEST(TokenEncoderTest, EncodesTable) {
  const std::vector<Case> cases = {
      {"lower_words_punct", "", {1, 2}},                                   // empty
      {"lower_words_punct", "turn", {1, 10, 2}},                          // one word
      {"lower_words_punct", "Turn LEFT", {1, 10, 11, 2}},                 // case
      {"lower_words_punct", "turn turn", {1, 10, 10, 2}},                 // duplicates
      {"lower_words_punct", "in 12.5 m, turn: left", {1, 12, 13, 14, 15, 16, 10, 17, 11, 2}},
      {"lower_words_punct", "nan", {1, 3, 2}},                            // unknown -> unk
      {"lower_words_punct", "it's 12. m", {1, 18, 3, 3, 15, 2}},          // "12" "." unknown
      {"lower_whitespace", "turn, left", {1, 3, 11, 2}},                  // "turn," unknown
      {"lower_whitespace", "  turn\tleft\n", {1, 10, 11, 2}},
  };
  for (const Case& c : cases) {
    const TokenEncoder enc = TokenEncoder::FromJson(Table(c.rule, 16));
    const EncodedTbt e = enc.Encode(c.text);
    ASSERT_EQ(e.ids.size(), 16u);
    ASSERT_EQ(e.mask.size(), 16u);
    std::vector<int64_t> want = c.ids;
    want.resize(16, 0);
    EXPECT_EQ(e.ids, want) << c.rule << ": '" << c.text << "'";
    for (size_t i = 0; i < 16; ++i) EXPECT_EQ(e.mask[i], i < c.ids.size() ? 1 : 0) << i;
  }
}

TEST(TokenEncoderTest, TruncatesKeepingEos) {
  const TokenEncoder enc = TokenEncoder::FromJson(Table("lower_words_punct", 4));
  const EncodedTbt e = enc.Encode("turn left turn left in");
  EXPECT_EQ(e.ids, (std::vector<int64_t>{1, 10, 11, 2}));
  EXPECT_EQ(e.mask, (std::vector<uint8_t>{1, 1, 1, 1}));
  // A multi-id word cut in the middle.
  const EncodedTbt f = TokenEncoder::FromJson(Table("lower_words_punct", 3)).Encode("12.5");
  EXPECT_EQ(f.ids, (std::vector<int64_t>{1, 13, 2}));
}

TEST(TokenEncoderTest, BadTablesNameTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{}", "max_tokens"},
      {Table("bpe", 8), "pre_tokenizer"},
      {Table("lower_whitespace", 1), "max_tokens"},
      {R"({"max_tokens": 8, "bos": 1, "eos": 2, "pad": 0, "unk": 3,
           "pre_tokenizer": "lower_whitespace", "words": {"a": []}})", "words['a']"},
      {R"({"max_tokens": 8, "bos": 1.5, "eos": 2, "pad": 0, "unk": 3,
           "pre_tokenizer": "lower_whitespace", "words": {}})", "bos"},
  };
  for (const auto& [json, field] : cases) {
    try {
      TokenEncoder::FromJson(json);
      FAIL() << json;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace runtime
}  // namespace sng

#include "features/token_encoder.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "sng/tbt.h"

namespace sng {
namespace features {
namespace {

const char kRule[] =
    "ascii-only; split on ASCII whitespace [ \\t\\n\\v\\f\\r]; each of the characters ( ) , . : "
    "is a word of its own wherever it occurs; case kept";

// The rule inside a JSON string literal (its backslashes escaped, as json.dumps writes them).
std::string Escaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\') out.push_back('\\');
    out.push_back(c);
  }
  return out;
}

std::string Table(int max_tokens, const std::string& rule = kRule) {
  return R"({"max_tokens": )" + std::to_string(max_tokens) +
         R"(, "bos": 2, "eos": 3, "pad": 0, "unk": 1, "pre_tokenizer": ")" + Escaped(rule) +
         R"J(", "words": {"turn": [10], "left": [11], "in": [12], "12": [13], "5": [14],
            "m": [15], ",": [16], ":": [17], ".": [18], "(": [19], ")": [20], "Turn": [21],
            "two": [22, 23]}})J";
}

struct Case {
  std::string text;
  std::vector<int64_t> ids;  // before padding
};

TEST(TokenEncoderTest, EncodesTable) {
  const std::vector<Case> cases = {
      {"", {2, 3}},                   // empty
      {"   \t\n", {2, 3}},            // whitespace only
      {"turn", {2, 10, 3}},           // one word
      {"Turn LEFT", {2, 21, 1, 3}},   // case kept: LEFT unknown
      {"turn turn", {2, 10, 10, 3}},  // duplicates
      {"in 12.5 m, turn: left", {2, 12, 13, 18, 14, 15, 16, 10, 17, 11, 3}},
      {"(turn)left", {2, 19, 10, 20, 11, 3}},         // split chars inside a chunk
      {"nan", {2, 1, 3}},                             // unknown -> unk
      {"two", {2, 22, 23, 3}},                        // a word with two ids
      {"turn\vleft\fin\rm", {2, 10, 11, 12, 15, 3}},  // every ASCII space
  };
  const TokenEncoder enc = TokenEncoder::FromJson(Table(16));
  for (const Case& c : cases) {
    const EncodedTbt e = enc.Encode(c.text);
    ASSERT_EQ(e.ids.size(), 16u);
    ASSERT_EQ(e.mask.size(), 16u);
    std::vector<int64_t> want = c.ids;
    want.resize(16, 0);
    EXPECT_EQ(e.ids, want) << "'" << c.text << "'";
    for (size_t i = 0; i < 16; ++i) EXPECT_EQ(e.mask[i], i < c.ids.size() ? 1 : 0) << i;
  }
  EXPECT_THROW(enc.Encode("turn \xc3\xa9"), std::invalid_argument);
}

TEST(TokenEncoderTest, TruncatesKeepingEos) {
  const TokenEncoder enc = TokenEncoder::FromJson(Table(4));
  const EncodedTbt e = enc.Encode("turn left turn left in");
  EXPECT_EQ(e.ids, (std::vector<int64_t>{2, 10, 11, 3}));
  EXPECT_EQ(e.mask, (std::vector<uint8_t>{1, 1, 1, 1}));
  // A multi-id word cut in the middle.
  const EncodedTbt f = TokenEncoder::FromJson(Table(3)).Encode("two");
  EXPECT_EQ(f.ids, (std::vector<int64_t>{2, 22, 3}));
  // Exactly L - 1 ids before eos: nothing cut.
  const EncodedTbt g = TokenEncoder::FromJson(Table(4)).Encode("turn left");
  EXPECT_EQ(g.ids, (std::vector<int64_t>{2, 10, 11, 3}));
}

const char kWsPrefixRule[] =
    "ascii-only; a word starts at the beginning of the text and at each ASCII whitespace "
    "character [ \\t\\n\\v\\f\\r], which stays as the word's first character; case kept";

TEST(TokenEncoderTest, WsPrefixRuleKeepsTheSpaceInTheWord) {
  const std::string table = R"({"max_tokens": 12, "bos": 2, "eos": 3, "pad": 0, "unk": 1,
      "pre_tokenizer": ")" + Escaped(kWsPrefixRule) +
                            R"J(", "words": {"In": [10], " In": [11],
      " 35": [12, 13, 14], " m.": [15, 16], " ": [17], "\tm": [18]}})J";
  const TokenEncoder enc = TokenEncoder::FromJson(table);
  const std::vector<std::pair<std::string, std::vector<std::string>>> splits = {
      {"", {}},
      {" ", {" "}},
      {"In", {"In"}},
      {"In In", {"In", " In"}},            // duplicates: sentence-initial form differs
      {"In 35 m.", {"In", " 35", " m."}},  // punctuation stays inside the word
      {" In", {" In"}},
      {"In  In", {"In", " ", " In"}},  // a run of spaces: one word per space
      {"In\tm", {"In", "\tm"}},
  };
  for (const auto& [text, words] : splits) EXPECT_EQ(enc.PreTokenize(text), words) << text;
  const std::vector<Case> cases = {
      {"", {2, 3}},
      {"In", {2, 10, 3}},
      {"In In", {2, 10, 11, 3}},
      {"In 35 m.", {2, 10, 12, 13, 14, 15, 16, 3}},
      {"In  In", {2, 10, 17, 11, 3}},
      {"In nan", {2, 10, 1, 3}},  // unknown -> unk
      {"In\tm", {2, 10, 18, 3}},
  };
  for (const Case& c : cases) {
    std::vector<int64_t> want = c.ids;
    want.resize(12, 0);
    EXPECT_EQ(enc.Encode(c.text).ids, want) << "'" << c.text << "'";
  }
  EXPECT_EQ(TokenEncoder::FromJson(Table(16)).PreTokenize("In 35 m."),
            (std::vector<std::string>{"In", "35", "m", "."}));  // the first rule is unchanged
  EXPECT_THROW(enc.Encode("In \xc3\xa9"), std::invalid_argument);
}

// The text rule: one rule for TBT sentences and free text (SNG-QA answers), sng::TbtTokens.
TEST(TokenEncoderTest, TextRuleCutsWordsNumbersAndPunctuation) {
  const std::string rule = TokenEncoder::TextRule();
  EXPECT_EQ(TokenEncoder::KnownRules().back(), rule);
  const TokenEncoder enc = TokenEncoder::FromJson(Table(64, rule));
  EXPECT_EQ(enc.pre_tokenizer(), rule);
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"", {}},
      {" \t\n\v\f\r", {}},
      {"In 35 m (4 s), turn left.",
       {"In", "35", "m", "(", "4", "s", ")", ",", "turn", "left", "."}},
      {"make a U-turn.", {"make", "a", "U-turn", "."}},
      {"(2.5, -0.3), (10.25, 0.0)",
       {"(", "2.5", ",", "-", "0.3", ")", ",", "(", "10.25", ",", "0.0", ")"}},
      {"3.", {"3", "."}},  // a fraction needs a digit after the point
      {".5", {".", "5"}},
      {"1.2.3", {"1.2", ".", "3"}},
      {"35m", {"35", "m"}},            // a number ends where a letter starts
      {"a1b2", {"a1b2"}},              // a word takes digits after its first letter
      {"left-2", {"left", "-", "2"}},  // a hyphen joins only before a letter
      {"a--b", {"a", "-", "-", "b"}},
      {"x-y-z", {"x-y-z"}},
      {"5 m/s", {"5", "m", "/", "s"}},
      {"Global planning: keep the lane; slow down!",
       {"Global", "planning", ":", "keep", "the", "lane", ";", "slow", "down", "!"}},
      {"a,b", {"a", ",", "b"}},  // punctuation inside a chunk is cut (TbtTokens was not)
      {"don't", {"don", "'", "t"}},
      {"((x)).", {"(", "(", "x", ")", ")", "."}},
  };
  for (const auto& [text, tokens] : cases) {
    EXPECT_EQ(TbtTokens(text), tokens) << text;
    EXPECT_EQ(enc.PreTokenize(text), tokens) << text;
  }
  for (const std::string& bad :
       std::vector<std::string>{"turn \xc3\xa9", std::string("a\0b", 3), "a\x01", "a\x7f"}) {
    EXPECT_THROW(TbtTokens(bad), std::invalid_argument);
    EXPECT_THROW(enc.Encode(bad), std::invalid_argument);
  }
  try {
    TbtTokens("ok \xc3\xa9");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("text: byte 3 (0xc3) is not ASCII"), std::string::npos)
        << e.what();
  }
  // ids: the same words as the first rule's table where the rules agree
  const EncodedTbt e = enc.Encode("in 12 m, turn: left");
  std::vector<int64_t> want = {2, 12, 13, 15, 16, 10, 17, 11, 3};
  want.resize(64, 0);
  EXPECT_EQ(e.ids, want);
  // "12.5" is one number under the text rule (unknown here), three words under the first rule
  EXPECT_EQ(enc.Encode("12.5").ids[1], 1);
  EXPECT_EQ(TokenEncoder::FromJson(Table(16)).Encode("12.5").ids[1], 13);
}

TEST(TokenEncoderTest, TextRuleEqualsTheFirstRuleOnTbtSentences) {
  const TokenEncoder split = TokenEncoder::FromJson(Table(64));
  const TokenEncoder text = TokenEncoder::FromJson(Table(64, TokenEncoder::TextRule()));
  size_t n = 0;
  for (int a = 1; a <= 8; ++a) {
    for (int b = 1; b <= 8; ++b) {
      for (int h = 1; h <= 9; ++h) {
        for (double t : {0.5, 4.0}) {
          const int exit = h == 7 ? 3 : 0;
          const Tbt tbt{
              static_cast<Action>(a), 35.0, t, static_cast<Action>(b), static_cast<Hint>(h), exit,
              static_cast<Hint>(h),   exit};
          const std::string s = TbtText(tbt);
          EXPECT_EQ(text.PreTokenize(s), split.PreTokenize(s)) << s;
          EXPECT_EQ(TokenEncoder::Detokenize(TbtTokens(s)), s);  // TBT sentences are canonical
          ++n;
        }
      }
    }
  }
  EXPECT_EQ(n, 8u * 8u * 9u * 2u);
}

TEST(TokenEncoderTest, DetokenizeIsTheCanonicalInverse) {
  const std::vector<std::string> canonical = {
      "",
      "In 35 m (4 s), turn left. Then turn right.",
      "Global planning: take the second exit. Local planning: keep the lane.",
      "Waypoints: (0.7, 0.0), (1.4, -0.3), (-2.0, 1.0).",
      "-3 m",
      "drive at 5 m/s, 20% slower; stop!",
      "a - b",
      "3. 5",
  };
  for (const std::string& t : canonical) {
    EXPECT_EQ(TokenEncoder::Detokenize(TbtTokens(t)), t);
  }
  // non-canonical spacing is normalised
  EXPECT_EQ(TokenEncoder::Detokenize(TbtTokens("  turn   left , then ( 4 s ) .")),
            "turn left, then (4 s).");
  EXPECT_EQ(TokenEncoder::Detokenize(TbtTokens("x -3")), "x - 3");  // a sign only after punctuation
  EXPECT_THROW(TokenEncoder::Detokenize({"a", ""}), std::invalid_argument);
  EXPECT_THROW(TokenEncoder::Detokenize({"a b"}), std::invalid_argument);
}

TEST(TokenEncoderTest, DetokenizeThenTokenizeGivesTheTokensBackOnRandomText) {
  // Random text over letters, digits, punctuation and spaces: cutting the canonical text of the
  // tokens gives the same tokens (the canonical text is unambiguous).
  const std::string alphabet = "aZx09.-,()/:;%! '\t";
  std::mt19937 rng(7);
  std::uniform_int_distribution<size_t> pick(0, alphabet.size() - 1);
  std::uniform_int_distribution<int> len(0, 40);
  for (int k = 0; k < 20000; ++k) {
    std::string s;
    for (int i = len(rng); i > 0; --i) s.push_back(alphabet[pick(rng)]);
    const std::vector<std::string> tokens = TbtTokens(s);
    const std::string canon = TokenEncoder::Detokenize(tokens);
    ASSERT_EQ(TbtTokens(canon), tokens) << "'" << s << "' -> '" << canon << "'";
    ASSERT_EQ(TokenEncoder::Detokenize(TbtTokens(canon)), canon);
  }
}

// A word-level table of the text rule, as the project tokenizer exports it.
std::string TextTable() {
  return R"({"max_tokens": 8, "bos": 2, "eos": 3, "pad": 0, "unk": 1, "pre_tokenizer": ")" +
         Escaped(TokenEncoder::TextRule()) +
         R"J(", "words": {"Stop": [4], "because": [5], "the": [6], "light": [7], "is": [8],
            "red": [9], ".": [10], "(": [11], ")": [12], ",": [13], "-": [14], "2.5": [15],
            "0.3": [16], "U-turn": [17], "Waypoints": [18], ":": [19]}})J";
}

TEST(TokenEncoderTest, EncodeTextHasNoPaddingAndItsOwnLength) {
  const TokenEncoder enc = TokenEncoder::FromJson(TextTable());
  // longer than the table's max_tokens (8): free text has a length of its own
  EXPECT_EQ(enc.EncodeText("Stop because the light is red.", 64),
            (std::vector<int64_t>{2, 4, 5, 6, 7, 8, 9, 10, 3}));
  EXPECT_EQ(enc.EncodeText("", 2), (std::vector<int64_t>{2, 3}));
  EXPECT_THROW(enc.EncodeText("Stop because the light is red.", 8), std::invalid_argument);
  try {
    enc.EncodeText("Stop now.", 64);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'now'"), std::string::npos) << e.what();
  }
}

TEST(TokenEncoderTest, DecodeIsTheInverseOfEncodeTextOnCanonicalText) {
  const TokenEncoder enc = TokenEncoder::FromJson(TextTable());
  ASSERT_TRUE(enc.decodable());
  for (const std::string text : {"Stop because the light is red.", "Waypoints: (2.5, -0.3).",
                                 "U-turn.", "", "red red red"}) {
    std::vector<int64_t> ids = enc.EncodeText(text, 64);
    // the generated part: after [bos], up to and including [eos]
    EXPECT_EQ(enc.Decode(std::vector<int64_t>(ids.begin() + 1, ids.end())), text);
    // without [eos] (cut at the token limit): every id is decoded
    EXPECT_EQ(enc.Decode(std::vector<int64_t>(ids.begin() + 1, ids.end() - 1)), text);
  }
  EXPECT_EQ(enc.Decode({9, 10, 3, 4, 4}), "red.");  // stops at the first [eos]
  EXPECT_EQ(enc.Decode({}), "");
  for (const auto& [ids, what] : std::vector<std::pair<std::vector<int64_t>, std::string>>{
           {{4, 1}, "ids[1] = 1 ([unk])"},
           {{2, 4}, "ids[0] = 2 ([bos])"},
           {{4, 5, 0}, "ids[2] = 0 ([pad])"},
           {{99}, "ids[0] = 99 (not in the table)"},
           {{-1}, "ids[0] = -1"}}) {
    try {
      enc.Decode(ids);
      FAIL() << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
}

TEST(TokenEncoderTest, DecodeRefusesTablesThatAreNotWordLevelTextRule) {
  std::string why;
  const TokenEncoder multi = TokenEncoder::FromJson(Table(8, TokenEncoder::TextRule()));
  EXPECT_FALSE(multi.decodable(&why));
  EXPECT_NE(why.find("words['two'] has 2 ids"), std::string::npos) << why;
  EXPECT_THROW(multi.Decode({10}), std::invalid_argument);
  const std::string dup = R"({"max_tokens": 8, "bos": 2, "eos": 3, "pad": 0, "unk": 1,
      "pre_tokenizer": ")" +
                          Escaped(TokenEncoder::TextRule()) +
                          R"(", "words": {"a": [5], "b": [5]}})";
  EXPECT_FALSE(TokenEncoder::FromJson(dup).decodable(&why));
  EXPECT_NE(why.find("id 5 is both"), std::string::npos) << why;
  const std::string old_rule = R"({"max_tokens": 8, "bos": 2, "eos": 3, "pad": 0, "unk": 1,
      "pre_tokenizer": ")" + Escaped(kRule) +
                               R"(", "words": {"a": [5]}})";
  EXPECT_FALSE(TokenEncoder::FromJson(old_rule).decodable(&why));
  EXPECT_NE(why.find("not the text rule"), std::string::npos) << why;
}

TEST(TokenEncoderTest, BadTablesNameTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{}", "max_tokens"},
      {Table(8, "bpe"), "pre_tokenizer"},
      {Table(1), "max_tokens"},
      {R"({"max_tokens": 8, "bos": 1, "eos": 2, "pad": 0, "unk": 3, "pre_tokenizer": ")" +
           Escaped(kRule) + R"(", "words": {"a": []}})",
       "words['a']"},
      {R"({"max_tokens": 8, "bos": 1.5, "eos": 2, "pad": 0, "unk": 3,
           "pre_tokenizer": "x", "words": {}})",
       "bos"},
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
}  // namespace features
}  // namespace sng

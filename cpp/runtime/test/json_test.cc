#include "runtime/json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace sng {
namespace runtime {
namespace {

TEST(JsonTest, ParsesEveryValueType) {
  const Json j = Json::Parse(
      R"({"n": -1.5e2, "i": 7, "s": "a\"b\\\u00e9\ud83d\ude00", "t": true, "f": false,
          "z": null, "a": [], "o": {}, "nested": [[1], {"k": [2, 3]}]})");
  EXPECT_DOUBLE_EQ(j.At("n", "x").AsNumber("n"), -150.0);
  EXPECT_EQ(j.At("i", "x").AsInt("i"), 7);
  EXPECT_EQ(j.At("s", "x").AsString("s"), "a\"b\\\xc3\xa9\xf0\x9f\x98\x80");
  EXPECT_TRUE(j.At("t", "x").AsBool("t"));
  EXPECT_FALSE(j.At("f", "x").AsBool("f"));
  EXPECT_EQ(j.At("z", "x").type(), Json::Type::kNull);
  EXPECT_TRUE(j.At("a", "x").AsArray("a").empty());
  EXPECT_TRUE(j.At("o", "x").AsObject("o").empty());
  EXPECT_EQ(j.At("nested", "x").AsArray("n")[1].At("k", "k").AsArray("k")[1].AsInt("v"), 3);
}

TEST(JsonTest, DuplicateKeysKeepTheLast) {
  EXPECT_EQ(Json::Parse(R"({"a": 1, "a": 2})").At("a", "x").AsInt("a"), 2);
}

TEST(JsonTest, NaNAndCommentsAreNotJson) {
  // RFC 8259 has no NaN (the exporter writes a non-finite metric as null) and no comments
  for (const char* bad : {"[NaN]", "[Infinity]", "[1] // c", "/* c */ [1]"}) {
    EXPECT_THROW(Json::Parse(bad), std::invalid_argument) << bad;
  }
  EXPECT_THROW(Json::Parse("[1.5]").AsArray("x")[0].AsInt("x"), std::invalid_argument);
}

TEST(JsonTest, NestingIsLimited) {
  EXPECT_NO_THROW(Json::Parse(std::string(64, '[') + std::string(64, ']')));
  try {
    Json::Parse(std::string(65, '[') + std::string(65, ']'));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("deeper than 64"), std::string::npos) << e.what();
  }
}

TEST(JsonTest, MalformedInputThrowsWithOffset) {
  for (const char* bad : {"", "{", "[1,]", "{\"a\" 1}", "\"abc", "tru", "[1] 2", "{1: 2}",
                          "\"\\x\"", "\"\\ud800\""}) {
    EXPECT_THROW(Json::Parse(bad), std::invalid_argument) << bad;
  }
  try {
    Json::Parse("[1, ?]");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("byte 4"), std::string::npos) << e.what();
  }
}

TEST(JsonTest, WrongTypeAndMissingKeyNameTheField) {
  const Json j = Json::Parse(R"({"a": "s"})");
  try {
    j.At("a", "meta").AsNumber("meta.a");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("meta.a"), std::string::npos);
  }
  try {
    j.At("b", "meta");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'b'"), std::string::npos);
  }
}

}  // namespace
}  // namespace runtime
}  // namespace sng
